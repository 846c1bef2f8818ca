"""Mesh the implicit body into the template character: marching cubes, decimation, skinning."""

from __future__ import annotations

import igl
import numpy as np

from sheetanim.errors import InputError
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.template.body_shape import BodyShape
from sheetanim.template.implicit_body import (
    BLEND_RADIUS,
    BodyPrimitives,
    body_field,
    body_primitives,
)
from sheetanim.template.skin_weights import skin_weights

#: Marching-cubes cell size, metres.
DEFAULT_VOXEL_SIZE = 0.004
#: Triangle count after decimation.
DEFAULT_FACE_COUNT = 12000
# Coarse cells (in fine cells per side) used to find where the surface is.
_COARSE = 4
# Bourke's corner order, which igl.marching_cubes expects for sparse cells.
_CUBE_CORNERS = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                          (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)], dtype=np.int64)


def mesh_body(primitives: BodyPrimitives, voxel_size: float = DEFAULT_VOXEL_SIZE
              ) -> tuple[np.ndarray, np.ndarray]:
    """Zero level set of the body field by marching cubes on a sparse band of cells.

    Parameters
    ----------
    primitives : BodyPrimitives
    voxel_size : float
        Marching-cubes cell size, metres.

    Returns
    -------
    vertices : (V, 3) float64
    faces : (T, 3) int64
        Closed surface, counter-clockwise seen from outside.
    """
    coarse = voxel_size * _COARSE
    lo, hi = primitives.bounds(2 * coarse)
    origin = np.floor(lo.min(axis=0) / coarse) * coarse
    counts = np.ceil((hi.max(axis=0) - origin) / coarse).astype(np.int64)
    # Coarse pass: keep coarse cells whose centre lies within a cell diagonal (twice the
    # half-diagonal, since the field is only close to a distance) of the surface.
    ijk = np.stack(np.meshgrid(*(np.arange(c) for c in counts), indexing="ij"), axis=-1)
    ijk = ijk.reshape(-1, 3)
    centres = origin + (ijk + 0.5) * coarse
    band = np.sqrt(3.0) * coarse
    near = np.abs(body_field(primitives, centres, reach=band + BLEND_RADIUS)) < band
    # Fine pass: every fine cell of the kept coarse cells, corners shared through integer keys.
    sub = np.stack(np.meshgrid(*(np.arange(_COARSE),) * 3, indexing="ij"), axis=-1)
    cells = (ijk[near][:, None, :] * _COARSE + sub.reshape(1, -1, 3)).reshape(-1, 3)
    corners = (cells[:, None, :] + _CUBE_CORNERS[None]).reshape(-1, 3)
    n = counts * _COARSE + 1
    keys = corners[:, 0] + n[0] * (corners[:, 1] + n[1] * corners[:, 2])
    unique, inverse = np.unique(keys, return_inverse=True)
    grid = np.stack([unique % n[0], (unique // n[0]) % n[1], unique // (n[0] * n[1])], axis=1)
    points = origin + grid * voxel_size
    values = body_field(primitives, points, reach=band + BLEND_RADIUS)
    vertices, faces, _ = igl.marching_cubes(values, points, inverse.reshape(-1, 8), 0.0)
    return vertices, faces


def decimate(vertices: np.ndarray, faces: np.ndarray, face_count: int
             ) -> tuple[np.ndarray, np.ndarray]:
    """Reduce a closed manifold mesh to ``face_count`` triangles.

    libigl's shortest-edge collapse keeps triangles near equilateral (qslim leaves slivers
    along the limbs, which bend badly when skinned).
    """
    v = np.asfortranarray(vertices, dtype=np.float64)
    f = np.asfortranarray(faces, dtype=np.int32)
    out_v, out_f, _, _ = igl.decimate(v, f, face_count)
    used = np.unique(out_f)
    remap = np.full(len(out_v), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return np.ascontiguousarray(out_v[used]), remap[out_f]


def project_to_surface(primitives: BodyPrimitives, vertices: np.ndarray,
                       iterations: int = 2) -> np.ndarray:
    """Newton steps moving points onto the body's zero level set (undoing decimation's shrink).

    Parameters
    ----------
    primitives : BodyPrimitives
    vertices : (V, 3) float64
    iterations : int

    Returns
    -------
    (V, 3) float64
    """
    step = 1e-4
    points = np.array(vertices, dtype=np.float64)
    for _ in range(iterations):
        value = body_field(primitives, points)
        gradient = np.column_stack([body_field(primitives, points + step * axis)
                                    - body_field(primitives, points - step * axis)
                                    for axis in np.eye(3)]) / (2 * step)
        norm2 = np.sum(gradient * gradient, axis=1)
        points -= (value / np.maximum(norm2, 1e-12))[:, None] * gradient
    return points


def generate_template(shape: BodyShape | None = None, *, voxel_size: float = DEFAULT_VOXEL_SIZE,
                      face_count: int = DEFAULT_FACE_COUNT) -> RiggedMesh:
    """Build the template character for a body shape.

    Parameters
    ----------
    shape : BodyShape, optional
        Proportions; :meth:`BodyShape.default` when omitted.
    voxel_size : float
        Marching-cubes cell size, metres.
    face_count : int
        Triangles after decimation.

    Returns
    -------
    RiggedMesh
        Closed genus-0 surface in the T-pose of ``shape.skeleton()``, skinned to it.
    """
    shape = BodyShape.default() if shape is None else shape
    if not isinstance(shape, BodyShape):
        raise InputError(f"expected a BodyShape, got {type(shape).__name__}", argument="shape")
    if not 0.001 <= voxel_size <= 0.02:
        raise InputError(f"expected a cell size between 0.001 and 0.02 m, got {voxel_size}",
                         argument="voxel_size")
    if face_count < 1000:
        raise InputError(f"expected at least 1000 faces, got {face_count}",
                         argument="face_count")
    skeleton = shape.skeleton()
    primitives = body_primitives(skeleton, shape)
    vertices, faces = decimate(*mesh_body(primitives, voxel_size), face_count)
    vertices = project_to_surface(primitives, vertices)
    weights = skin_weights(vertices, faces, primitives, len(skeleton))
    return RiggedMesh(vertices, faces, weights, skeleton)
