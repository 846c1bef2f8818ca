"""Skin weights of the template: nearest-primitive ownership, diffused over the surface."""

from __future__ import annotations

import igl
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from sheetanim.errors import InputError
from sheetanim.template.implicit_body import BodyPrimitives, primitive_distance

#: Softness of the initial ownership, metres of distance difference between primitives.
OWNERSHIP_SOFTNESS = 0.004
#: Heat-diffusion time, m^2: weights blend over roughly ``2 sqrt(t)`` around each joint.
DIFFUSION_TIME = 8e-4
#: Implicit steps the diffusion is split into; several give a Gaussian-like falloff instead
#: of the sharp-centred exponential kernel of a single step.
DIFFUSION_STEPS = 3
#: Weights below this are removed (smoothly: subtracted, clamped at 0, renormalised).
WEIGHT_FLOOR = 0.01


def skin_weights(vertices: np.ndarray, faces: np.ndarray, primitives: BodyPrimitives,
                 joint_count: int, *, diffusion_time: float = DIFFUSION_TIME) -> np.ndarray:
    """Linear-blend weights that fall off smoothly across joints.

    Each vertex first belongs (softly) to the bone of its nearest primitive; one implicit
    heat-diffusion step over the surface (cotangent Laplacian) then spreads the ownership along
    the surface, so weights blend across joints but never jump between parts that are close in
    space and far apart on the surface (the two thighs).

    Parameters
    ----------
    vertices : (V, 3) float64
    faces : (T, 3) int64
    primitives : BodyPrimitives
        The primitives the surface was built from; their ``bones`` index the columns.
    joint_count : int
        ``J``, the number of columns.
    diffusion_time : float
        See :data:`DIFFUSION_TIME`.

    Returns
    -------
    (V, J) float64
        Non-negative, rows sum to 1, zero for joints without primitives.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise InputError(f"expected (V, 3) vertices, got {vertices.shape}", argument="vertices")
    if primitives.bones.max() >= joint_count:
        raise InputError(f"primitives refer to joint {primitives.bones.max()} of "
                         f"{joint_count}", argument="joint_count")
    distance = np.full((len(vertices), joint_count), np.inf)
    for i, bone in enumerate(primitives.bones):
        distance[:, bone] = np.minimum(distance[:, bone],
                                       primitive_distance(primitives, i, vertices))
    closest = distance.min(axis=1, keepdims=True)
    ownership = np.exp(-(distance - closest) / OWNERSHIP_SOFTNESS)
    ownership /= ownership.sum(axis=1, keepdims=True)

    laplacian = igl.cotmatrix(vertices, faces)
    mass = igl.massmatrix(vertices, faces, igl.MASSMATRIX_TYPE_VORONOI)
    system = scipy.sparse.csc_matrix(mass - (diffusion_time / DIFFUSION_STEPS) * laplacian)
    solve = scipy.sparse.linalg.factorized(system)
    weights = ownership
    for _ in range(DIFFUSION_STEPS):
        rhs = mass @ weights
        weights = np.column_stack([solve(rhs[:, j]) if weights[:, j].any() else
                                   np.zeros(len(vertices)) for j in range(joint_count)])
    weights = np.maximum(weights - WEIGHT_FLOOR, 0.0)
    return weights / weights.sum(axis=1, keepdims=True)
