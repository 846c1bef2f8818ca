"""Read and write skinned glTF 2.0 meshes (binary ``.glb``; the reader also takes ``.gltf``).

Hand-written against the glTF 2.0 specification with numpy (no glTF library): the container is
small (a JSON chunk and a binary chunk) and only the skinning subset is needed. The reader only
decodes: node hierarchy with local matrices, the skin, and the merged triangle primitives of
the skinned mesh nodes; turning that into a rest pose is ``sheetanim.template.rig_import``'s job.
"""

from __future__ import annotations

import base64
import json
import struct
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.io.atomic import write_atomically
from sheetanim.rigged_mesh import RiggedMesh

_GLB_MAGIC = 0x46546C67  # b"glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942
_ARRAY_BUFFER = 34962
_ELEMENT_ARRAY_BUFFER = 34963
_TRIANGLES = 4

# componentType code -> numpy little-endian dtype (glTF 2.0 section 3.6.2.2)
_COMPONENT_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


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


class _Document:
    """The JSON and buffers of one file, with accessor decoding."""

    def __init__(self, path: Path, gltf: dict, buffers: list[bytes]) -> None:
        self.path, self.gltf, self.buffers = path, gltf, buffers

    def fail(self, message: str) -> InputError:
        return InputError(message, path=self.path)

    def item(self, kind: str, index: object) -> dict:
        items = self.gltf.get(kind, [])
        if not isinstance(index, int) or not 0 <= index < len(items) or not isinstance(
                items[index], dict):
            raise self.fail(f"{kind}[{index}] does not exist; expected an index below "
                            f"{len(items)}")
        return items[index]

    def accessor(self, index: object) -> np.ndarray:
        """Decode accessor ``index`` to a float64 or int64 array (count, components)."""
        acc = self.item("accessors", index)
        if "sparse" in acc:
            raise self.fail(f"accessors[{index}]: sparse accessors are not supported")
        ctype, atype, count = acc.get("componentType"), acc.get("type"), acc.get("count")
        if ctype not in _COMPONENT_DTYPES or atype not in _TYPE_SIZES or not isinstance(count, int):
            raise self.fail(f"accessors[{index}]: expected a known componentType, type and count")
        dtype = np.dtype(_COMPONENT_DTYPES[ctype])
        ncomp = _TYPE_SIZES[atype]
        if "bufferView" not in acc:  # all zeros by the spec
            out = np.zeros((count, ncomp), dtype=dtype)
        else:
            view = self.item("bufferViews", acc["bufferView"])
            buf = self.buffers[self._buffer_index(view)]
            start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
            elem = dtype.itemsize * ncomp
            stride = view.get("byteStride") or elem
            end = start + stride * (count - 1) + elem if count else start
            if end > view.get("byteOffset", 0) + view.get("byteLength", 0) or end > len(buf):
                raise self.fail(f"accessors[{index}] reads past the end of its bufferView")
            raw = np.frombuffer(buf, dtype=np.uint8, count=end - start, offset=start)
            if stride == elem:
                out = raw.view(dtype).reshape(count, ncomp)
            else:
                rows = np.lib.stride_tricks.as_strided(raw, (count, elem), (stride, 1))
                out = np.ascontiguousarray(rows).view(dtype).reshape(count, ncomp)
        if acc.get("normalized") and ctype != 5126:
            info = np.iinfo(dtype)
            return np.maximum(out.astype(np.float64) / info.max, -1.0)
        return out.astype(np.float64 if ctype == 5126 else np.int64)

    def _buffer_index(self, view: dict) -> int:
        b = view.get("buffer")
        if not isinstance(b, int) or not 0 <= b < len(self.buffers):
            raise self.fail(f"bufferView refers to buffer {b}; the file has {len(self.buffers)}")
        return b


