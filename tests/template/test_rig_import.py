"""Tests for binding user rigs (synthetic, MakeHuman, MPFB2, glTF) to the canonical skeleton."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.io.gltf import write_gltf
from sheetanim.render._skinning import skin
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import END_JOINTS, canonical_skeleton
from sheetanim.template.rig_import import (
    SourceRig,
    canonical_bone_of_source,
    load_gltf,
    load_makehuman,
    load_mpfb_rig,
    make_source_rig,
    makehuman_source_rig,
    map_source_rig,
    rig_to_canonical,
)

CANON = canonical_skeleton()
# Extra bones a real rig has beyond the canonical joints: (name, parent, head, tail).
_EXTRAS = (
    ("upperarm_twist", "left_shoulder", (0.30, 1.41, -0.01), (0.45, 1.41, -0.01)),
    ("digit1", "left_wrist", (0.78, 1.41, -0.01), (0.84, 1.41, -0.01)),
    ("digit2", "digit1", (0.84, 1.41, -0.01), (0.90, 1.41, -0.01)),
    ("jaw", "head", (0.0, 1.58, 0.05), (0.0, 1.55, 0.10)),
    ("belly", "pelvis", (0.0, 1.0, 0.1), (0.0, 1.0, 0.15)),
)
# Everything explicit so these tests do not depend on the automatic name matcher.
_MAPPING = {n: n for n in CANON.names} | {"left_hand": "digit1"}


def _synthetic_rig(unweighted: bool = False) -> SourceRig:
    """The canonical joints as bones plus extras; one vertex per bone at its midpoint."""
    child = CANON.primary_child
    names = list(CANON.names) + [e[0] for e in _EXTRAS]
    parents = [None if p < 0 else CANON.names[p] for p in CANON.parents] + [e[1] for e in _EXTRAS]
    heads = np.r_[CANON.rest_positions, [e[2] for e in _EXTRAS]]
    tails = np.r_[np.where(child[:, None] >= 0, CANON.rest_positions[child],
                           CANON.rest_positions + [0, 0, 0.05]), [e[3] for e in _EXTRAS]]
    vertices = (heads + tails) / 2
    weights = np.eye(len(names))
    if unweighted:
        vertices = np.r_[vertices, [[0.0, 1.0, 0.16]]]  # beside the belly vertex
        weights = np.r_[weights, np.zeros((1, len(names)))]
    faces = np.array([[0, 1, 2]])
    # Children before parents on purpose: make_source_rig must reorder.
    order = np.arange(len(names))[::-1]
    return make_source_rig([names[i] for i in order], [parents[i] for i in order],
                           heads[order], tails[order], vertices, faces, weights[:, order])


def test_make_source_rig_orders_parents_first():
    rig = _synthetic_rig()
    assert rig.names[0] == "pelvis"
    assert all(rig.parents[b] < b for b in range(1, len(rig.names)))
    with pytest.raises(InputError, match="cycle"):
        make_source_rig(["a", "b"], ["b", "a"], np.zeros((2, 3)), np.zeros((2, 3)),
                        np.zeros((1, 3)), np.zeros((0, 3)), np.zeros((1, 2)))
    with pytest.raises(InputError, match="weights"):
        SourceRig(("a",), np.array([-1]), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((2, 3)),
                  np.zeros((0, 3)), np.zeros((3, 1)))


def test_source_bones_go_to_their_mapped_ancestor():
    rig = _synthetic_rig()
    assign = canonical_bone_of_source(rig, map_source_rig(rig, _MAPPING))
    got = {name: CANON.names[assign[b]] for b, name in enumerate(rig.names)}
    assert got["upperarm_twist"] == "left_shoulder"
    assert got["digit1"] == got["digit2"] == "left_wrist"  # left_hand is a chain end
    assert got["jaw"] == "head" and got["belly"] == "pelvis"
    assert got["left_knee"] == "left_knee" and got["left_hip"] == "left_hip"


def test_rig_to_canonical_synthetic():
    mesh = rig_to_canonical(_synthetic_rig(unweighted=True), _MAPPING)
    rest = mesh.skeleton.rest_positions
    non_end = [j for j, n in enumerate(CANON.names) if n not in END_JOINTS]
    np.testing.assert_allclose(rest[non_end], CANON.rest_positions[non_end])
    # A chain end mapped to a digit sits at the tip of that digit's last bone.
    np.testing.assert_allclose(rest[CANON.index("left_hand")], [0.90, 1.41, -0.01])
    np.testing.assert_allclose(mesh.weights.sum(axis=1), 1.0)
    assert not mesh.weights[:, [CANON.index(n) for n in END_JOINTS]].any()
    # The unweighted vertex copies its nearest weighted neighbour (the belly -> pelvis).
    assert mesh.vertex_bones[-1] == CANON.index("pelvis")


def test_unmapped_joint_sits_between_its_neighbours():
    mesh = rig_to_canonical(_synthetic_rig(), _MAPPING | {"spine": None})
    rest = mesh.skeleton.rest_positions
    np.testing.assert_allclose(rest[CANON.index("spine")],
                               (rest[CANON.index("pelvis")] + rest[CANON.index("chest")]) / 2)


def _stick_figure() -> RiggedMesh:
    """A vertex triangle at each canonical bone's midpoint, fully weighted to it."""
    rest = CANON.rest_positions
    child = CANON.primary_child
    bones = [j for j, n in enumerate(CANON.names) if n not in END_JOINTS]
    verts, faces, rows = [], [], []
    for j in bones:
        mid = (rest[j] + rest[child[j]]) / 2
        base = len(verts)
        verts += [mid, mid + [0.02, 0, 0], mid + [0, 0.02, 0.01]]
        faces.append([base, base + 1, base + 2])
        rows += [j] * 3
    weights = np.zeros((len(verts), len(CANON)))
    weights[np.arange(len(verts)), rows] = 1.0
    weights[0] = 0.0
    weights[0, [0, 1]] = 0.5  # one blended vertex
    return RiggedMesh(np.array(verts), np.array(faces), weights, CANON)


