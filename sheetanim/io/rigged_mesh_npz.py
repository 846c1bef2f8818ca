"""Read and write a :class:`RiggedMesh` as a compressed ``.npz`` archive.

Layout (all arrays): ``vertices`` (V, 3) float32, ``faces`` (T, 3) int32, skin weights as CSR
rows ``weight_indptr`` (V+1,) int32 / ``weight_joints`` (nnz,) int16 / ``weight_values`` (nnz,)
float32, the skeleton as ``joint_names`` (J,) str, ``joint_parents`` (J,) int32,
``rest_positions`` (J, 3) float64, ``lower_limits`` / ``upper_limits`` (J, 3) float64, a
``format_version`` scalar and free-form string ``attributes`` as ``attribute_<key>`` entries.
"""

from __future__ import annotations

import zipfile
import zlib
from collections.abc import Mapping
from os import PathLike
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import write_atomically
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import Skeleton

FORMAT_VERSION = 1
_REQUIRED = ("format_version", "vertices", "faces", "weight_indptr", "weight_joints",
             "weight_values", "joint_names", "joint_parents", "rest_positions",
             "lower_limits", "upper_limits")


def write_rigged_mesh_npz(path: str | PathLike, mesh: RiggedMesh,
                          attributes: Mapping[str, str] | None = None) -> None:
    """Write ``mesh`` (and string ``attributes``) to ``path``, atomically.

    Vertices and weights are stored as float32; weights sparsely (zeros dropped).
    """
    path = Path(path)
    rows, joints = np.nonzero(mesh.weights)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=len(mesh.vertices)))])
    arrays = {
        "format_version": np.array(FORMAT_VERSION),
        "vertices": mesh.vertices.astype(np.float32),
        "faces": mesh.faces.astype(np.int32),
        "weight_indptr": indptr.astype(np.int32),
        "weight_joints": joints.astype(np.int16),
        "weight_values": mesh.weights[rows, joints].astype(np.float32),
        "joint_names": np.array(mesh.skeleton.names, dtype=str),
        "joint_parents": mesh.skeleton.parents.astype(np.int32),
        "rest_positions": mesh.skeleton.rest_positions,
        "lower_limits": mesh.skeleton.lower_limits,
        "upper_limits": mesh.skeleton.upper_limits,
    }
    for key, value in (attributes or {}).items():
        arrays[f"attribute_{key}"] = np.array(str(value))
    write_atomically(path, lambda handle: np.savez_compressed(handle, **arrays))


def _load(path: str | PathLike) -> dict[str, np.ndarray]:
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            data = {key: archive[key] for key in archive.files}
    except FileNotFoundError:
        raise InputError("file not found", path=path) from None
    except (OSError, ValueError, EOFError, RuntimeError, NotImplementedError, zlib.error,
            zipfile.BadZipFile) as error:  # what damaged archives raise (an "encrypted" flag)
        raise InputError(f"expected a .npz archive ({type(error).__name__}: {error})"[:300],
                         path=path) from None
    missing = [key for key in _REQUIRED if key not in data]
    if missing:
        raise InputError(f"expected a rigged-mesh archive; missing {', '.join(missing)}",
                         path=path)
    if int(data["format_version"]) != FORMAT_VERSION:
        raise InputError(f"expected format version {FORMAT_VERSION}, got "
                         f"{int(data['format_version'])}", path=path)
    return data


def read_rigged_mesh_npz(path: str | PathLike) -> RiggedMesh:
    """Read a mesh written by :func:`write_rigged_mesh_npz` (float32 values widened)."""
    data = _load(path)
    vertices = data["vertices"].astype(np.float64)
    names = tuple(str(n) for n in data["joint_names"])
    indptr = data["weight_indptr"].astype(np.int64)
    joints = data["weight_joints"].astype(np.int64)
    if (indptr.shape != (len(vertices) + 1,) or indptr[-1] != len(joints)
            or np.any(np.diff(indptr) < 0) or (joints.size and (joints.min() < 0
                                                               or joints.max() >= len(names)))):
        raise InputError("expected CSR weight rows, one per vertex, into the joints", path=path)
    weights = np.zeros((len(vertices), len(names)))
    rows = np.repeat(np.arange(len(vertices)), np.diff(indptr))
    weights[rows, joints] = data["weight_values"].astype(np.float64)
    try:
        skeleton = Skeleton(names, data["joint_parents"], data["rest_positions"],
                            data["lower_limits"], data["upper_limits"])
        return RiggedMesh(vertices, data["faces"], weights, skeleton)
    except InputError as error:
        raise InputError(error.message, argument=error.argument,
                         path=path) from None


def read_rigged_mesh_npz_attributes(path: str | PathLike) -> dict[str, str]:
    """The string attributes stored beside the mesh in ``path``."""
    data = _load(path)
    prefix = "attribute_"
    return {key[len(prefix):]: str(value) for key, value in data.items()
            if key.startswith(prefix)}
