"""Skeleton edits: hard from their frame on, the edited joint lands where asked."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.motion._default_motions import default_motion
from sheetanim.motion._skeleton_edits import SkeletonEdit, apply_skeleton_edits
from sheetanim.render._skinning import skin
from sheetanim.template import load_template


@pytest.fixture(scope="module")
def template():
    return load_template()


@pytest.fixture(scope="module")
def walk(template):
    return default_motion("walk", template.skeleton)


def _camera(motion, frame):
    return Camera.framing(motion.positions[frame], 30, 10, 384, 384)


def _reachable_target(motion, cam, frame, joint, pivot, turn_deg):
    """A pixel target the bones can reach: the joint's image position turned about the
    pivot's and pulled 5% toward it (bone lengths are fixed)."""
    sk = motion.skeleton
    j_px, p_px = cam.project(motion.positions[frame, [sk.index(joint), sk.index(pivot)]])
    a = np.radians(turn_deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return p_px + 0.95 * rot @ (j_px - p_px)


@pytest.mark.parametrize("joint, pivot, turn", [
    ("left_wrist", "left_shoulder", 10.0), ("right_ankle", "right_hip", -8.0),
    ("left_elbow", "left_shoulder", 12.0), ("spine", "pelvis", 6.0),
    ("pelvis", "left_hip", 5.0), ("head_top", "head", -10.0),
])
def test_edit_at_frame_10_changes_frames_10_on_and_lands_where_asked(template, walk, joint,
                                                                     pivot, turn):
    cam = _camera(walk, 10)
    j = walk.skeleton.index(joint)
    target = _reachable_target(walk, cam, 10, joint, pivot, turn)
    edited = apply_skeleton_edits(walk, [SkeletonEdit(10, joint, target, cam)])
    np.testing.assert_allclose(cam.project(edited.positions[10, j][None])[0], target, atol=1e-6)
    before = skin(template, walk.rotations, walk.root_positions)
    after = skin(template, edited.rotations, edited.root_positions)
    moved = np.abs(after - before).max(axis=(1, 2))
    assert np.all(moved[:10] == 0.0)
    assert np.all(moved[10:] > 1e-4)
    assert edited.frames == walk.frames and edited.fps == walk.fps


def test_out_of_reach_target_aims_the_bone(walk):
    cam = _camera(walk, 10)
    sk = walk.skeleton
    j, p = sk.index("left_elbow"), sk.index("left_shoulder")
    now, pivot = cam.project(walk.positions[10, [j, p]])
    target = pivot + 3.0 * (now - pivot) + [0.0, 10.0]  # three bone lengths away
    edited = apply_skeleton_edits(walk, [SkeletonEdit(10, "left_elbow", target, cam)])
    got = cam.project(edited.positions[10, j][None])[0]
    aim = (target - pivot) / np.linalg.norm(target - pivot)
    assert np.dot((got - pivot) / np.linalg.norm(got - pivot), aim) > 0.999
    assert np.linalg.norm(got - target) < np.linalg.norm(now - target)


def test_world_targets_and_bone_lengths(walk):
    j = walk.skeleton.index("right_wrist")
    target = walk.positions[12, j] + [0.05, 0.08, 0.1]
    edited = apply_skeleton_edits(walk, [SkeletonEdit(12, "right_wrist", target)])
    np.testing.assert_allclose(edited.positions[12, j], target, atol=1e-9)
    # Rotations only: every bone keeps its length in every frame.
    sk = walk.skeleton
    for frame in (0, 12, walk.frames - 1):
        for k in range(1, len(sk)):
            p = sk.parents[k]
            assert np.linalg.norm(edited.positions[frame, k] - edited.positions[frame, p]) == \
                pytest.approx(np.linalg.norm(sk.offsets[k]), abs=1e-9)


def test_a_later_edit_refines_an_earlier_one(walk):
    sk = walk.skeleton
    j = sk.index("left_ankle")
    first = walk.positions[5, j] + [0.0, 0.05, 0.02]
    second = walk.positions[20, j] + [0.03, 0.0, -0.04]
    edits = [SkeletonEdit(20, "left_ankle", second), SkeletonEdit(5, "left_ankle", first)]
    edited = apply_skeleton_edits(walk, edits)
    np.testing.assert_allclose(edited.positions[5, j], first, atol=1e-9)
    np.testing.assert_allclose(edited.positions[20, j], second, atol=1e-9)
    np.testing.assert_allclose(edited.rotations[:5], walk.rotations[:5])


def test_bad_edits_raise(walk):
    with pytest.raises(InputError):
        SkeletonEdit(-1, "head", (0.0, 0.0, 0.0))
    with pytest.raises(InputError) as err:
        SkeletonEdit(0, "head", (10.0, 10.0))
    assert err.value.argument == "camera"
    with pytest.raises(InputError):
        SkeletonEdit(0, "head", (1.0, np.nan, 0.0))
    with pytest.raises(InputError):
        apply_skeleton_edits(walk, [SkeletonEdit(walk.frames, "head", (0.0, 1.0, 0.0))])
    with pytest.raises(InputError):
        apply_skeleton_edits(walk, [SkeletonEdit(0, "tail", (0.0, 1.0, 0.0))])
