"""The glTF 2.0 container: GLB chunks, buffers and accessors decoded with numpy, node TRS.

Shared by the reader and writer in :mod:`sheetanim.io.gltf` (glTF 2.0 specification,
sections 3.6 and 4.4).
"""

from __future__ import annotations

import base64
import json
import struct
from os import PathLike
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError

GLB_MAGIC = 0x46546C67  # b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942

# componentType code -> numpy little-endian dtype (glTF 2.0 section 3.6.2.2)
COMPONENT_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


class Document:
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
        if ctype not in COMPONENT_DTYPES or atype not in TYPE_SIZES or not isinstance(count, int):
            raise self.fail(f"accessors[{index}]: expected a known componentType, type and count")
        dtype = np.dtype(COMPONENT_DTYPES[ctype])
        ncomp = TYPE_SIZES[atype]
        if "bufferView" not in acc:  # all zeros by the spec
            out = np.zeros((count, ncomp), dtype=dtype)
        else:
            view = self.item("bufferViews", acc["bufferView"])
            buf = self.buffers[self.buffer_index(view)]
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

    def buffer_index(self, view: dict) -> int:
        b = view.get("buffer")
        if not isinstance(b, int) or not 0 <= b < len(self.buffers):
            raise self.fail(f"bufferView refers to buffer {b}; the file has {len(self.buffers)}")
        return b


def read_document(path: str | PathLike) -> Document:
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
        if json_type != CHUNK_JSON or 20 + json_len > length:
            raise InputError("expected the first GLB chunk to be JSON", path=path)
        text = data[20:20 + json_len]
        pos = 20 + json_len
        if pos + 8 <= length:
            bin_len, bin_type = struct.unpack_from("<II", data, pos)
            if bin_type == CHUNK_BIN and pos + 8 + bin_len <= length:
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
    return Document(path, gltf, buffers)


def node_trs(doc: Document, i: int, node: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(translation (3,), rotation xyzw (4,), scale (3,))`` of a node given by TRS."""
    t = np.asarray(node.get("translation", (0, 0, 0)), dtype=np.float64)
    q = np.asarray(node.get("rotation", (0, 0, 0, 1)), dtype=np.float64)  # xyzw, as scipy
    s = np.asarray(node.get("scale", (1, 1, 1)), dtype=np.float64)
    if t.shape != (3,) or q.shape != (4,) or s.shape != (3,) or not np.linalg.norm(q) > 0:
        raise doc.fail(f"nodes[{i}]: expected translation (3), rotation (4), scale (3)")
    return t, q / np.linalg.norm(q), s


def node_matrix(doc: Document, i: int, node: dict) -> np.ndarray:
    if "matrix" in node:
        m = np.asarray(node["matrix"], dtype=np.float64)
        if m.shape != (16,):
            raise doc.fail(f"nodes[{i}].matrix: expected 16 numbers")
        return m.reshape(4, 4).T  # stored column-major
    return trs_matrices(*(x[None] for x in node_trs(doc, i, node)))[0]


def trs_matrices(translations: np.ndarray, rotations: np.ndarray, scales: np.ndarray
                 ) -> np.ndarray:
    """(N, 4, 4) float64: T * R * S of (N, 3) translations, (N, 4) xyzw rotations, scales."""
    m = np.tile(np.eye(4), (len(translations), 1, 1))
    m[:, :3, :3] = Rotation.from_quat(rotations).as_matrix() * np.asarray(scales)[:, None, :]
    m[:, :3, 3] = translations
    return m


def node_parents(doc: Document) -> np.ndarray:
    nodes = doc.gltf.get("nodes", [])
    parents = np.full(len(nodes), -1, dtype=np.int64)
    for i, node in enumerate(nodes):
        for c in node.get("children", []):
            if not isinstance(c, int) or not 0 <= c < len(nodes) or parents[c] >= 0:
                raise doc.fail(f"nodes[{i}].children: expected indices of nodes without "
                               "another parent")
            parents[c] = i
    return parents
