"""Read and write skinned glTF 2.0 meshes (binary ``.glb``; the reader also takes ``.gltf``).

Hand-written against the glTF 2.0 specification with numpy (no glTF library): the container is
small (a JSON chunk and a binary chunk) and only the skinning subset is needed. The reader only
decodes: node hierarchy with local matrices, the skin, and the merged triangle primitives of
the skinned mesh nodes; turning that into a rest pose is ``sheetanim.template.rig_import``'s job.
:func:`read_gltf_scene` decodes every node's rest TRS, every triangle primitive (skinned or
carried by its node, with texture coordinates and material colour) and the animations
(:class:`GltfAnimation`: keyframed samplers driving node translation, rotation and scale,
sampled as the specification interpolates them); posing them is the caller's job.
"""

from __future__ import annotations

import base64
import json
import struct
from dataclasses import dataclass
from os import PathLike

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation, Slerp

from sheetanim.io._gltf_document import (
    CHUNK_BIN,
    CHUNK_JSON,
    COMPONENT_DTYPES,
    GLB_MAGIC,
    Document,
    node_matrix,
    node_parents,
    node_trs,
    read_document,
    trs_matrices,
)
from sheetanim.io.atomic import write_atomically
from sheetanim.rigged_mesh import RiggedMesh

__all__ = ["GltfAnimation", "GltfChannel", "GltfPrimitive", "GltfScene", "GltfSkin",
           "read_gltf", "read_gltf_animations", "read_gltf_scene", "trs_matrices", "write_gltf"]

_ARRAY_BUFFER = 34962
_ELEMENT_ARRAY_BUFFER = 34963
_TRIANGLES = 4



@dataclass(frozen=True, eq=False)
class GltfSkin:
    """The skinned geometry of a glTF file, decoded but not yet posed.

    Parameters
    ----------
    node_names : tuple of str
        Name of every node (``node<i>`` where the file gives none), ``N`` of them.
    node_parents : (N,) int64
        Parent node of each node, ``-1`` for scene roots.
    node_matrices : (N, 4, 4) float64
        Local transform of each node (from ``matrix`` or T * R * S).
    joints : (K,) int64
        Node index of each skin joint, in skin order.
    inverse_bind_matrices : (K, 4, 4) float64
        Inverse bind matrix of each joint (identity where the file gives none).
    positions : (V, 3) float64
        Vertex positions of all triangle primitives of the skinned mesh nodes, merged.
    faces : (T, 3) int64
        Triangles into ``positions``.
    vertex_joints : (V, k) int64
        Skin joint indices (into ``joints``) per vertex, ``k`` = 4 per JOINTS_n set.
    vertex_weights : (V, k) float64
        Matching weights, as stored (normalised integers decoded to [0, 1]).
    """

    node_names: tuple[str, ...]
    node_parents: np.ndarray
    node_matrices: np.ndarray
    joints: np.ndarray
    inverse_bind_matrices: np.ndarray
    positions: np.ndarray
    faces: np.ndarray
    vertex_joints: np.ndarray
    vertex_weights: np.ndarray


