"""The Qt-free key-pose track: where keys go, editing, timing and the motion they make."""

from __future__ import annotations

import numpy as np
import pytest
from sheetanim_gui import key_pose_track as track
from sheetanim_gui.stick_sketch import StickSketch

from sheetanim.errors import InputError
from sheetanim.skeleton import canonical_skeleton

SKELETON = canonical_skeleton()
PPM = track.stage_scale(SKELETON, 512)


def _sketch(lean: float = 0.0) -> StickSketch:
    """The rest pose, arms down, drawn front-on (the pelvis at (256, 300))."""
    names = SKELETON.names
    rest = {n: SKELETON.rest_positions[i] - SKELETON.rest_positions[0]
            for i, n in enumerate(names)}
    for side, sign in (("left", 1), ("right", -1)):
        rest[f"{side}_elbow"] = rest[f"{side}_shoulder"] + (0.03 * sign, -0.27, 0)
        rest[f"{side}_wrist"] = rest[f"{side}_elbow"] + (lean * sign, -0.25, 0)
    ref = track.character_reference(SKELETON, PPM)
    px = {n: (256 + rest[n][0] * PPM, 300 - rest[n][1] * PPM) for n in ref.joints}
    return StickSketch.from_joints(ref, px)


def _keys(frames=(0, 30, 60)):
    keys = None
    for frame in frames:
        sketch = _sketch(0.05 * frame / 30)
        keys = track.with_pose(keys, track.sketched_pose(sketch, track.lift(sketch, frame),
                                                         frame), PPM)
    return keys


def test_the_bones_are_the_libraries_stick_figure_torso_first():
    bones = track.stick_bones()
    assert bones[0] == ("pelvis", "chest") and len(bones) == 15
    assert ("left_elbow", "left_wrist") in bones and ("chest", "right_shoulder") in bones


def test_an_incomplete_sketch_is_not_lifted():
    sketch = _sketch()
    sketch.undo()
    with pytest.raises(InputError, match="frame 4: draw the bone right_knee → right_ankle"):
        track.lift(sketch, 3)


def test_a_lifted_key_keeps_the_drawing_and_reads_back_as_a_sketch():
    keys = _keys((0,))
    pose = keys.poses[0]
    assert pose.positions.shape == (16, 3)
    np.testing.assert_allclose(pose.positions[pose.names.index("pelvis")], 0)
    again = track.sketch_of(pose, track.character_reference(SKELETON, PPM))
    assert again.complete and np.allclose(again.joints["head"], _sketch().joints["head"])


def test_new_keys_go_at_a_free_frame_or_a_second_after_the_last():
    assert track.next_frame(None, 7) == 7
    keys = _keys((0, 30))
    assert track.next_frame(keys, 30) == 60 and track.next_frame(keys, 0) == 60
    assert track.next_frame(keys, 12) == 12  # between two keys


def test_moving_deleting_and_retiming_keys():
    keys = _keys()
    moved = track.moved_pose(keys, 30, 40)
    assert [p.frame for p in moved.poses] == [0, 40, 60]
    with pytest.raises(InputError, match="frame 61 holds a key pose"):
        track.moved_pose(keys, 30, 60)
    assert [p.frame for p in track.without_pose(keys, 0).poses] == [30, 60]
    assert [p.frame for p in track.evenly_timed(keys, 0.5).poses] == [0, 15, 30]
    with pytest.raises(InputError, match="drawn path"):
        track.acted_timing(keys)
    xs = np.linspace(0, 300, 31)
    path = np.column_stack([xs, np.full(31, 400.0)])
    # Drawn fast over the first half, slowly over the second: the last key comes late.
    seconds = np.concatenate([np.linspace(0, 0.5, 16), np.linspace(0.6, 3.0, 15)])
    acted = track.acted_timing(track.with_path(keys, path, seconds))
    assert [p.frame for p in acted.poses] == [0, 15, 90]


def test_the_keys_motion_follows_the_path_and_lasts_to_the_last_key():
    keys = _keys()
    still = track.keys_motion(keys, SKELETON)
    assert still.frames == 61 and still.fps == 30
    xs = np.linspace(100, 400, 31)
    walked = track.keys_motion(track.with_path(keys, np.column_stack([xs, np.full(31, 420.0)]),
                                               np.linspace(0, 2, 31)), SKELETON)
    travel = walked.root_positions[-1] - walked.root_positions[0]
    np.testing.assert_allclose(travel, [300 / PPM, 0, 0], atol=1e-6)


def test_keys_sit_along_the_path_at_even_shares_and_the_key_before_is_the_onion_skin():
    keys = _keys()
    assert track.path_key_points(keys).shape == (0, 2)
    path = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    np.testing.assert_allclose(track.path_key_points(track.with_path(keys, path, [0, 1, 2])),
                               [[0, 0], [100, 0], [100, 100]])
    assert track.drawing_before(keys, 0) == {}
    onion = track.drawing_before(keys, 45)
    np.testing.assert_allclose(onion["head"], keys.poses[1].drawn[keys.poses[1].names.index(
        "head")])


def test_only_foreshortened_ambiguous_bones_are_highlighted_and_corrections_named():
    drawn = _sketch().positions()
    elbow, wrist = np.array(drawn["left_elbow"]), np.array(drawn["left_wrist"])
    drawn["left_wrist"] = elbow + 0.5 * (wrist - elbow)  # the forearm points in or out
    sketch = StickSketch.from_joints(track.character_reference(SKELETON, PPM), drawn)
    lifted = track.lift(sketch, 0)
    assert sketch.bone("left_wrist").foreshortened and sketch.bone("left_knee").full
    fake = type(lifted)(lifted.names, lifted.positions, ("left_knee", "left_wrist"), (),
                        lifted.positions, lifted.settled_by, lifted.origin,
                        lifted.pixels_per_metre)
    assert track.ambiguous_bones(sketch, fake) == {"left_wrist"}
    moved = lifted.positions.copy()
    moved[lifted.names.index("left_wrist")] += (0, 0, 0.1)
    corrected = type(lifted)(lifted.names, moved, (), (), lifted.positions,
                             lifted.settled_by, lifted.origin, lifted.pixels_per_metre)
    assert track.moved_by_correction(corrected) == {"left_wrist"}