def test_gltf_round_trip_synthetic(tmp_path):
    mesh = _stick_figure()
    write_gltf(tmp_path / "stick.glb", mesh)
    back = load_gltf(tmp_path / "stick.glb")
    assert back.skeleton.names == CANON.names
    np.testing.assert_allclose(back.skeleton.rest_positions, CANON.rest_positions, atol=1e-6)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-6)
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_allclose(back.weights, mesh.weights, atol=1e-6)


def _rewrite_json(path, edit) -> None:
    data = path.read_bytes()
    json_len = struct.unpack_from("<I", data, 12)[0]
    gltf = json.loads(data[20:20 + json_len])
    edit(gltf)
    text = json.dumps(gltf).encode()
    text += b" " * ((-len(text)) % 4)
    binary = data[20 + json_len:]
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 20 + len(text) + len(binary))
                     + struct.pack("<II", len(text), 0x4E4F534A) + text + binary)


def test_gltf_armature_transform_and_posed_nodes(tmp_path):
    """A scaled, moved armature node (as FBX conversions leave) carries the whole bind pose;
    joints posed in the file do not change the bind pose read through the inverse binds."""
    mesh = _stick_figure()
    path = tmp_path / "stick.glb"
    write_gltf(path, mesh)

    def wrap(gltf):
        gltf["nodes"].append({"name": "Armature", "children": [0], "scale": [0.5, 0.5, 0.5],
                              "translation": [0.0, 1.0, 0.0]})
        gltf["scenes"][0]["nodes"] = [len(gltf["nodes"]) - 1, gltf["scenes"][0]["nodes"][1]]
        knee = next(i for i, n in enumerate(gltf["nodes"]) if n["name"] == "left_knee")
        gltf["nodes"][knee]["rotation"] = Rotation.from_euler("x", 60, degrees=True
                                                              ).as_quat().tolist()

    _rewrite_json(path, wrap)
    back = load_gltf(path)
    np.testing.assert_allclose(back.vertices, mesh.vertices * 0.5 + [0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(back.skeleton.rest_positions,
                               CANON.rest_positions * 0.5 + [0, 1, 0], atol=1e-6)


def test_gltf_without_humanoid_names_is_refused(tmp_path):
    mesh = _stick_figure()
    path = tmp_path / "stick.glb"
    write_gltf(path, mesh)

    def rename(gltf):
        for i, node in enumerate(gltf["nodes"]):
            node["name"] = f"bone{i}"

    _rewrite_json(path, rename)
    with pytest.raises(InputError, match="cannot place canonical joints"):
        load_gltf(path)


@pytest.fixture(scope="module")
def makehuman(shared_data):
    root = shared_data / "meshes" / "makehuman"
    return load_makehuman(root / "base.obj", root / "default.mhskel",
                          root / "default_weights.mhw")


def _pos(mesh, name):
    return mesh.skeleton.rest_positions[mesh.skeleton.index(name)]


def test_makehuman_body_and_weights(makehuman):
    m = makehuman
    assert m.vertices.shape == (13380, 3) and m.faces.shape == (26756, 3)
    np.testing.assert_allclose(m.weights.sum(axis=1), 1.0, atol=1e-9)
    height = np.ptp(m.vertices[:, 1])
    assert 1.6 < height < 1.9 and m.vertices[:, 1].min() == 0.0
    for j, name in enumerate(m.skeleton.names):
        dominant = np.count_nonzero(m.vertex_bones == j)
        if name in END_JOINTS:
            assert not m.weights[:, j].any(), name
        else:
            assert dominant >= 20, name


def test_makehuman_joints_are_anatomical(makehuman):
    m = makehuman
    y = {n: _pos(m, n)[1] for n in m.skeleton.names}
    assert y["head_top"] > y["head"] > y["neck"] > y["chest"] > y["spine"] > y["pelvis"]
    for side, sign in (("left", 1), ("right", -1)):
        for part in ("clavicle", "shoulder", "elbow", "wrist", "hand", "hip", "knee", "ankle",
                     "toe"):
            assert sign * _pos(m, f"{side}_{part}")[0] > 0.02, (side, part)
        assert y[f"{side}_hip"] > y[f"{side}_knee"] > y[f"{side}_ankle"] > y[f"{side}_toe"]
        assert _pos(m, f"{side}_toe")[2] > _pos(m, f"{side}_ankle")[2] + 0.1  # toes forward
        # A-pose: the arm hangs about 45 degrees down from the shoulder.
        arm = _pos(m, f"{side}_wrist") - _pos(m, f"{side}_shoulder")
        assert 25 < np.degrees(np.arctan2(-arm[1], abs(arm[0]))) < 65
    np.testing.assert_allclose(_pos(m, "left_knee") * [-1, 1, 1], _pos(m, "right_knee"),
                               atol=1e-6)  # the default MakeHuman body is symmetric


def _segment_distances(points, a, b):
    t = np.clip((points - a) @ (b - a) / max((b - a) @ (b - a), 1e-12), 0, 1)
    return np.linalg.norm(points - (a + t[:, None] * (b - a)), axis=1)


def test_makehuman_bone_regions_lie_along_their_bones(makehuman):
    m = makehuman
    rest, child, names = m.skeleton.rest_positions, m.skeleton.primary_child, m.skeleton.names
    bones = [j for j, n in enumerate(names) if n not in END_JOINTS]
    dist = np.stack([_segment_distances(m.vertices, rest[j], rest[child[j]]) for j in bones], 1)
    nearest = np.array(bones)[dist.argmin(axis=1)]
    for k, j in enumerate(bones):
        region = m.vertex_bones == j
        assert np.median(dist[region, k]) < 0.16, names[j]
        if names[j].startswith(("left_", "right_")):
            # Limb regions are mostly closest to their own bone (measured 0.89 .. 1.0).
            assert (nearest[region] == j).mean() > 0.85, names[j]
    heights = [m.vertices[m.vertex_bones == m.skeleton.index(n), 1].mean()
               for n in ("pelvis", "spine", "chest", "neck", "head")]
    assert np.all(np.diff(heights) > 0)


def test_makehuman_bent_knee_moves_only_the_shin_and_foot(makehuman):
    m = makehuman
    q = m.skeleton.identity_rotations()
    q[m.skeleton.index("left_knee")] = Rotation.from_euler("x", 90, degrees=True).as_quat()
    posed = skin(m, q, m.skeleton.rest_positions[0])
    moved = posed - m.vertices
    shin = m.vertex_bones == m.skeleton.index("left_knee")
    head = m.vertex_bones == m.skeleton.index("head")
    right_leg = np.isin(m.vertex_bones, [m.skeleton.index(n) for n in ("right_knee",
                                                                        "right_ankle")])
    assert moved[shin, 2].mean() < -0.1 and moved[shin, 1].mean() > 0.05  # back and up
    ankle = m.skeleton.forward_kinematics(q, m.skeleton.rest_positions[0])[1][
        m.skeleton.index("left_ankle")]
    shin_length = np.linalg.norm(_pos(m, "left_ankle") - _pos(m, "left_knee"))
    assert ankle[2] < _pos(m, "left_knee")[2] - 0.9 * shin_length
    assert np.abs(moved[head]).max() < 1e-9
    # Two right-knee vertices carry tiny left-shin weights in default_weights.mhw (0.5 %).
    assert np.abs(moved[right_leg]).max() < 0.005
    assert np.count_nonzero(np.abs(moved[right_leg]).max(axis=1) > 1e-9) <= 2


def test_makehuman_bone_assignment(shared_data, makehuman):
    root = shared_data / "meshes" / "makehuman"
    rig = makehuman_source_rig(root / "base.obj", root / "default.mhskel",
                               root / "default_weights.mhw")
    assign = canonical_bone_of_source(rig, map_source_rig(rig))
    got = {name: CANON.names[assign[b]] for b, name in enumerate(rig.names)}
    expected = {"pelvis.L": "pelvis", "upperleg01.L": "left_hip", "upperleg02.L": "left_hip",
                "lowerleg02.L": "left_knee", "foot.L": "left_ankle", "toe1-2.L": "left_ankle",
                "upperarm02.L": "left_shoulder", "lowerarm02.L": "left_elbow",
                "finger2-3.L": "left_wrist", "metacarpal1.L": "left_wrist", "jaw": "head",
                "eye.R": "head", "neck03": "neck", "clavicle.R": "right_clavicle",
                "upperleg02.R": "right_hip"}
    assert {k: got[k] for k in expected} == expected


def test_makehuman_errors(shared_data, tmp_path):
    root = shared_data / "meshes" / "makehuman"
    bad = tmp_path / "bad.mhw"
    bad.write_text(json.dumps({"weights": {"tail01": [[0, 1.0]]}}))
    with pytest.raises(InputError, match="'tail01', which is not in the skeleton") as info:
        load_makehuman(root / "base.obj", root / "default.mhskel", bad)
    assert info.value.path == str(bad)
    with pytest.raises(InputError, match="file not found"):
        load_makehuman(root / "base.obj", tmp_path / "none.mhskel", bad)


def test_makehuman_glb_round_trip(makehuman, tmp_path):
    m = makehuman
    write_gltf(tmp_path / "mh.glb", m)
    back = load_gltf(tmp_path / "mh.glb")
    np.testing.assert_allclose(back.vertices, m.vertices, atol=1e-6)
    np.testing.assert_array_equal(back.faces, m.faces)
    np.testing.assert_allclose(back.skeleton.rest_positions, m.skeleton.rest_positions,
                               atol=1e-6)
    top = np.argsort(-m.weights, axis=1)[:, :4]
    expected = np.zeros_like(m.weights)
    np.put_along_axis(expected, top, np.take_along_axis(m.weights, top, axis=1), axis=1)
    expected /= expected.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(back.weights, expected, atol=1e-6)


@pytest.mark.parametrize("name, max_gap, min_agree", [
    ("cmu_mb", 0.03, 0.99), ("mixamo", 0.08, 0.95), ("game_engine", 0.03, 0.99)])
def test_mpfb_rigs_agree_with_default(shared_data, makehuman, name, max_gap, min_agree):
    mh = shared_data / "meshes" / "makehuman"
    rigs = shared_data / "meshes" / "mpfb2_rigs"
    other = load_mpfb_rig(mh / "base.obj", rigs / f"rig.{name}.json",
                          rigs / f"weights.{name}.json")
    assert other.vertices.shape == makehuman.vertices.shape
    np.testing.assert_allclose(other.weights.sum(axis=1), 1.0, atol=1e-9)
    limbs = [j for j, n in enumerate(CANON.names) if n.startswith(("left_", "right_"))
             and not n.endswith(("_hand", "_toe"))]
    gap = np.linalg.norm(other.skeleton.rest_positions[limbs]
                         - makehuman.skeleton.rest_positions[limbs], axis=1)
    assert gap.max() < max_gap  # mixamo places its clavicles 6-7 cm from MakeHuman's
    limb_vertices = np.isin(makehuman.vertex_bones, limbs)
    agree = other.vertex_bones[limb_vertices] == makehuman.vertex_bones[limb_vertices]
    assert agree.mean() > min_agree
