"""Strokes redrawn and details drawn over generated frames (the registered example, real
renders): bound to the mesh, they replace one frame's bone lines at any size, or show as
details in every frame."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.animation._frames import iter_animation_frames
from sheetanim.animation._redraws import assign_bones, bind_frame_detail, bind_frame_redraw
from sheetanim.appearance import FrameDetail, FrameDrawings, FrameRedraw
from sheetanim.errors import InputError
from sheetanim.strokes._stroke import Stroke

RED = (0.9, 0.05, 0.05, 1.0)
FRAME = 4


def _job(example, size=256, project=None, **kwargs):
    from sheetanim.animation._setup import job_from_project
    from sheetanim.motion._default_motions import default_motion
    from sheetanim.render._camera_paths import CameraPath

    base, image, renderer = example
    project = project or base
    walk = default_motion("walk", project.registered_mesh.skeleton)
    options = {"lines": False, "colour": False, **kwargs}
    return job_from_project(project, walk, size=(size, size), frames=(0, 8),
                            camera=CameraPath.fixed(20.0), sheet_image=image,
                            renderer=renderer, **options)


def _frames(job, renderer, frames=range(FRAME - 1, FRAME + 2)):
    return {f.frame: f for f in iter_animation_frames(job, frames, renderer=renderer)}


def _longest_curve(geometry):
    return max(geometry.curves, key=lambda c: len(c.points))


def _redraw_of(example, geometry, shift=(3.0, 0.0)):
    """A red stroke along the frame's longest curve, a few pixels beside it."""
    _, _, renderer = example
    curve = _longest_curve(geometry)
    points = curve.points[: max(len(curve.points) // 2, 8)] + shift
    stroke = Stroke.from_points(points, 3.0, RED)
    mesh = example[0].registered_mesh
    redraw = bind_frame_redraw([stroke], geometry.frame, geometry.vertices, mesh,
                               geometry.camera, renderer, geometry.curves)
    return redraw, stroke, curve.bone


def _red(layer):
    rgb = layer[..., :3].astype(int)
    return (layer[..., 3] > 100) & (rgb[..., 0] > 150) & (rgb[..., 1] < 90)


def _with_drawings(project, drawings):
    return project.with_layers(frame_drawings=drawings)


def test_a_redraw_replaces_its_bone_in_its_frame_only(example):
    project, _, renderer = example
    plain = _frames(_job(example), renderer)
    redraw, stroke, bone = _redraw_of(example, plain[FRAME].geometry)
    assert redraw.frame == FRAME and redraw.bones.tolist() == [bone]
    job = _job(example, project=_with_drawings(project, FrameDrawings((redraw,))))
    assert job.redraws is not None and job.redraws.redrawn_frames == {FRAME}
    drawn = _frames(job, renderer)
    for f in (FRAME - 1, FRAME + 1):
        assert np.array_equal(drawn[f].lines, plain[f].lines)
    red = _red(drawn[FRAME].lines)
    assert not _red(plain[FRAME].lines).any()
    # Ink along the drawn stroke: most of its samples land on red pixels.
    px = np.floor(stroke.points).astype(int)
    assert red[px[:, 1], px[:, 0]].mean() > 0.8
    # The bone's plain line is gone, the other bones keep theirs.
    others = [c for c in plain[FRAME].geometry.curves if c.bone != bone]
    assert len(drawn[FRAME].strokes) == len(others) + 1
    ink = drawn[FRAME].lines[..., 3] > 0
    for curve in others[:5]:
        p = np.floor(curve.points).astype(int)
        assert ink[p[:, 1], p[:, 0]].mean() > 0.9
    # An export of the job with the redraw does not resume the one without it.
    from sheetanim.animation._export import ExportOptions, job_fingerprint

    assert job_fingerprint(job, ExportOptions()) != job_fingerprint(_job(example),
                                                                    ExportOptions())


def test_a_redraw_is_placed_at_another_size(example):
    project, _, renderer = example
    geometry = _frames(_job(example), renderer, range(FRAME, FRAME + 1))[FRAME].geometry
    redraw, stroke, _ = _redraw_of(example, geometry)
    job = _job(example, size=512, project=_with_drawings(project, FrameDrawings((redraw,))))
    frame = _frames(job, renderer, range(FRAME, FRAME + 1))[FRAME]
    red = _red(frame.lines)
    # Same camera path fitted at twice the size: the stroke lands at twice its pixels.
    px = np.floor(stroke.points * 2.0).astype(int)
    near = np.zeros_like(red)
    near[px[:, 1], px[:, 0]] = True
    import cv2

    near = cv2.dilate(near.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    assert red[near].sum() > 0.8 * red.sum() and red.sum() > 2 * len(px)


def test_a_redraw_with_synthesized_strokes_and_smoothing(example):
    project, _, renderer = example
    styled = _frames(_job(example, size=160, lines=True), renderer)
    redraw, _, _bone = _redraw_of(example, styled[FRAME].geometry)
    job = _job(example, size=160, lines=True,
               project=_with_drawings(project, FrameDrawings((redraw,))))
    drawn = _frames(job, renderer)
    assert np.array_equal(drawn[FRAME + 1].lines, styled[FRAME + 1].lines)
    assert _red(drawn[FRAME].lines).sum() > 20 and not _red(styled[FRAME].lines).any()


def test_a_detail_drawn_on_a_frame_shows_in_other_frames(example):
    project, _, renderer = example
    geometry = _frames(_job(example), renderer, range(FRAME, FRAME + 1))[FRAME].geometry
    mask = geometry.buffers.mask
    ys, xs = np.nonzero(mask)
    centre = np.array([xs.mean(), ys.min() + 0.45 * (ys.max() - ys.min())])  # the chest
    stroke = Stroke.from_points(centre + [[-6, 0], [0, 2], [6, 0]], 2.5, RED)
    detail = bind_frame_detail([stroke], FRAME, geometry.vertices, project.registered_mesh,
                               geometry.camera, renderer)
    assert isinstance(detail, FrameDetail) and len(detail.bound) > 5
    job = _job(example, project=_with_drawings(project, FrameDrawings(details=(detail,))))
    assert job.redraws is None and job.details is not None
    frames = _frames(job, renderer, range(0, 8))
    for f in (0, FRAME, 7):
        assert _red(frames[f].details).sum() > 10, f
    assert not _red(frames[0].lines).any()


def test_records_round_trip_through_the_project_file(example, tmp_path):
    from sheetanim.io.project_file import load_project, save_project
    from sheetanim.io.project_records import (
        frame_drawings_from_record,
        frame_drawings_record,
    )

    project, _, renderer = example
    geometry = _frames(_job(example), renderer, range(FRAME, FRAME + 1))[FRAME].geometry
    redraw, _, _ = _redraw_of(example, geometry)
    detail = FrameDetail(2, redraw.bound)
    drawings = FrameDrawings((redraw,), (detail,))
    again = frame_drawings_from_record(frame_drawings_record(drawings))
    assert again.redraws[0].frame == FRAME and again.details[0].frame == 2
    assert np.array_equal(again.redraws[0].bones, redraw.bones)
    assert np.allclose(again.redraws[0].bound.barycentric, redraw.bound.barycentric, atol=1e-6)
    folder = save_project(_with_drawings(project, drawings), tmp_path / "hero.sheetanim")
    loaded = load_project(folder).layers.frame_drawings
    assert isinstance(loaded, FrameDrawings)
    assert loaded.redraws[0].bound.faces.tolist() == redraw.bound.faces.tolist()
    # A broken record is an InputError naming the file.
    import json

    path = folder / "project.json"
    data = json.loads(path.read_text())
    data["layers"]["frame_drawings"]["redraws"][0]["bones"] = [1, 2, 3]
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as error:
        load_project(folder)
    assert str(error.value.path) == str(path) and "redraws[0]" in error.value.message


def test_bad_input_is_refused(example):
    from sheetanim.render._bone_curves import FrameCurves

    _project, _, _ = example
    stroke = Stroke.from_points([[0, 0], [5, 5]])
    with pytest.raises(InputError):
        assign_bones([stroke], FrameCurves((), 64, 64))
    with pytest.raises(InputError):
        FrameRedraw(-1, [0], None)
    with pytest.raises(InputError):
        FrameDrawings((stroke,))
