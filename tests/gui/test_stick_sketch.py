"""The Qt-free stick-figure sketch: snapping, part recognition, length control, thickness."""

from __future__ import annotations

import numpy as np
import pytest
from sheetanim_gui.stick_sketch import StickSketch, stick_reference

from sheetanim.skeleton import canonical_skeleton

BONES = (("pelvis", "chest"), ("chest", "neck"), ("neck", "head"),
         ("chest", "left_shoulder"), ("left_shoulder", "left_elbow"),
         ("left_elbow", "left_wrist"), ("chest", "right_shoulder"),
         ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
         ("pelvis", "left_hip"), ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
         ("pelvis", "right_hip"), ("right_hip", "right_knee"), ("right_knee", "right_ankle"))
PPM = 200.0


@pytest.fixture
def sketch():
    sk = canonical_skeleton()
    return StickSketch(stick_reference(sk.names, sk.rest_positions, BONES, PPM))


def _length(sketch, child):
    return sketch.reference.pixel_length(child)


def test_first_stroke_is_the_torso_whichever_way_it_is_drawn(sketch):
    torso = _length(sketch, "chest")
    got = sketch.add_stroke([(256, 200), (256, 200 + 0.8 * torso)])  # drawn downward
    assert got.kind == "bone" and (got.parent, got.child) == ("pelvis", "chest")
    assert sketch.joints["pelvis"][1] > sketch.joints["chest"][1]  # the pelvis is lower
    assert sketch.bone("chest").foreshortened


def test_parts_are_recognised_from_the_direction_at_a_branching_joint(sketch):
    sketch.add_stroke([(256, 300), (256, 300 - _length(sketch, "chest"))])
    chest = sketch.joints["chest"]
    up = sketch.recognise(chest + (2, 3), chest + (0, -30))
    right_of_image = sketch.recognise(chest, chest + (30, -25))
    left_of_image = sketch.recognise(chest, chest + (-30, -25))
    assert up.child == "neck"
    # Facing the viewer, the figure's left is on the image's right.
    assert right_of_image.child == "left_shoulder"
    assert left_of_image.child == "right_shoulder"
    pelvis = sketch.joints["pelvis"]
    assert sketch.recognise(pelvis, pelvis + (-15, 5)).child == "right_hip"
    assert sketch.recognise(pelvis, pelvis + (15, 5)).child == "left_hip"


def test_a_stroke_drawn_toward_a_joint_is_the_same_bone(sketch):
    sketch.add_stroke([(256, 300), (256, 240)])
    pelvis = sketch.joints["pelvis"]
    got = sketch.add_stroke([pelvis + (14, 6), pelvis + (1, 1)])
    assert (got.kind, got.parent, got.child, got.new) == ("bone", "pelvis", "left_hip",
                                                          "left_hip")
    assert np.allclose(sketch.joints["left_hip"], pelvis + (14, 6))


def test_too_long_a_bone_is_clamped_to_its_true_length(sketch):
    sketch.add_stroke([(256, 300), (256, 240)])
    pelvis = sketch.joints["pelvis"]
    sketch.add_stroke([pelvis, pelvis + (15, 4)])
    hip = sketch.joints["left_hip"]
    thigh = _length(sketch, "left_knee")
    got = sketch.add_stroke([hip, hip + (0, 2 * thigh)])
    assert got.child == "left_knee" and got.clamped
    assert np.isclose(np.linalg.norm(sketch.joints["left_knee"] - hip), thigh)
    assert sketch.bone("left_knee").full and sketch.bone("left_knee").clamped
    assert "clamped" in got.message


def test_chain_ends_refuse_more_bones_and_loose_strokes_are_rejected(sketch):
    sketch.add_stroke([(256, 300), (256, 240)])
    chest = sketch.joints["chest"]
    sketch.add_stroke([chest, chest + (0, -40)])
    neck = sketch.joints["neck"]
    sketch.add_stroke([neck, neck + (0, -20)])
    head = sketch.joints["head"]
    got = sketch.add_stroke([head, head + (0, -30)])
    assert got.kind == "rejected" and "chain end" in got.message
    assert sketch.add_stroke([(10, 10), (60, 60)]).kind == "rejected"
    assert len(sketch.bones) == 3


def test_strokes_over_a_bone_or_a_joint_count_as_thickness_and_undo(sketch):
    sketch.add_stroke([(256, 300), (256, 240)])
    chest = sketch.joints["chest"]
    sketch.add_stroke([chest, chest + (40, 0)])
    # Along the drawn bone, not from a joint: thickness on the bone (its child joint).
    got = sketch.add_stroke([chest + (12, 3), chest + (30, -3)])
    assert (got.kind, got.child) == ("thickness", "left_shoulder")
    shoulder = sketch.joints["left_shoulder"]
    assert sketch.add_stroke([shoulder + (3, 0), shoulder + (-3, 4)]).kind == "thickness"
    assert sketch.thickness == {"left_shoulder": 2}
    assert sketch.undo() and sketch.thickness == {"left_shoulder": 1}
    assert sketch.undo() and sketch.undo() and sketch.thickness == {}
    assert set(sketch.joints) == {"pelvis", "chest"}


def test_a_whole_figure_in_any_order_and_back_from_its_joints(sketch):
    strokes = [((256, 300), (256, 240)), ("pelvis", (-18, 4)), ("right_hip", (-3, 80)),
               ("chest", (0, -40)), ("neck", (0, -20)), ("chest", (-30, -2)),
               ("right_knee", (0, 80)), ("pelvis", (18, 4)), ("left_hip", (2, 80)),
               ("left_knee", (0, 80)), ("chest", (30, -2)), ("left_shoulder", (40, 30)),
               ("left_elbow", (30, 30)), ("right_shoulder", (-50, 10)),
               ("right_elbow", (-20, -40))]
    for a, b in strokes:
        if isinstance(a, str):
            a, b = sketch.joints[a], sketch.joints[a] + b
        assert sketch.add_stroke([a, b]).kind == "bone"
    assert sketch.complete and len(sketch.joints) == 16
    copy = StickSketch.from_joints(sketch.reference, sketch.positions(), {"head": 1})
    assert copy.complete and copy.thickness == {"head": 1}
    assert {b.child: round(b.drawn, 6) for b in copy.bones} == {
        b.child: round(b.drawn, 6) for b in sketch.bones}
