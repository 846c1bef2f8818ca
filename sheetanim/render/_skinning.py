"""Linear blend skinning, vectorised over vertices and frames."""

from __future__ import annotations

import numpy as np

from sheetanim.errors import InputError
from sheetanim.rigged_mesh import RiggedMesh


def bone_transforms(
    mesh: RiggedMesh, rotations: np.ndarray, root_positions: np.ndarray
) -> np.ndarray:
    """Per-joint skinning matrices taking rest-pose points to posed points.

    Parameters
    ----------
    mesh : RiggedMesh
    rotations : (..., J, 4) float64
        Local joint rotations (scalar-last quaternions).
    root_positions : (..., 3) float64

    Returns
    -------
    (..., J, 3, 4) float64
        ``[A | t]`` with ``posed = A @ rest + t``.
    """
    world, pos = mesh.skeleton.forward_kinematics(rotations, root_positions)
    rest = mesh.skeleton.rest_positions
    t = pos - np.einsum("...jab,jb->...ja", world, rest)
    return np.concatenate([world, t[..., None]], axis=-1)


def skin(mesh: RiggedMesh, rotations: np.ndarray, root_positions: np.ndarray) -> np.ndarray:
    """Posed vertex positions by linear blend skinning.

    Parameters
    ----------
    mesh : RiggedMesh
    rotations : (J, 4) or (F, J, 4) float64
        Local joint rotations, one pose or a batch.
    root_positions : (3,) or (F, 3) float64

    Returns
    -------
    (V, 3) or (F, V, 3) float64
    """
    rotations = np.asarray(rotations, dtype=np.float64)
    if rotations.ndim not in (2, 3):
        raise InputError(f"expected (J, 4) or (F, J, 4), got {rotations.shape}",
                         argument="rotations")
    m = bone_transforms(mesh, rotations, root_positions)
    # Blend the 12 matrix entries per vertex first: one (V, J) @ (J, 12) product per frame
    # instead of J matrix-vector products per vertex.
    flat = m.reshape(m.shape[:-2] + (12,))
    blended = np.einsum("vj,...jk->...vk", mesh.weights, flat, optimize=True)
    blended = blended.reshape(blended.shape[:-1] + (3, 4))
    v = mesh.vertices
    return np.einsum("...vab,vb->...va", blended[..., :3], v, optimize=True) + blended[..., 3]
