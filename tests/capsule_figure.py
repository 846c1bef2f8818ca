"""A procedural rigged figure for tests: one rigidly skinned capsule per canonical bone.

Stands in for the real template mesh where a test needs a humanoid whose bones are known
exactly (each face belongs to the bone its capsule follows).
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import END_JOINTS, Skeleton, canonical_skeleton

# Capsule radius of each bone, metres.
_RADII = {
    "pelvis": 0.13, "spine": 0.12, "chest": 0.14, "neck": 0.05, "head": 0.1,
    "clavicle": 0.045, "shoulder": 0.05, "elbow": 0.04, "wrist": 0.035,
    "hip": 0.07, "knee": 0.055, "ankle": 0.045,
}


def _radius(name: str) -> float:
    return _RADII.get(name, _RADII.get(name.split("_", 1)[-1], 0.05))


def capsule_figure(skeleton: Skeleton | None = None, sections: int = 16) -> RiggedMesh:
    """One capsule along every bone of ``skeleton`` (canonical by default), weights one-hot."""
    skeleton = canonical_skeleton() if skeleton is None else skeleton
    rest = skeleton.rest_positions
    vertices, faces, owners = [], [], []
    count = 0
    for j, name in enumerate(skeleton.names):
        child = skeleton.primary_child[j]
        if name in END_JOINTS or child < 0:
            continue
        start, end = rest[j], rest[child]
        axis = end - start
        length = float(np.linalg.norm(axis))
        capsule = trimesh.creation.capsule(height=length, radius=_radius(name),
                                           count=[sections, sections])
        align = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis / length)
        align[:3, 3] = (start + end) / 2.0
        capsule.apply_transform(align)
        vertices.append(capsule.vertices)
        faces.append(capsule.faces + count)
        owners.append(np.full(len(capsule.vertices), j))
        count += len(capsule.vertices)
    owner = np.concatenate(owners)
    weights = np.zeros((count, len(skeleton)))
    weights[np.arange(count), owner] = 1.0
    return RiggedMesh(np.concatenate(vertices), np.concatenate(faces), weights, skeleton)


def arm_across_torso_pose(skeleton: Skeleton | None = None) -> np.ndarray:
    """(J, 4) local rotations: left upper arm pointing forward, forearm folded across the chest."""
    skeleton = canonical_skeleton() if skeleton is None else skeleton
    q = skeleton.identity_rotations()
    q[skeleton.index("left_shoulder")] = Rotation.from_euler("y", -80, degrees=True).as_quat()
    q[skeleton.index("left_elbow")] = Rotation.from_euler("y", -105, degrees=True).as_quat()
    return q
