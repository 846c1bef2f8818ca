"""Tests for the glTF 2.0 skinned mesh reader and writer."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.io.gltf import read_gltf, read_gltf_animations, read_gltf_scene, write_gltf
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import Skeleton


def _two_bone_box() -> RiggedMesh:
    """A 0.2 x 1 x 0.2 box column in 4 rings, bottom bone and top bone blending in the middle."""
    skel = Skeleton(("lower", "upper", "tip"), np.array([-1, 0, 1]),
                    np.array([[0.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 1.0, 0.0]]))
    ring = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    heights = np.array([0.0, 0.4, 0.6, 1.0])
    verts = np.array([[x, h, z] for h in heights for x, z in ring])
    faces = []
    for r in range(3):
        for k in range(4):
            a, b = 4 * r + k, 4 * r + (k + 1) % 4
            faces += [[a, b, b + 4], [a, b + 4, a + 4]]
    faces += [[0, 2, 1], [0, 3, 2], [12, 13, 14], [12, 14, 15]]
    w_upper = np.repeat([0.0, 0.3, 0.7, 1.0], 4)
    weights = np.c_[1 - w_upper, w_upper, np.zeros(16)]
    return RiggedMesh(verts, np.array(faces), weights, skel)


def _chunks(path):
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<III", data)
    json_len, json_type = struct.unpack_from("<II", data, 12)
    gltf = json.loads(data[20:20 + json_len])
    bin_len, bin_type = struct.unpack_from("<II", data, 20 + json_len)
    return data, (magic, version, length, json_len, json_type, bin_len, bin_type), gltf


def test_written_glb_follows_the_spec(tmp_path):
    path = tmp_path / "box.glb"
    mesh = _two_bone_box()
    write_gltf(path, mesh)
    data, (magic, version, length, json_len, json_type, bin_len, bin_type), gltf = _chunks(path)
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    assert json_type == 0x4E4F534A and bin_type == 0x004E4942
    assert json_len % 4 == 0 and bin_len % 4 == 0 and 28 + json_len + bin_len == len(data)
    assert gltf["asset"]["version"] == "2.0"
    assert gltf["buffers"] == [{"byteLength": bin_len}]
    prim = gltf["meshes"][0]["primitives"][0]
    accessors, views = gltf["accessors"], gltf["bufferViews"]
    for acc in accessors:
        view = views[acc["bufferView"]]
        assert (view["byteOffset"] + acc["byteOffset"]) % 4 == 0
        assert view["byteOffset"] + view["byteLength"] <= bin_len
    for name in ("POSITION", "NORMAL", "JOINTS_0", "WEIGHTS_0"):
        assert views[accessors[prim["attributes"][name]]["bufferView"]]["target"] == 34962
    assert views[accessors[prim["indices"]]["bufferView"]]["target"] == 34963
    ibm = accessors[gltf["skins"][0]["inverseBindMatrices"]]
    assert "target" not in views[ibm["bufferView"]] and ibm["type"] == "MAT4"
    pos = accessors[prim["attributes"]["POSITION"]]
    np.testing.assert_allclose(pos["min"], [-0.1, 0.0, -0.1], atol=1e-7)
    np.testing.assert_allclose(pos["max"], [0.1, 1.0, 0.1], atol=1e-7)
    assert accessors[prim["attributes"]["JOINTS_0"]]["componentType"] == 5121
    assert accessors[prim["indices"]]["componentType"] == 5125
    # An independent reader sees the same geometry.
    scene = trimesh.load(path, force="scene")
    (geom,) = scene.geometry.values()
    assert len(geom.faces) == len(mesh.faces)
    np.testing.assert_allclose(np.sort(geom.vertices, axis=0), np.sort(mesh.vertices, axis=0),
                               atol=1e-6)


def test_write_read_round_trip(tmp_path):
    path = tmp_path / "box.glb"
    mesh = _two_bone_box()
    write_gltf(path, mesh)
    skin = read_gltf(path)
    assert skin.node_names[:3] == mesh.skeleton.names
    np.testing.assert_array_equal(skin.joints, [0, 1, 2])
    np.testing.assert_array_equal(skin.node_parents[:3], [-1, 0, 1])
    np.testing.assert_allclose(skin.node_matrices[:3, :3, 3], mesh.skeleton.offsets)
    np.testing.assert_allclose(skin.inverse_bind_matrices[:, :3, 3],
                               -mesh.skeleton.rest_positions, atol=1e-7)
    np.testing.assert_allclose(skin.positions, mesh.vertices, atol=1e-7)
    np.testing.assert_array_equal(skin.faces, mesh.faces)
    dense = np.zeros_like(mesh.weights)
    np.add.at(dense, (np.repeat(np.arange(16), 4), skin.vertex_joints.ravel()),
              skin.vertex_weights.ravel())
    np.testing.assert_allclose(dense, mesh.weights, atol=1e-7)


def test_write_keeps_top_four_weights_renormalised(tmp_path):
    skel = Skeleton(tuple("abcdef"), np.array([-1, 0, 0, 0, 0, 0]), np.eye(6, 3))
    weights = np.array([[0.3, 0.25, 0.2, 0.15, 0.06, 0.04]] * 3)
    mesh = RiggedMesh(np.eye(3), np.array([[0, 1, 2]]), weights, skel)
    write_gltf(tmp_path / "six.glb", mesh)
    skin = read_gltf(tmp_path / "six.glb")
    np.testing.assert_array_equal(skin.vertex_joints[0], [0, 1, 2, 3])
    np.testing.assert_allclose(skin.vertex_weights[0], np.array([0.3, 0.25, 0.2, 0.15]) / 0.9,
                               atol=1e-7)
    np.testing.assert_allclose(skin.vertex_weights.sum(axis=1), 1.0, atol=1e-7)


def _pack_glb(gltf: dict, binary: bytes) -> bytes:
    binary += b"\0" * ((-len(binary)) % 4)
    gltf = dict(gltf, buffers=[{"byteLength": len(binary)}])
    text = json.dumps(gltf).encode()
    text += b" " * ((-len(text)) % 4)
    total = 28 + len(text) + len(binary)
    return (struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(text), 0x4E4F534A)
            + text + struct.pack("<II", len(binary), 0x004E4942) + binary)


def _hand_made_glb() -> bytes:
    """Two primitives (ushort indices / none), ushort joints, normalised ubyte weights, an
    armature node with rotation and scale, a joint given by ``matrix``, interleaved data."""
    parts: list[bytes] = []
    views, accessors = [], []

    def add(array, ctype, atype, normalized=False, stride=None):
        offset = sum(len(p) for p in parts)
        raw = np.ascontiguousarray(array).tobytes()
        parts.append(raw + b"\0" * ((-len(raw)) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(raw)})
        if stride:
            views[-1]["byteStride"] = stride
        acc = {"bufferView": len(views) - 1, "componentType": ctype, "type": atype,
               "count": len(array) if stride is None else len(raw) // stride}
        if normalized:
            acc["normalized"] = True
        accessors.append(acc)
        return len(accessors) - 1

    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype="<f4")
    # Interleave position (12 bytes) and a 4-byte pad in a 16-byte stride.
    inter = np.zeros((3, 4), dtype="<f4")
    inter[:, :3] = tri + [0, 0, 1]
    p0 = add(tri, 5126, "VEC3")
    p1 = add(inter, 5126, "VEC3", stride=16)
    j0 = add(np.array([[0, 1, 0, 0]] * 3, dtype="<u2"), 5123, "VEC4")
    w0 = add(np.array([[255, 0, 0, 0], [128, 127, 0, 0], [0, 255, 0, 0]], dtype="u1"), 5121,
             "VEC4", normalized=True)
    idx = add(np.array([0, 1, 2], dtype="<u2"), 5123, "SCALAR")
    ibm = np.tile(np.eye(4, dtype="<f4"), (2, 1, 1))
    ibm[1, :3, 3] = [0, -1, 0]
    ib = add(ibm.transpose(0, 2, 1).reshape(2, 16), 5126, "MAT4")
    child = np.eye(4)
    child[:3, 3] = [0, 0.5, 0]  # local; the armature's scale 2 doubles it
    gltf = {
        "asset": {"version": "2.0"},
        "nodes": [
            {"name": "Armature", "children": [1], "scale": [2, 2, 2],
             "rotation": [0, 0, 0, 1]},
            {"name": "Root", "children": [2]},
            {"name": "Tip", "matrix": child.T.ravel().tolist()},
            {"name": "Body", "mesh": 0, "skin": 0},
        ],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": p0, "JOINTS_0": j0, "WEIGHTS_0": w0}, "indices": idx},
            {"attributes": {"POSITION": p1, "JOINTS_0": j0, "WEIGHTS_0": w0}},
        ]}],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": ib}],
        "accessors": accessors, "bufferViews": views,
    }
    return _pack_glb(gltf, b"".join(parts))


def test_reader_decodes_hand_made_file(tmp_path):
    path = tmp_path / "hand.glb"
    path.write_bytes(_hand_made_glb())
    skin = read_gltf(path)
    assert skin.node_names == ("Armature", "Root", "Tip", "Body")
    np.testing.assert_array_equal(skin.node_parents, [-1, 0, 1, -1])
    np.testing.assert_allclose(skin.node_matrices[0, :3, :3], 2 * np.eye(3))
    np.testing.assert_allclose(skin.node_matrices[2, :3, 3], [0, 0.5, 0])
    assert skin.positions.shape == (6, 3) and skin.faces.tolist() == [[0, 1, 2], [3, 4, 5]]
    np.testing.assert_allclose(skin.positions[3:], [[0, 0, 1], [1, 0, 1], [0, 1, 1]])
    np.testing.assert_allclose(skin.vertex_weights[1, :2], [128 / 255, 127 / 255])
    np.testing.assert_array_equal(skin.vertex_joints[0], [0, 0, 0, 0])  # zero weights -> 0
    np.testing.assert_allclose(skin.inverse_bind_matrices[1, :3, 3], [0, -1, 0])


def test_trs_rotation_matches_scipy(tmp_path):
    data = bytearray(_hand_made_glb())
    # Rotate the armature 90 degrees about Y by rewriting the JSON chunk in place.
    json_len = struct.unpack_from("<I", data, 12)[0]
    gltf = json.loads(data[20:20 + json_len])
    q = Rotation.from_euler("y", 90, degrees=True).as_quat()
    gltf["nodes"][0]["rotation"] = q.tolist()
    binary = bytes(data[28 + json_len:])
    (tmp_path / "rot.glb").write_bytes(_pack_glb(gltf, binary))
    skin = read_gltf(tmp_path / "rot.glb")
    np.testing.assert_allclose(skin.node_matrices[0, :3, :3],
                               2 * Rotation.from_quat(q).as_matrix(), atol=1e-12)


@pytest.mark.parametrize("content, message", [
    (b"PK\x03\x04 not a glb", "not a GLB file"),
    (b"glTF\x02\x00\x00\x00", "truncated"),
    (struct.pack("<III", 0x46546C67, 1, 20) + struct.pack("<II", 0, 0x4E4F534A), "version 2"),
])
def test_malformed_containers(tmp_path, content, message):
    path = tmp_path / "bad.glb"
    path.write_bytes(content)
    with pytest.raises(InputError, match=message) as info:
        read_gltf(path)
    assert info.value.path == str(path)


def test_malformed_documents(tmp_path):
    path = tmp_path / "bad.glb"
    text = b'{"asset": {"version": "2.0"}, '
    text += b" " * ((-len(text)) % 4)
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 20 + len(text))
                     + struct.pack("<II", len(text), 0x4E4F534A) + text)
    with pytest.raises(InputError, match="JSON is not valid"):
        read_gltf(path)
    path.write_bytes(_pack_glb({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}]}, b""))
    with pytest.raises(InputError, match="no skin"):
        read_gltf(path)
    with pytest.raises(InputError, match="file not found"):
        read_gltf(tmp_path / "absent.glb")
    good = bytearray(_hand_made_glb())
    json_len = struct.unpack_from("<I", good, 12)[0]
    gltf = json.loads(good[20:20 + json_len])
    gltf["accessors"][0]["count"] = 1000  # reads past its bufferView
    path.write_bytes(_pack_glb(gltf, bytes(good[28 + json_len:])))
    with pytest.raises(InputError, match="past the end"):
        read_gltf(path)
    del gltf["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]
    gltf["accessors"][0]["count"] = 3
    path.write_bytes(_pack_glb(gltf, bytes(good[28 + json_len:])))
    with pytest.raises(InputError, match="JOINTS_0 and WEIGHTS_0"):
        read_gltf(path)


def _with_animation(samplers: list[tuple[str, np.ndarray, np.ndarray]], node: int = 1,
                    path: str = "rotation") -> bytes:
    """The hand-made file plus one animation: one channel per (interpolation, times, values)."""
    data = _hand_made_glb()
    json_len = struct.unpack_from("<I", data, 12)[0]
    gltf = json.loads(data[20:20 + json_len])
    binary = bytearray(data[28 + json_len:])
    channels, specs = [], []

    def add(array, atype):
        raw = np.ascontiguousarray(array, dtype="<f4").tobytes()
        gltf["bufferViews"].append({"buffer": 0, "byteOffset": len(binary),
                                    "byteLength": len(raw)})
        binary.extend(raw + b"\0" * ((-len(raw)) % 4))
        gltf["accessors"].append({"bufferView": len(gltf["bufferViews"]) - 1,
                                  "componentType": 5126, "type": atype, "count": len(array)})
        return len(gltf["accessors"]) - 1

    for k, (interpolation, times, values) in enumerate(samplers):
        specs.append({"input": add(times, "SCALAR"), "interpolation": interpolation,
                      "output": add(values, "VEC4" if values.shape[1] == 4 else "VEC3")})
        channels.append({"sampler": k, "target": {"node": node, "path": path}})
    gltf["animations"] = [{"name": "Wave", "samplers": specs, "channels": channels}]
    return _pack_glb(gltf, bytes(binary))


def test_animation_channels_sample_as_the_specification(tmp_path):
    q = Rotation.from_euler("z", [[0], [90]], degrees=True).as_quat()
    path = tmp_path / "anim.glb"
    path.write_bytes(_with_animation([("LINEAR", np.array([0.0, 1.0]), q)]))
    (clip,) = read_gltf_animations(path)
    assert clip.name == "Wave" and clip.duration == pytest.approx(1.0)
    (channel,) = clip.channels
    assert (channel.node, channel.path, channel.interpolation) == (1, "rotation", "LINEAR")
    half = Rotation.from_quat(channel.sample(0.5)).as_euler("xyz", degrees=True)
    np.testing.assert_allclose(half, [0, 0, 45], atol=1e-4)  # slerp, not a chord
    np.testing.assert_allclose(channel.sample(-1.0), q[0], atol=1e-6)  # held at the ends
    np.testing.assert_allclose(channel.sample(5.0), q[1], atol=1e-6)
    moves = np.array([[0, 0, 0], [1, 0, 0], [3, 0, 0]], dtype=float)
    path.write_bytes(_with_animation([("STEP", np.array([0.0, 1.0, 2.0]), moves)],
                                     path="translation"))
    (step,) = read_gltf_animations(path)[0].channels
    np.testing.assert_allclose(step.sample(1.9), [1, 0, 0])
    # Cubic spline: in-tangent, value, out-tangent per key; zero tangents ease in and out.
    spline = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [2, 0, 0], [0, 0, 0]],
                      dtype=float)
    path.write_bytes(_with_animation([("CUBICSPLINE", np.array([0.0, 1.0]), spline)],
                                     path="translation"))
    (cubic,) = read_gltf_animations(path)[0].channels
    assert cubic.values.shape == (2, 3, 3)
    np.testing.assert_allclose(cubic.sample(0.5), [1, 0, 0])
    np.testing.assert_allclose(cubic.sample(0.25), [2 * (3 * 0.25**2 - 2 * 0.25**3), 0, 0])


def test_scene_reader_and_malformed_animations(tmp_path):
    path = tmp_path / "anim.glb"
    path.write_bytes(_with_animation([("LINEAR", np.array([0.0, 1.0]), np.zeros((3, 4)))]))
    with pytest.raises(InputError, match="4-component values for increasing key times"):
        read_gltf_animations(path)
    path.write_bytes(_with_animation([("LINEAR", np.array([0.0]), np.zeros((1, 3)))],
                                     path="translation"))
    scene = read_gltf_scene(path)
    assert scene.node_names == ("Armature", "Root", "Tip", "Body")
    np.testing.assert_allclose(scene.scales[0], [2, 2, 2])
    np.testing.assert_allclose(scene.translations[2], [0, 0.5, 0])  # a matrix node, decomposed
    assert len(scene.primitives) == 2 and all(p.skinned for p in scene.primitives)
    assert scene.primitives[0].joints.shape == (3, 4) and scene.primitives[0].texture is None
    assert [a.name for a in scene.animations] == ["Wave"]
    np.testing.assert_array_equal(scene.skin_joints, [1, 2])


def test_kaykit_clip_names(shared_data):
    clips = read_gltf_animations(shared_data / "characters3d" / "kaykit_knight" / "Knight.glb")
    names = [clip.name for clip in clips]
    assert len(names) == 76 and {"Walking_A", "Cheer", "Jump_Full_Short"} <= set(names)
    walk = clips[names.index("Walking_A")]
    assert 0.5 < walk.duration < 3.0 and len(walk.channels) > 40