def read_gltf(path: str | PathLike) -> GltfSkin:
    """Decode the first skin of a glTF file and the triangles of every mesh node using it.

    Raises
    ------
    InputError
        Missing file, not GLB/glTF 2.0, bad JSON, no skinned mesh, missing JOINTS_0/WEIGHTS_0.
    """
    doc = read_document(path)
    nodes = doc.gltf.get("nodes", [])
    if not doc.gltf.get("skins"):
        raise doc.fail("no skin; expected a skinned mesh (skins[] with JOINTS_0/WEIGHTS_0)")
    skin = doc.item("skins", 0)
    joints = np.asarray(skin.get("joints", []), dtype=np.int64)
    if joints.size == 0 or joints.min() < 0 or joints.max() >= len(nodes):
        raise doc.fail("skins[0].joints: expected node indices")
    if "inverseBindMatrices" in skin:
        ibm = doc.accessor(skin["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
        if len(ibm) != len(joints):
            raise doc.fail("skins[0].inverseBindMatrices: expected one matrix per joint")
    else:
        ibm = np.tile(np.eye(4), (len(joints), 1, 1))
    parents = node_parents(doc)
    matrices = np.stack([node_matrix(doc, i, n) for i, n in enumerate(nodes)])
    names = tuple(n.get("name") or f"node{i}" for i, n in enumerate(nodes))

    positions, faces, vjoints, vweights = [], [], [], []
    offset = 0
    for node in nodes:
        if node.get("skin", None) != 0 or "mesh" not in node:
            continue
        for k, prim in enumerate(doc.item("meshes", node["mesh"]).get("primitives", [])):
            if prim.get("mode", _TRIANGLES) != _TRIANGLES:
                continue
            attrs = prim.get("attributes", {})
            if "POSITION" not in attrs or "JOINTS_0" not in attrs or "WEIGHTS_0" not in attrs:
                raise doc.fail(f"meshes[{node['mesh']}].primitives[{k}]: expected POSITION, "
                               "JOINTS_0 and WEIGHTS_0 attributes")
            pos = doc.accessor(attrs["POSITION"])
            sets = sorted(int(a.split("_")[1]) for a in attrs if a.startswith("JOINTS_"))
            jw = [(doc.accessor(attrs[f"JOINTS_{s}"]), doc.accessor(attrs[f"WEIGHTS_{s}"]))
                  for s in sets if f"WEIGHTS_{s}" in attrs]
            vj = np.concatenate([j for j, _ in jw], axis=1).astype(np.int64)
            vw = np.concatenate([w for _, w in jw], axis=1)
            if pos.shape[1] != 3 or len(vj) != len(pos) or len(vw) != len(pos):
                raise doc.fail(f"meshes[{node['mesh']}].primitives[{k}]: attribute counts differ")
            if vj.min() < 0 or vj[vw > 0].max(initial=0) >= len(joints):
                raise doc.fail(f"meshes[{node['mesh']}].primitives[{k}]: JOINTS_0 refers to "
                               f"joints beyond the skin's {len(joints)}")
            if "indices" in prim:
                idx = doc.accessor(prim["indices"]).reshape(-1)
            else:
                idx = np.arange(len(pos))
            if len(idx) % 3 or (idx.size and (idx.min() < 0 or idx.max() >= len(pos))):
                raise doc.fail(f"meshes[{node['mesh']}].primitives[{k}]: expected triangle "
                               "indices into its vertices")
            positions.append(pos)
            faces.append(idx.reshape(-1, 3) + offset)
            vjoints.append(np.where(vw > 0, vj, 0))
            vweights.append(vw)
            offset += len(pos)
    if not positions:
        raise doc.fail("no triangle primitive of a mesh node bound to skins[0]")
    width = max(j.shape[1] for j in vjoints)
    vjoints = [np.pad(j, ((0, 0), (0, width - j.shape[1]))) for j in vjoints]
    vweights = [np.pad(w, ((0, 0), (0, width - w.shape[1]))) for w in vweights]
    return GltfSkin(names, parents, matrices, joints, ibm, np.concatenate(positions),
                    np.concatenate(faces), np.concatenate(vjoints), np.concatenate(vweights))


_ANIMATED_PATHS = {"translation": 3, "rotation": 4, "scale": 3}
_INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")


@dataclass(frozen=True, eq=False)
class GltfChannel:
    """One animated property of one node: a sampler's keyframes.

    Parameters
    ----------
    node : int
        Target node index.
    path : str
        ``'translation'``, ``'rotation'`` (xyzw quaternions) or ``'scale'``.
    interpolation : str
        ``'LINEAR'``, ``'STEP'`` or ``'CUBICSPLINE'``.
    times : (K,) float64
        Key times, seconds, increasing.
    values : (K, C) float64 or (K, 3, C) float64
        Key values (C = 3 or 4); for ``'CUBICSPLINE'`` in-tangent, value, out-tangent.
    """

    node: int
    path: str
    interpolation: str
    times: np.ndarray
    values: np.ndarray

    def sample(self, time: float) -> np.ndarray:
        """(C,) float64: the property at ``time`` seconds.

        Held before the first key and after the last, interpolated between as glTF 2.0
        section 3.11 says (rotations by slerp, cubic splines renormalised).
        """
        t, v = self.times, self.values
        cubic = self.interpolation == "CUBICSPLINE"
        keys = v[:, 1] if cubic else v
        k = int(np.searchsorted(t, time, side="right")) - 1
        if k < 0 or k >= len(t) - 1:
            return self._unit(keys[0 if k < 0 else -1].copy())
        span = t[k + 1] - t[k]
        u = (time - t[k]) / span
        if self.interpolation == "STEP":
            return keys[k].copy()
        if cubic:
            u2, u3 = u * u, u * u * u
            out = ((2 * u3 - 3 * u2 + 1) * keys[k] + (u3 - 2 * u2 + u) * span * v[k, 2]
                   + (-2 * u3 + 3 * u2) * keys[k + 1] + (u3 - u2) * span * v[k + 1, 0])
            return self._unit(out)
        if self.path == "rotation":
            return Slerp(t[k:k + 2], Rotation.from_quat(keys[k:k + 2]))([time]).as_quat()[0]
        return (1 - u) * keys[k] + u * keys[k + 1]

    def _unit(self, value: np.ndarray) -> np.ndarray:
        return value / np.linalg.norm(value) if self.path == "rotation" else value


@dataclass(frozen=True, eq=False)
class GltfAnimation:
    """One named animation (a clip): channels over node TRS.

    Parameters
    ----------
    name : str
    channels : tuple of GltfChannel
    """

    name: str
    channels: tuple[GltfChannel, ...]

    @property
    def duration(self) -> float:
        """Seconds from 0 to the last key of any channel."""
        return max((float(c.times[-1]) for c in self.channels), default=0.0)


@dataclass(frozen=True, eq=False)
class GltfPrimitive:
    """One triangle primitive of a mesh node, in the node's (or the skin's bind) space.

    Parameters
    ----------
    node : int
        The mesh node carrying it.
    skinned : bool
        Whether the node is bound to skins[0] (then ``joints``/``weights`` apply and the
        node's own transform does not, as the specification says).
    positions, normals : (V, 3) float64
        Normals are zeros where the file gives none.
    uv : (V, 2) float64
        TEXCOORD_0, zeros where the file gives none.
    faces : (T, 3) int64
    joints : (V, k) int64
        Skin joint indices (into the skin's joints), k = 0 for an unskinned primitive.
    weights : (V, k) float64
    base_colour : (4,) float64
        The material's base colour factor, linear RGBA.
    texture : bytes or None
        The encoded image (PNG/JPEG) of its base colour texture.
    """

    node: int
    skinned: bool
    positions: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    faces: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    base_colour: np.ndarray
    texture: bytes | None


@dataclass(frozen=True, eq=False)
class GltfScene:
    """Every node, triangle primitive and animation of a glTF file, decoded, not posed.

    Parameters
    ----------
    node_names : tuple of str
        ``N`` names (``node<i>`` where the file gives none).
    node_parents : (N,) int64
        ``-1`` for roots.
    translations, rotations, scales : (N, 3), (N, 4) xyzw, (N, 3) float64
        Each node's rest TRS (a ``matrix`` node's decomposed; animations target TRS nodes).
    skin_joints : (K,) int64
        Node of each joint of skins[0] (empty without a skin).
    inverse_bind_matrices : (K, 4, 4) float64
    primitives : tuple of GltfPrimitive
    animations : tuple of GltfAnimation
    """

    node_names: tuple[str, ...]
    node_parents: np.ndarray
    translations: np.ndarray
    rotations: np.ndarray
    scales: np.ndarray
    skin_joints: np.ndarray
    inverse_bind_matrices: np.ndarray
    primitives: tuple[GltfPrimitive, ...]
    animations: tuple[GltfAnimation, ...]


def _animations(doc: Document) -> tuple[GltfAnimation, ...]:
    n_nodes = len(doc.gltf.get("nodes", []))
    out = []
    for a, anim in enumerate(doc.gltf.get("animations", [])):
        samplers, channels = anim.get("samplers", []), []
        for c, channel in enumerate(anim.get("channels", [])):
            target, where = channel.get("target", {}), f"animations[{a}].channels[{c}]"
            path, node = target.get("path"), target.get("node")
            if path == "weights" or node is None:  # morph targets, or no target: nothing to pose
                continue
            s = channel.get("sampler")
            if path not in _ANIMATED_PATHS or not isinstance(node, int) or not (
                    0 <= node < n_nodes) or not isinstance(s, int) or not 0 <= s < len(samplers):
                raise doc.fail(f"{where}: expected a node, a TRS path and a sampler index")
            sampler = samplers[s]
            interpolation = sampler.get("interpolation", "LINEAR")
            times = doc.accessor(sampler.get("input"))[:, 0]
            values = doc.accessor(sampler.get("output"))
            width = _ANIMATED_PATHS[path]
            per_key = 3 if interpolation == "CUBICSPLINE" else 1
            if interpolation not in _INTERPOLATIONS or values.shape != (
                    len(times) * per_key, width) or not len(times) or np.any(np.diff(times) <= 0):
                raise doc.fail(f"{where}: expected {width}-component values for increasing "
                               f"key times and an interpolation among {_INTERPOLATIONS}")
            if per_key == 3:
                values = values.reshape(len(times), 3, width)
            channels.append(GltfChannel(node, path, interpolation, times, values))
        out.append(GltfAnimation(str(anim.get("name") or f"animation{a}"), tuple(channels)))
    return tuple(out)


def read_gltf_animations(path: str | PathLike) -> tuple[GltfAnimation, ...]:
    """The animations of a glTF file (empty when it has none), in file order.

    Raises
    ------
    InputError
        Missing or malformed file, a channel without a node, TRS path or sampler, or key
        values that do not match their times.
    """
    return _animations(read_document(path))


def _texture_bytes(doc: Document, material: dict) -> bytes | None:
    info = material.get("pbrMetallicRoughness", {}).get("baseColorTexture")
    if info is None:
        return None
    image = doc.item("images", doc.item("textures", info.get("index")).get("source"))
    if "bufferView" in image:
        view = doc.item("bufferViews", image["bufferView"])
        start = view.get("byteOffset", 0)
        return doc.buffers[doc.buffer_index(view)][start:start + view.get("byteLength", 0)]
    uri = str(image.get("uri", ""))
    if uri.startswith("data:"):
        return base64.b64decode(uri.split(",", 1)[1])
    beside = doc.path.parent / uri
    return beside.read_bytes() if uri and beside.is_file() else None


def _primitive(doc: Document, i: int, node: dict, prim: dict) -> GltfPrimitive:
    attrs = prim.get("attributes", {})
    pos = doc.accessor(attrs.get("POSITION"))
    zeros = np.zeros((len(pos), 3))
    normals = doc.accessor(attrs["NORMAL"]) if "NORMAL" in attrs else zeros
    uv = doc.accessor(attrs["TEXCOORD_0"]) if "TEXCOORD_0" in attrs else zeros[:, :2]
    skinned = node.get("skin") == 0 and "JOINTS_0" in attrs and "WEIGHTS_0" in attrs
    joints = doc.accessor(attrs["JOINTS_0"]) if skinned else np.zeros((len(pos), 0))
    weights = doc.accessor(attrs["WEIGHTS_0"]) if skinned else np.zeros((len(pos), 0))
    idx = doc.accessor(prim["indices"]).reshape(-1) if "indices" in prim else np.arange(len(pos))
    if pos.shape[1] != 3 or len(idx) % 3 or (idx.size and not 0 <= idx.min() <= idx.max() < len(
            pos)) or not len(normals) == len(uv) == len(joints) == len(pos):
        raise doc.fail(f"meshes[{node['mesh']}]: expected triangles and attributes of one count")
    material = doc.item("materials", prim["material"]) if "material" in prim else {}
    colour = material.get("pbrMetallicRoughness", {}).get("baseColorFactor", (1, 1, 1, 1))
    return GltfPrimitive(i, bool(skinned), pos, normals, uv, idx.reshape(-1, 3).astype(np.int64),
                         joints.astype(np.int64), weights, np.asarray(colour, np.float64),
                         _texture_bytes(doc, material))


def read_gltf_scene(path: str | PathLike) -> GltfScene:
    """Decode a glTF file's nodes, triangle primitives and animations (see :class:`GltfScene`).

    Raises
    ------
    InputError
        Missing or malformed file, bad node hierarchy, accessors or animation channels.
    """
    doc = read_document(path)
    nodes = doc.gltf.get("nodes", [])
    trs = []
    for i, node in enumerate(nodes):
        if "matrix" in node:  # decomposed: a matrix node is never animated
            m = node_matrix(doc, i, node)
            s = np.linalg.norm(m[:3, :3], axis=0)
            trs.append((m[:3, 3], Rotation.from_matrix(m[:3, :3] / s).as_quat(), s))
        else:
            trs.append(node_trs(doc, i, node))
    t, r, s = (np.array([x[k] for x in trs]).reshape(len(nodes), -1) for k in range(3))
    skins = doc.gltf.get("skins") or [{}]
    joints = np.asarray(skins[0].get("joints", []), dtype=np.int64)
    if "inverseBindMatrices" in skins[0]:
        ibm = doc.accessor(skins[0]["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
    else:
        ibm = np.tile(np.eye(4), (len(joints), 1, 1))
    prims = tuple(_primitive(doc, i, node, prim) for i, node in enumerate(nodes)
                  if "mesh" in node
                  for prim in doc.item("meshes", node["mesh"]).get("primitives", [])
                  if prim.get("mode", _TRIANGLES) == _TRIANGLES)
    names = tuple(n.get("name") or f"node{i}" for i, n in enumerate(nodes))
    return GltfScene(names, node_parents(doc), t, r, s, joints, ibm, prims, _animations(doc))


class _BinaryBuilder:
    """Packs arrays into one 4-byte aligned buffer, one bufferView and accessor per array."""

    def __init__(self) -> None:
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, array: np.ndarray, ctype: int, atype: str, target: int | None,
            with_bounds: bool = False) -> int:
        data = np.ascontiguousarray(array, dtype=COMPONENT_DTYPES[ctype]).tobytes()
        view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        pad = (-len(data)) % 4  # keeps every bufferView (so every accessor) 4-byte aligned
        self.chunks.append(data + b"\0" * pad)
        self.size += len(data) + pad
        acc = {"bufferView": len(self.views) - 1, "byteOffset": 0, "componentType": ctype,
               "count": int(len(array)), "type": atype}
        if with_bounds:
            flat = np.asarray(array, dtype=np.float32).reshape(len(array), -1)
            acc["min"] = [float(x) for x in flat.min(axis=0)]
            acc["max"] = [float(x) for x in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _vertex_normals(mesh: RiggedMesh) -> np.ndarray:
    normals = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).vertex_normals
    return np.nan_to_num(np.asarray(normals, dtype=np.float64))


def write_gltf(path: str | PathLike, mesh: RiggedMesh, *, name: str = "sheetanim_character"
               ) -> None:
    """Write ``mesh`` as a skinned binary glTF 2.0 (``.glb``) that Blender and three.js import.

    Joints become nodes named after the skeleton's joints with rest translations (joint frames
    are world-aligned at rest, so no rotations); the skin carries inverse bind matrices; each
    vertex keeps its four largest weights, renormalised to sum to 1.
    """
    skel = mesh.skeleton
    nj = len(skel)
    verts = mesh.vertices.astype(np.float32)
    top = np.argsort(-mesh.weights, axis=1, kind="stable")[:, :4]
    w = np.take_along_axis(mesh.weights, top, axis=1)
    if w.shape[1] < 4:
        top = np.pad(top, ((0, 0), (0, 4 - w.shape[1])))
        w = np.pad(w, ((0, 0), (0, 4 - w.shape[1])))
    w = w / w.sum(axis=1, keepdims=True)
    top = np.where(w > 0, top, 0)
    w32 = w.astype(np.float32)
    # Put float32 rounding into the largest weight so each row sums to 1 in float32 too.
    w32[:, 0] += np.float32(1.0) - w32.sum(axis=1, dtype=np.float32)
    ibm = np.tile(np.eye(4), (nj, 1, 1))
    ibm[:, :3, 3] = -skel.rest_positions
    ibm_colmajor = ibm.transpose(0, 2, 1).reshape(nj, 16)

    b = _BinaryBuilder()
    attrs = {
        "POSITION": b.add(verts, 5126, "VEC3", _ARRAY_BUFFER, with_bounds=True),
        "NORMAL": b.add(_vertex_normals(mesh), 5126, "VEC3", _ARRAY_BUFFER),
        "JOINTS_0": b.add(top, 5121 if nj <= 256 else 5123, "VEC4", _ARRAY_BUFFER),
        "WEIGHTS_0": b.add(w32, 5126, "VEC4", _ARRAY_BUFFER),
    }
    indices = b.add(mesh.faces.reshape(-1), 5125, "SCALAR", _ELEMENT_ARRAY_BUFFER)
    ibm_acc = b.add(ibm_colmajor, 5126, "MAT4", None)

    offsets = skel.offsets
    nodes: list[dict] = [{"name": n, "translation": [float(x) for x in offsets[j]]}
                         for j, n in enumerate(skel.names)]
    for j, kids in enumerate(skel.children):
        if kids:
            nodes[j]["children"] = list(kids)
    mesh_node = len(nodes)
    nodes.append({"name": name, "mesh": 0, "skin": 0})
    gltf = {
        "asset": {"version": "2.0", "generator": "sheetanim"},
        "scene": 0,
        "scenes": [{"nodes": [0, mesh_node]}],
        "nodes": nodes,
        "meshes": [{"name": name, "primitives": [
            {"attributes": attrs, "indices": indices, "mode": _TRIANGLES}]}],
        "skins": [{"joints": list(range(nj)), "skeleton": 0, "inverseBindMatrices": ibm_acc}],
        "accessors": b.accessors,
        "bufferViews": b.views,
        "buffers": [{"byteLength": b.size}],
    }
    text = json.dumps(gltf, separators=(",", ":")).encode("utf-8")
    text += b" " * ((-len(text)) % 4)
    binary = b"".join(b.chunks)
    total = 12 + 8 + len(text) + 8 + len(binary)
    out = struct.pack("<III", GLB_MAGIC, 2, total)
    out += struct.pack("<II", len(text), CHUNK_JSON) + text
    out += struct.pack("<II", len(binary), CHUNK_BIN) + binary
    write_atomically(path, lambda handle: handle.write(out))