def _read_document(path: str | PathLike) -> _Document:
    path = Path(path)
    if not path.is_file():
        raise InputError("file not found; expected a glTF 2.0 .glb file", path=path)
    data = path.read_bytes()
    chunk_bin: bytes | None = None
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise InputError("truncated GLB header", path=path)
        _, version, length = struct.unpack_from("<III", data, 0)
        if version != 2 or length > len(data):
            raise InputError(f"expected a GLB version 2 of {length} bytes, got version {version}"
                             f" and {len(data)} bytes", path=path)
        json_len, json_type = struct.unpack_from("<II", data, 12)
        if json_type != _CHUNK_JSON or 20 + json_len > length:
            raise InputError("expected the first GLB chunk to be JSON", path=path)
        text = data[20:20 + json_len]
        pos = 20 + json_len
        if pos + 8 <= length:
            bin_len, bin_type = struct.unpack_from("<II", data, pos)
            if bin_type == _CHUNK_BIN and pos + 8 + bin_len <= length:
                chunk_bin = data[pos + 8:pos + 8 + bin_len]
    elif path.suffix.lower() == ".gltf":
        text = data
    else:
        raise InputError("not a GLB file (no 'glTF' magic); expected a glTF 2.0 .glb file",
                         path=path)
    try:
        gltf = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"glTF JSON is not valid ({exc})", path=path) from None
    if not isinstance(gltf, dict) or not str(gltf.get("asset", {}).get("version", "")).startswith(
            "2"):
        raise InputError("expected glTF JSON with asset.version '2.0'", path=path)
    buffers = []
    for i, buf in enumerate(gltf.get("buffers", [])):
        uri = buf.get("uri")
        if uri is None:
            if chunk_bin is None or i != 0:
                raise InputError(f"buffers[{i}] has no uri and there is no GLB binary chunk",
                                 path=path)
            buffers.append(chunk_bin)
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            ext = path.parent / uri
            if not ext.is_file():
                raise InputError(f"buffers[{i}] file {uri!r} not found beside it", path=path)
            buffers.append(ext.read_bytes())
    return _Document(path, gltf, buffers)


def _node_matrix(doc: _Document, i: int, node: dict) -> np.ndarray:
    if "matrix" in node:
        m = np.asarray(node["matrix"], dtype=np.float64)
        if m.shape != (16,):
            raise doc.fail(f"nodes[{i}].matrix: expected 16 numbers")
        return m.reshape(4, 4).T  # stored column-major
    m = np.eye(4)
    t = np.asarray(node.get("translation", (0, 0, 0)), dtype=np.float64)
    q = np.asarray(node.get("rotation", (0, 0, 0, 1)), dtype=np.float64)  # xyzw, as scipy
    s = np.asarray(node.get("scale", (1, 1, 1)), dtype=np.float64)
    if t.shape != (3,) or q.shape != (4,) or s.shape != (3,) or not np.linalg.norm(q) > 0:
        raise doc.fail(f"nodes[{i}]: expected translation (3), rotation (4), scale (3)")
    m[:3, :3] = Rotation.from_quat(q).as_matrix() * s
    m[:3, 3] = t
    return m


def read_gltf(path: str | PathLike) -> GltfSkin:
    """Decode the first skin of a glTF file and the triangles of every mesh node using it.

    Raises
    ------
    InputError
        Missing file, not GLB/glTF 2.0, bad JSON, no skinned mesh, missing JOINTS_0/WEIGHTS_0.
    """
    doc = _read_document(path)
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
    parents = np.full(len(nodes), -1, dtype=np.int64)
    for i, node in enumerate(nodes):
        for c in node.get("children", []):
            if not isinstance(c, int) or not 0 <= c < len(nodes) or parents[c] >= 0:
                raise doc.fail(f"nodes[{i}].children: expected indices of nodes without "
                               "another parent")
            parents[c] = i
    matrices = np.stack([_node_matrix(doc, i, n) for i, n in enumerate(nodes)])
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


class _BinaryBuilder:
    """Packs arrays into one 4-byte aligned buffer, one bufferView and accessor per array."""

    def __init__(self) -> None:
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, array: np.ndarray, ctype: int, atype: str, target: int | None,
            with_bounds: bool = False) -> int:
        data = np.ascontiguousarray(array, dtype=_COMPONENT_DTYPES[ctype]).tobytes()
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
    out = struct.pack("<III", _GLB_MAGIC, 2, total)
    out += struct.pack("<II", len(text), _CHUNK_JSON) + text
    out += struct.pack("<II", len(binary), _CHUNK_BIN) + binary
    write_atomically(path, lambda handle: handle.write(out))
