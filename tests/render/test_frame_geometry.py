import numpy as np
import pytest

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.motion._default_motions import default_motion
from sheetanim.render._frame_geometry import FrameCancelled, frame_geometry, iter_frame_geometry
from sheetanim.template import load_template


def test_pipelined_frames_equal_serial_frames(renderer):
    mesh = load_template()
    walk = default_motion("walk", mesh.skeleton)
    cam = Camera.orthographic_view(walk.root_positions[0], 1.0, 30.0, 5.0, 256, 256)
    picks = [0, 5, 9, 20]
    serial = list(iter_frame_geometry(mesh, walk, cam, frames=picks, renderer=renderer,
                                      pipelined=False, batch=3))
    piped = list(iter_frame_geometry(mesh, walk, cam, frames=picks, renderer=renderer,
                                     pipelined=True, batch=3))
    assert [g.frame for g in piped] == picks == [g.frame for g in serial]
    for a, b in zip(serial, piped, strict=True):
        np.testing.assert_array_equal(a.buffers.bone_ids, b.buffers.bone_ids)
        assert len(a.curves) == len(b.curves) > 10
        np.testing.assert_array_equal(a.curves.all_points(), b.curves.all_points())
    # The walk moves, so consecutive picked frames differ.
    assert not np.array_equal(serial[0].buffers.bone_ids, serial[1].buffers.bone_ids)


def _following(azimuth_deg: float, elevation_deg: float, size: int = 128):
    """A camera ``(frame, vertices) -> Camera`` centred on the posed mesh."""
    def follow(frame, vertices):
        return Camera.orthographic_view(vertices.mean(axis=0), 1.0, azimuth_deg, elevation_deg,
                                        size, size)
    return follow


def test_a_moving_camera_follows_the_character(renderer):
    mesh = load_template()
    walk = default_motion("walk", mesh.skeleton)
    follow = _following(90.0, 0.0)
    geo = list(iter_frame_geometry(mesh, walk, follow, frames=[0, 30], renderer=renderer))
    for g in geo:
        _ys, xs = np.nonzero(g.buffers.mask)
        assert abs(xs.mean() - 64) < 12  # centred although the walk travels 1.3 m


def test_one_frame_is_the_stream_s_frame(renderer):
    mesh = load_template()
    walk = default_motion("walk", mesh.skeleton)
    follow = _following(30.0, 5.0)
    streamed = list(iter_frame_geometry(mesh, walk, follow, frames=[3, 17], renderer=renderer))
    for expected in streamed:
        one = frame_geometry(mesh, walk, expected.frame, follow, renderer=renderer)
        assert one.frame == expected.frame
        np.testing.assert_array_equal(one.camera.project(one.vertices),
                                      expected.camera.project(expected.vertices))
        np.testing.assert_array_equal(one.vertices, expected.vertices)
        np.testing.assert_array_equal(one.buffers.bone_ids, expected.buffers.bone_ids)
        np.testing.assert_array_equal(one.curves.all_points(), expected.curves.all_points())
    with pytest.raises(InputError, match=f"frame {walk.frames} is outside 0..{walk.frames - 1}"):
        frame_geometry(mesh, walk, walk.frames, follow, renderer=renderer)


def test_frames_out_of_range_are_refused():
    mesh = load_template()
    walk = default_motion("walk", mesh.skeleton)
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 64, 64)
    with pytest.raises(InputError, match="frames"):
        next(iter_frame_geometry(mesh, walk, cam, frames=[walk.frames]))


def test_cancelled_stops_a_frame_between_render_and_tracing(renderer):
    mesh = load_template()
    walk = default_motion("walk", mesh.skeleton)
    cam = Camera.orthographic_view([0, 0.9, 0], 1.0, 0, 0, 64, 64)
    asked = []

    def cancel_second(frame_count=2):
        asked.append(True)
        return len(asked) >= frame_count

    stream = iter_frame_geometry(mesh, walk, cam, frames=[0, 1, 2], renderer=renderer,
                                 pipelined=False, cancelled=cancel_second)
    # A frame is handed out once the next one is rendered: frame 1's check stops the run
    # before its curves are traced (and before frame 0 is handed out).
    with pytest.raises(FrameCancelled, match="frame 1"):
        list(stream)
    assert len(asked) == 2
    kept = list(iter_frame_geometry(mesh, walk, cam, frames=[0, 1], renderer=renderer,
                                    pipelined=False, cancelled=lambda: False))
    assert [g.frame for g in kept] == [0, 1] and all(len(g.curves.curves) for g in kept)
