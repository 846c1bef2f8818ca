"""Joints files: JSON and AnimatedDrawings char_cfg.yaml, validation, round trip."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.joints_file import SwappedJointsWarning, read_joints_file, write_joints_file
from sheetanim.sheet._joint_placement import REQUIRED_SHEET_JOINTS
from sheetanim.sheet._views import ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS


def _front_table():
    """Required joints of a standing figure, the character's left on the image's right."""
    table = {}
    for name in REQUIRED_SHEET_JOINTS:
        x = 100.0
        if name.startswith("left_"):
            x += 30.0
        elif name.startswith("right_"):
            x -= 30.0
        table[name] = [x, 50.0 + 10 * len(table)]
    return table


def test_json_two_views_round_trip(tmp_path):
    path = tmp_path / "joints.json"
    path.write_text(json.dumps({"front": _front_table(), "side": _front_table()}))
    joints = read_joints_file(path)
    assert set(joints) == {"front", "side"}
    assert joints["front"].names == CANONICAL_JOINTS
    assert joints["front"].get("spine") is None
    np.testing.assert_allclose(joints["front"].get("left_knee"), _front_table()["left_knee"])
    out = tmp_path / "out" / "again.json"
    write_joints_file(out, joints)
    again = read_joints_file(out)
    np.testing.assert_array_equal(again["side"].positions, joints["side"].positions)


def test_bare_json_is_front_only(tmp_path):
    path = tmp_path / "j.json"
    path.write_text(json.dumps(_front_table()))
    assert set(read_joints_file(path)) == {"front"}


def test_unknown_and_missing_joints_name_the_file(tmp_path):
    table = _front_table()
    table["left_ear"] = [1, 2]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(table))
    with pytest.raises(InputError, match=r"left_ear.*expected pelvis") as info:
        read_joints_file(path)
    assert "bad.json" in str(info.value)
    table = _front_table()
    del table["right_wrist"], table["head"]
    path.write_text(json.dumps(table))
    with pytest.raises(InputError, match="right_wrist, head"):
        read_joints_file(path)


def test_malformed_position_and_broken_json(tmp_path):
    table = _front_table()
    table["pelvis"] = [1, "x"]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(table))
    with pytest.raises(InputError, match="pelvis"):
        read_joints_file(path)
    path.write_text('{"front": {\n  "pelvis": [1, 2],\n')
    with pytest.raises(InputError, match="not valid JSON") as info:
        read_joints_file(path)
    assert info.value.line == 3


@pytest.mark.parametrize("value", ["9" * 400, "1e308", "-2e6"])
def test_coordinates_beyond_a_million_pixels_are_refused(tmp_path, value):
    # A 400-digit integer was a TypeError from np.isfinite; 1e308 was taken.
    table = _front_table()
    table["pelvis"] = ["X", 60.0]
    path = tmp_path / "far.json"
    path.write_text(json.dumps(table).replace('"X"', value))
    with pytest.raises(InputError, match=r"pelvis.*within 1e\+06 px"):
        read_joints_file(path)


def test_swapped_left_right_warns_or_is_fixed(tmp_path):
    table = _front_table()
    for part in ("shoulder", "elbow"):
        table[f"left_{part}"], table[f"right_{part}"] = (table[f"right_{part}"],
                                                         table[f"left_{part}"])
    path = tmp_path / "swapped.json"
    path.write_text(json.dumps(table))
    with pytest.warns(SwappedJointsWarning, match="shoulder, elbow"):
        joints = read_joints_file(path)
    assert joints["front"].get("left_shoulder")[0] < joints["front"].get("right_shoulder")[0]
    fixed = read_joints_file(path, fix_swaps=True)["front"]
    assert fixed.get("left_shoulder")[0] > fixed.get("right_shoulder")[0]
    assert fixed.get("left_elbow")[0] > fixed.get("right_elbow")[0]


def test_write_refuses_non_view_joints(tmp_path):
    with pytest.raises(InputError):
        write_joints_file(tmp_path / "x.json", {"top": ViewJoints("front", ("pelvis",),
                                                                   np.zeros((1, 2)))})


@pytest.mark.parametrize("char", ["char1", "char2", "char3", "char4"])
def test_animated_drawings_char_cfg(shared_data, char):
    path = shared_data / "drawings" / "animateddrawings" / char / "char_cfg.yaml"
    joints = read_joints_file(path)
    front = joints["front"]
    assert set(joints) == {"front"}
    for name in REQUIRED_SHEET_JOINTS + ("chest",):
        assert front.get(name) is not None
    for name in ("spine", "neck", "left_clavicle", "left_hand", "left_toe", "head_top"):
        assert front.get(name) is None
    # Their left is on the image's right, as in the canonical front view.
    assert front.get("left_shoulder")[0] > front.get("right_shoulder")[0]
    assert front.get("head")[1] < front.get("chest")[1] < front.get("pelvis")[1]


def test_animated_drawings_char1_values(shared_data):
    path = shared_data / "drawings" / "animateddrawings" / "char1" / "char_cfg.yaml"
    front = read_joints_file(path)["front"]
    np.testing.assert_array_equal(front.get("head"), [231, 119])       # AD 'neck'
    np.testing.assert_array_equal(front.get("right_wrist"), [46, 311])  # AD 'right_hand'
    np.testing.assert_array_equal(front.get("left_ankle"), [409, 549])  # AD 'left_foot'
