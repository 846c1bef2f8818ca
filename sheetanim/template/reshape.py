"""Deform a template of fixed topology from one body shape to another."""

from __future__ import annotations

import numpy as np

from sheetanim.errors import InputError
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import CANONICAL_JOINTS
from sheetanim.template.body_shape import BodyShape, bone_frames


def reshape(mesh: RiggedMesh, from_shape: BodyShape, to_shape: BodyShape) -> RiggedMesh:
    """Move ``mesh``, built for ``from_shape``, to the proportions of ``to_shape``.

    Every vertex is written relative to each bone that weighs on it: a fraction along the bone
    plus an offset in the bone's (axis, front, side) frame. The bone lengths of ``to_shape``
    move the joints (:meth:`Skeleton.with_bone_scale`), the ratio of front and side radii
    (interpolated along the bone) scales the offset's front and side components, and the
    per-bone results are blended with the skin weights. The map is smooth and exactly the
    identity when the shapes are equal.

    Parameters
    ----------
    mesh : RiggedMesh
        Rest-pose mesh on the canonical joints, with the proportions of ``from_shape``.
    from_shape, to_shape : BodyShape

    Returns
    -------
    RiggedMesh
        Same faces and weights; new vertices and rest skeleton.
    """
    if mesh.skeleton.names != CANONICAL_JOINTS:
        raise InputError("expected a mesh skinned to the canonical joints", argument="mesh")
    for name, shape in (("from_shape", from_shape), ("to_shape", to_shape)):
        if not isinstance(shape, BodyShape):
            raise InputError(f"expected a BodyShape, got {type(shape).__name__}", argument=name)
    skeleton = mesh.skeleton
    scale = to_shape.joint_offset_scale(skeleton) / from_shape.joint_offset_scale(skeleton)
    target = skeleton.with_bone_scale(scale)
    axes, fronts, sides = bone_frames(skeleton)
    # Only the (vertex, bone) pairs with weight: a few per vertex instead of all J.
    rows, bones = np.nonzero(mesh.weights)
    if np.any(skeleton.bone_lengths[bones] <= 0):
        raise InputError("expected weights only on joints that have a bone", argument="mesh")
    weight = mesh.weights[rows, bones]
    length = skeleton.bone_lengths[bones]
    rel = mesh.vertices[rows] - skeleton.rest_positions[bones]
    along = np.sum(rel * axes[bones], axis=1)
    front = np.sum(rel * fronts[bones], axis=1)
    side = np.sum(rel * sides[bones], axis=1)
    t = np.clip(along / length, 0.0, 1.0)
    along *= target.bone_lengths[bones] / length
    front *= _radius(to_shape.front_radii, bones, t) / _radius(from_shape.front_radii, bones, t)
    side *= _radius(to_shape.side_radii, bones, t) / _radius(from_shape.side_radii, bones, t)
    moved = (target.rest_positions[bones] + along[:, None] * axes[bones]
             + front[:, None] * fronts[bones] + side[:, None] * sides[bones])
    total = np.bincount(rows, weight, minlength=len(mesh.vertices))
    vertices = np.column_stack([np.bincount(rows, weight * moved[:, k],
                                            minlength=len(mesh.vertices)) for k in range(3)])
    # Dividing by the weight sum keeps shape -> same shape exact for float32-rounded weights.
    vertices /= total[:, None]
    return mesh.with_vertices(vertices, target)


def _radius(radii: np.ndarray, bones: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Radius of each bone at fraction ``t`` along it, from (J, 2) start/end radii."""
    r = radii[bones]
    return r[:, 0] + t * (r[:, 1] - r[:, 0])
