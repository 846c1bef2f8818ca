"""Rigged-mesh .npz reader and writer."""

from __future__ import annotations

import struct
import zipfile

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.rigged_mesh_npz import (
    read_rigged_mesh_npz,
    read_rigged_mesh_npz_attributes,
    write_rigged_mesh_npz,
)
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import canonical_skeleton


def _tetra() -> RiggedMesh:
    skeleton = canonical_skeleton()
    v = np.array([[0.0, 1.0, 0.0], [0.1, 1.0, 0.0], [0.0, 1.1, 0.0], [0.0, 1.0, 0.1]])
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    w = np.zeros((4, len(skeleton)))
    w[:, 0] = [1.0, 0.25, 0.5, 0.0]
    w[:, 2] = 1 - w[:, 0]
    return RiggedMesh(v, f, w, skeleton)


def test_round_trip(tmp_path):
    mesh = _tetra()
    path = tmp_path / "sub" / "m.npz"
    write_rigged_mesh_npz(path, mesh, {"generator_key": "abc"})
    back = read_rigged_mesh_npz(path)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-7)
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_allclose(back.weights, mesh.weights, atol=1e-7)
    assert back.skeleton.names == mesh.skeleton.names
    np.testing.assert_array_equal(back.skeleton.parents, mesh.skeleton.parents)
    np.testing.assert_array_equal(back.skeleton.upper_limits, mesh.skeleton.upper_limits)
    assert read_rigged_mesh_npz_attributes(path) == {"generator_key": "abc"}
    assert list(tmp_path.joinpath("sub").iterdir()) == [path]  # no temporary left behind


def test_missing_file_names_path(tmp_path):
    with pytest.raises(InputError, match="not found") as info:
        read_rigged_mesh_npz(tmp_path / "none.npz")
    assert info.value.path.endswith("none.npz")


def test_not_an_archive(tmp_path):
    path = tmp_path / "bad.npz"
    path.write_text("hello")
    with pytest.raises(InputError, match="npz"):
        read_rigged_mesh_npz(path)


def test_archive_without_mesh(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, x=np.zeros(3))
    with pytest.raises(InputError, match="missing"):
        read_rigged_mesh_npz(path)


def test_inconsistent_weights(tmp_path):
    path = tmp_path / "m.npz"
    write_rigged_mesh_npz(path, _tetra())
    data = dict(np.load(path))
    data["weight_indptr"] = data["weight_indptr"][:-1]
    np.savez(path, **data)
    with pytest.raises(InputError, match="CSR"):
        read_rigged_mesh_npz(path)


def test_a_damaged_member_is_an_input_error(tmp_path):
    # A corrupt deflate stream inside the archive was a zlib.error (found by
    # benchmarks/fuzz_readers.py on project folders).
    path = tmp_path / "m.npz"
    write_rigged_mesh_npz(path, _tetra())
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as archive:
        offset = archive.getinfo("vertices.npy").header_offset
    name, extra = struct.unpack("<HH", data[offset + 26:offset + 30])
    start = offset + 30 + name + extra  # the member's compressed bytes
    data[start:start + 4] = b"\xff" * 4
    path.write_bytes(bytes(data))
    with pytest.raises(InputError, match=r"expected a \.npz archive \(error"):
        read_rigged_mesh_npz(path)
