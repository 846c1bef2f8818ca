"""Tests for the MakeHuman / MPFB2 file readers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.makehuman import (
    read_mhskel,
    read_mpfb_rig,
    read_obj_groups,
    read_weights,
)

_OBJ = """# two groups
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
vt 0 0
g body
f 1/1 2/1 3/1 4/1
g helper
f -1 2 3
"""


def test_obj_groups_fan_quads_and_keep_groups(tmp_path):
    path = tmp_path / "m.obj"
    path.write_text(_OBJ)
    obj = read_obj_groups(path)
    assert obj.vertices.shape == (5, 3)
    np.testing.assert_array_equal(obj.group_faces["body"], [[0, 1, 2], [0, 2, 3]])
    np.testing.assert_array_equal(obj.group_faces["helper"], [[4, 1, 2]])
    np.testing.assert_array_equal(obj.group_vertices("body"), [0, 1, 2, 3])
    with pytest.raises(InputError, match="no face group 'hair'"):
        obj.group_vertices("hair")


def test_obj_errors_name_file_and_line(tmp_path):
    path = tmp_path / "bad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    with pytest.raises(InputError) as info:
        read_obj_groups(path)
    assert info.value.line == 3 and info.value.path == str(path)
    path.write_text("v 0 zero 0\n")
    with pytest.raises(InputError, match="line 1"):
        read_obj_groups(path)
    with pytest.raises(InputError, match="file not found"):
        read_obj_groups(tmp_path / "absent.obj")


def _write_json(path, data):
    path.write_text(json.dumps(data))
    return path


def test_mhskel_and_weights_parse(tmp_path):
    skel = _write_json(tmp_path / "s.mhskel", {
        "bones": {"b": {"head": "b_h", "tail": "b_t", "parent": "a"},
                  "a": {"head": "a_h", "tail": "b_h", "parent": None}},
        "joints": {"a_h": [0], "b_h": [1, 2], "b_t": [3]}})
    mh = read_mhskel(skel)
    assert mh.bone_names == ("b", "a")
    assert mh.bones[0].parent == "a" and mh.bones[1].parent is None
    np.testing.assert_array_equal(mh.joints["b_h"], [1, 2])
    w = read_weights(_write_json(tmp_path / "w.mhw", {"weights": {"a": [[0, 0.5], [2, 1.5]]}}))
    verts, weights = w.bone_weights["a"]
    np.testing.assert_array_equal(verts, [0, 2])
    np.testing.assert_allclose(weights, [0.5, 1.5])


def test_mhskel_and_weights_errors(tmp_path):
    bad = tmp_path / "bad.mhskel"
    bad.write_text('{"bones": {\n  "a": }')
    with pytest.raises(InputError, match="not valid JSON") as info:
        read_mhskel(bad)
    assert info.value.line == 2
    dangling = _write_json(tmp_path / "d.mhskel", {
        "bones": {"a": {"head": "x", "tail": "y"}}, "joints": {"x": [0]}})
    with pytest.raises(InputError, match="tail joint 'y' is not in 'joints'"):
        read_mhskel(dangling)
    with pytest.raises(InputError, match="'weights'"):
        read_weights(_write_json(tmp_path / "w.mhw", {"bones": {}}))
    with pytest.raises(InputError, match="bone 'a'"):
        read_weights(_write_json(tmp_path / "w2.mhw", {"weights": {"a": [[0, -1.0]]}}))


def test_mpfb_rig_wrapped_and_bare(tmp_path):
    spec = {"a": {"parent": "", "head": {"strategy": "CUBE", "cube_name": "joint-a"},
                  "tail": {"strategy": "MEAN", "vertex_indices": [1, 2]}}}
    for data in (spec, {"bones": spec, "scale_factor": 0.1}):
        (bone,) = read_mpfb_rig(_write_json(tmp_path / "r.json", data))
        assert bone.parent is None and bone.head.cube_name == "joint-a"
        assert bone.tail.vertex_indices == (1, 2)
    spec["a"]["tail"] = {"strategy": "MEAN"}
    with pytest.raises(InputError, match="vertex_indices"):
        read_mpfb_rig(_write_json(tmp_path / "r.json", spec))


def test_real_makehuman_files(shared_data):
    root = shared_data / "meshes" / "makehuman"
    obj = read_obj_groups(root / "base.obj")
    assert obj.vertices.shape == (19158, 3)
    assert len(obj.group_faces) == 139
    assert obj.group_faces["body"].shape == (2 * 13378, 3)  # quads fanned into triangles
    assert len(obj.group_vertices("body")) == 13380
    mh = read_mhskel(root / "default.mhskel")
    assert len(mh.bones) == 163 and len(mh.joints) == 326
    assert max(int(v.max()) for v in mh.joints.values()) < len(obj.vertices)
    w = read_weights(root / "default_weights.mhw")
    assert len(w.bone_weights) == 139 and set(w.bone_weights) <= set(mh.bone_names)


def test_real_mpfb_rigs(shared_data):
    root = shared_data / "meshes" / "mpfb2_rigs"
    obj = read_obj_groups(shared_data / "meshes" / "makehuman" / "base.obj")
    for name, count in (("cmu_mb", 31), ("mixamo", 52), ("game_engine", 53)):
        bones = read_mpfb_rig(root / f"rig.{name}.json")
        assert len(bones) == count
        cubes = {j.cube_name for b in bones for j in (b.head, b.tail) if j.cube_name}
        assert cubes <= set(obj.group_faces)
        assert set(read_weights(root / f"weights.{name}.json").bone_weights) <= {
            b.name for b in bones}
