"""The JSON records of a project's layers: each round-trips through JSON text, and a
malformed record is an InputError naming the entry."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sheetanim.appearance import BoundDetails, FrameDetail, FrameDrawings, FrameRedraw
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.io.camera_record import camera_from_record, camera_record
from sheetanim.io.project_records import (
    bound_details_from_record,
    bound_details_record,
    edit_record,
    edits_from_record,
    frame_drawings_from_record,
    frame_drawings_record,
    layers_from_extras,
    layers_from_record,
    layers_record,
    strokes_from_record,
    strokes_record,
)
from sheetanim.motion import SkeletonEdit, apply_skeleton_edits, default_motion
from sheetanim.project import MotionReference, ProjectLayers
from sheetanim.strokes import Stroke
from sheetanim.template import load_template


def _json(record):
    return json.loads(json.dumps(record, allow_nan=False))


def _bound():
    rng = np.random.default_rng(3)
    bary = rng.dirichlet(np.ones(3), size=4)
    return BoundDetails("front", [0, 0, 1, 1], [8, 9, 10, 11], bary, rng.normal(size=(4, 3)),
                        [1.0, 0.5, 1.0, 0.25], [2.0, 3.5], [[0, 0, 0, 1], [1, 0, 0, 0.5]],
                        180.0)


def test_cameras_round_trip_orthographic_and_perspective():
    for camera in (Camera.orthographic_view(np.zeros(3), 2.0, 30, 10, 200, 150),
                   Camera.perspective_view(np.zeros(3), 6.0, -50, 20, 200, 150)):
        back = camera_from_record(_json(camera_record(camera)))
        np.testing.assert_allclose(back.pose, camera.pose, atol=1e-12)
        assert (back.width, back.height, back.znear, back.zfar) == (
            camera.width, camera.height, camera.znear, camera.zfar)
        assert (back.xmag, back.ymag, back.yfov) == (camera.xmag, camera.ymag, camera.yfov)
    with pytest.raises(InputError, match="edit camera: expected a camera record"):
        camera_from_record({"pose": np.eye(4).tolist()}, "edit camera")
    with pytest.raises(InputError, match="expected a camera object"):
        camera_from_record([1, 2])


def test_strokes_round_trip_rounded():
    stroke = Stroke(np.array([[1.23456, 2.0], [3.0, 4.00049]]), np.array([0.123456, 1.0]),
                    2.345678, (0.1, 0.2, 0.33333, 1.0))
    (back,) = strokes_from_record(_json(strokes_record({"front": (stroke,)})), "strokes")["front"]
    assert back.points.tolist() == [[1.235, 2.0], [3.0, 4.0]]
    assert back.pressure.tolist() == [0.1235, 1.0] and back.width == 2.3457
    assert back.colour.tolist() == [0.1, 0.2, 0.3333, 1.0]
    # Written by hand: pressure, width and colour have defaults.
    (plain,) = strokes_from_record({"side": [{"points": [[0, 0], [1, 1]]}]}, "details")["side"]
    assert plain.pressure.tolist() == [1.0, 1.0] and plain.width == 2.0
    for records, message in [({"front": [{"points": [[0, 0]]}]}, r"details\.front\[0\]"),
                              ({"front": [{"width": 2}]}, r"details\.front\[0\].*'points'"),
                              ({"front": {"points": []}}, "list of strokes"),
                              ([1], "view")]:
        with pytest.raises(InputError, match=message) as err:
            strokes_from_record(records, "details")
        assert err.value.argument == "details"


def test_edits_round_trip_and_apply_the_same():
    template = load_template()
    walk = default_motion("walk", template.skeleton)
    camera = Camera.framing(walk.positions[3], 30, 10, 384, 384)
    edits = [SkeletonEdit(3, "head", (100.5, 80.25), camera),
             SkeletonEdit(7, "left_knee", (0.1, 0.5, 0.2))]
    back = edits_from_record(_json([edit_record(e) for e in edits]))
    assert [(e.frame, e.joint) for e in back] == [(3, "head"), (7, "left_knee")]
    np.testing.assert_allclose(back[0].camera.pose, camera.pose)
    assert back[0].camera.ymag == camera.ymag and back[1].camera is None
    np.testing.assert_allclose(apply_skeleton_edits(walk, back).rotations,
                               apply_skeleton_edits(walk, edits).rotations, atol=1e-9)
    for records, message in [([{"frame": 1}], r"edits\[0\].*'joint'"),
                             ([{"frame": 1, "joint": "head", "position": [1, 2]}],
                              r"edits\[0\].*camera"),
                             ([3], r"edits\[0\]: expected an edit object"),
                             ({"frame": 1}, "list")]:
        with pytest.raises(InputError, match=message) as err:
            edits_from_record(records)
        assert err.value.argument == "edits"


def test_bound_details_and_frame_drawings_round_trip():
    bound = _bound()
    back = bound_details_from_record(_json(bound_details_record(bound)))
    np.testing.assert_array_equal(back.faces, bound.faces)
    np.testing.assert_array_equal(back.stroke_index, bound.stroke_index)
    np.testing.assert_allclose(back.barycentric, bound.barycentric, atol=1e-7)
    np.testing.assert_allclose(back.offsets, bound.offsets, atol=1e-7)
    assert back.view == "front" and back.pixels_per_metre == 180.0
    drawings = FrameDrawings((FrameRedraw(4, [2, 6], bound),), (FrameDetail(9, bound),))
    again = frame_drawings_from_record(_json(frame_drawings_record(drawings)))
    assert again.redraws[0].bones.tolist() == [2, 6] and again.details[0].frame == 9
    assert not frame_drawings_from_record(None)
    with pytest.raises(InputError, match="bound details"):
        bound_details_from_record({"view": "front"})
    for record, message in [({"redraws": "no"}, r"redraws as a list"),
                            ({"redraws": [7]}, r"redraws\[0\]: expected a frame redraw"),
                            ({"details": [{"frame": 1}]}, r"details\[0\]: .*'bound'"),
                            ({"details": [{"frame": -1, "bound": bound_details_record(bound)}]},
                             r"details\[0\]: expected a frame number")]:
        with pytest.raises(InputError, match=message) as err:
            frame_drawings_from_record(record)
        assert err.value.argument == "frame_drawings"


def test_layers_round_trip_without_paint():
    paint = {"front": np.full((3, 5, 4), 9, np.uint8)}
    layers = ProjectLayers(strokes={"front": [Stroke.from_points([[0, 0], [2, 1]])]},
                           paint=paint, edits=(SkeletonEdit(1, "head", (0, 1, 0)),),
                           style="long", motion=MotionReference("a.bvh", {"head": None}, 2))
    record = _json(layers_record(layers))
    assert "paint" not in record and record["style"] == "long"
    back = layers_from_record(record, paint)
    assert list(back.strokes) == ["front"] and back.details == {}
    assert back.edits[0].joint == "head" and back.style == "long"
    assert (back.motion.path, dict(back.motion.mapping), back.motion.frame) == (
        "a.bvh", {"head": None}, 2)
    np.testing.assert_array_equal(back.paint["front"], paint["front"])
    empty = layers_from_record({}, {})
    assert empty.views() == set() and empty.style is None and empty.motion is None


def test_schema_1_extras_become_layers():
    paint = np.zeros((3, 5, 4), np.uint8)
    layers = layers_from_extras(
        {"style": "drawn", "motion": {"bvh": "walk.bvh", "mapping": {"head": "Head"}},
         "frame": 6, "edits": [], "strokes": {"front": []}}, {"colours_side": paint})
    assert layers.style == "drawn" and list(layers.paint) == ["side"]
    assert layers.motion.path == "walk.bvh" and layers.motion.frame == 6
    assert layers.strokes == {}
    # Saved before a motion was loaded: the frame alone is no motion.
    assert layers_from_extras({"frame": 3}, {}).motion is None
    with pytest.raises(InputError, match=r"unknown layers.*'colours'"):
        layers_from_extras({}, {"colours": paint})
    with pytest.raises(InputError, match=r"unknown layers.*'extra'"):
        layers_from_extras({"extra": 1}, {})


def _sketched_motion():
    from sheetanim.project import SketchedMotion, SketchedPose

    rng = np.random.default_rng(5)
    names = ("pelvis", "chest", "left_wrist")
    poses = tuple(SketchedPose(frame, names, rng.uniform(0, 512, (3, 2)),
                               rng.normal(0, 0.4, (3, 3)), {"left_wrist": frame % 3})
                  for frame in (0, 30, 75))
    return SketchedMotion(poses, 24.0, 180.0, [[10, 400], [200, 390.5], [480, 402]],
                          [0.0, 0.4, 1.25], 1.5)


def test_sketched_key_poses_round_trip_and_old_records_read_as_none():
    from sheetanim.io.project_records import key_poses_from_record, key_poses_record

    keys = _sketched_motion()
    back = key_poses_from_record(_json(key_poses_record(keys)))
    assert (back.fps, back.pixels_per_metre, back.seconds_per_key) == (24.0, 180.0, 1.5)
    np.testing.assert_allclose(back.path, keys.path)
    np.testing.assert_allclose(back.path_seconds, keys.path_seconds)
    assert [p.frame for p in back.poses] == [0, 30, 75]
    for a, b in zip(keys.poses, back.poses, strict=True):
        assert a.names == b.names and dict(a.thickness) == dict(b.thickness)
        np.testing.assert_allclose(b.drawn, a.drawn, atol=1e-3)
        np.testing.assert_allclose(b.positions, a.positions, atol=1e-6)
    layers = layers_from_record(_json(layers_record(ProjectLayers(key_poses=keys))), {})
    assert layers.key_poses.pose_at(30) is not None and layers.key_poses.pose_at(31) is None
    # A record written before key poses (no key) reads as none.
    old = layers_record(ProjectLayers())
    assert "key_poses" not in old and layers_from_record(_json(old), {}).key_poses is None


@pytest.mark.parametrize("change, needle", [
    (lambda r: r["poses"][1].update(frame=0), "frame order"),
    (lambda r: r["poses"][0]["joints"]["chest"].update(position=[0, 1]), "poses[0]"),
    (lambda r: [j.update(position=[0, 1]) for j in r["poses"][2]["joints"].values()],
     "positions"),
    (lambda r: r["poses"][0].pop("joints"), "key_poses.poses[0]"),
    (lambda r: r.update(path_seconds=[0.0, 1.0, 0.5]), "non-decreasing"),
    (lambda r: r.update(fps=0), "fps"),
])
def test_malformed_key_poses_are_input_errors(change, needle):
    record = _json(layers_record(ProjectLayers(key_poses=_sketched_motion())))
    change(record["key_poses"])
    with pytest.raises(InputError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        layers_from_record(record, {})
