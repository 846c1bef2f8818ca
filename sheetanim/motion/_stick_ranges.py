"""Joint ranges of motion of lifted stick figures, many candidate poses at once.

A candidate pose is a set of 3D stick joints; its joint rotations come from
:func:`~sheetanim.motion._retarget.world_rotations_from_points` (the same the key-pose motion
gets), and each joint's local rotation, as intrinsic 'XYZ' Euler angles, is held against the
canonical skeleton's range of motion. A canonical joint the figure does not draw (spine,
clavicles) takes no rotation of its own, so its range is added to its drawn child's.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sheetanim.motion._retarget import world_rotations_from_points
from sheetanim.skeleton import Skeleton


def euler_xyz(matrices: np.ndarray) -> np.ndarray:
    """(..., 3) intrinsic 'XYZ' angles, radians, of rotation matrices (..., 3, 3).

    Written out (``R = Rx Ry Rz``) rather than through scipy: thousands of candidate joints a
    pose, and no gimbal-lock warning where the middle angle reaches 90 degrees.
    """
    m = matrices
    x = np.arctan2(-m[..., 1, 2], m[..., 2, 2])
    y = np.arcsin(np.clip(m[..., 0, 2], -1.0, 1.0))
    z = np.arctan2(-m[..., 0, 1], m[..., 0, 0])
    return np.stack([x, y, z], axis=-1)


#: Bend sine above which a limb's bend plane twists its upper bone and hinge.
BENT_SINE = 0.3
_LATERAL = frozenset({"pelvis", "spine", "chest", "neck", "head"})
_HINGE_OF = {"left_shoulder": "left_elbow", "right_shoulder": "right_elbow",
             "left_elbow": "left_elbow", "right_elbow": "right_elbow",
             "left_hip": "left_knee", "right_hip": "right_knee",
             "left_knee": "left_knee", "right_knee": "right_knee"}


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]
    return v / np.maximum(norm, 1e-12)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of (..., 3) vectors without its axis handling (called thousands of times)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def lateral_references(points: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The left-pointing twist reference of each trunk joint, (F, 3) each.

    The hips' line turns the pelvis, the shoulders' the chest, neck and head (a stick head
    has no orientation of its own), their mean the spine.
    """
    hips = _unit(points["left_hip"] - points["right_hip"])
    shoulders = _unit(points["left_shoulder"] - points["right_shoulder"])
    return {"pelvis": hips, "spine": _unit(hips + shoulders), "chest": shoulders,
            "neck": shoulders, "head": shoulders}


def stick_world_rotations(skeleton: Skeleton, points: dict[str, np.ndarray]) -> np.ndarray:
    """(F, J, 3, 3) world rotations of ``skeleton``'s joints posed on stick points (F, 3)."""
    frames = len(next(iter(points.values())))
    return world_rotations_from_points(skeleton, points, lateral_references(points), frames)


def _frame(bone: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """(F, 3, 3) orthonormal frames, columns: ``bone``, ``secondary`` off it, their cross."""
    second = _unit(secondary - np.sum(secondary * bone, -1, keepdims=True) * bone)
    return np.stack([bone, second, _cross(bone, second)], axis=-1)


def _arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(F, 3, 3) smallest rotations taking unit ``a`` onto unit ``b`` (Rodrigues)."""
    axis = _cross(a, b)
    cos = np.sum(a * b, -1)
    k = np.zeros(a.shape + (3,))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -axis[..., 2], axis[..., 1], -axis[..., 0]
    k = k - np.swapaxes(k, -1, -2)
    # (1 - cos) / sin^2 = 1 / (1 + cos); opposite vectors (cos -1) are clipped, a far turn.
    scale = 1.0 / np.maximum(1.0 + cos, 1e-6)
    return np.eye(3) + k + (k @ k) * scale[..., None, None]


def _rest_hinge_normal(skeleton: Skeleton, joint: int) -> np.ndarray:
    """Rest normal (upper x folded lower bone) of the plane hinge ``joint`` bends in."""
    child = int(skeleton.primary_child[joint])
    span = skeleton.upper_limits[joint] - skeleton.lower_limits[joint]
    axis = int(np.argmax(span))
    low, high = skeleton.lower_limits[joint, axis], skeleton.upper_limits[joint, axis]
    angles = np.zeros(3)
    angles[axis] = high if abs(high) >= abs(low) else low
    lower = xyz_matrix(angles) @ skeleton.offsets[child]
    return _unit(_cross(skeleton.offsets[joint], lower))


@dataclass(frozen=True, eq=False)
class _Step:
    """How :func:`quick_world_rotations` poses one joint: copy, twist to a lateral, or arc."""

    joint: int
    parent: int
    kind: str
    start: tuple[str, ...] = ()
    target: str = ""
    rest_bone: np.ndarray | None = None
    rest_frame: np.ndarray | None = None  # transposed rest frame of the twist
    hinge: tuple[str, str, str] = ()  # grand, hinge, end joints of the limb's bend


@functools.lru_cache(maxsize=64)
def _plan(skeleton: Skeleton, drawn: frozenset[str]) -> tuple[_Step, ...]:
    rest = skeleton.rest_positions
    steps = []
    for j, name in enumerate(skeleton.names):
        p = int(skeleton.parents[j])
        target = int(skeleton.primary_child[j])
        while target >= 0 and skeleton.names[target] not in drawn:
            target = int(skeleton.primary_child[target])
        if name not in drawn or target < 0:
            steps.append(_Step(j, p, "copy"))
            continue
        start: tuple[str, ...] = (name,)
        start_rest = rest[j]
        if p < 0:
            start = ("left_hip", "right_hip")
            start_rest = rest[[skeleton.index(n) for n in start]].mean(axis=0)
        rest_bone = _unit(rest[target] - start_rest)
        kind, secondary, hinge = "arc", None, ()
        if name in _LATERAL:
            kind, secondary = "lateral", np.array([1.0, 0.0, 0.0])
        elif name in _HINGE_OF:
            h = skeleton.index(_HINGE_OF[name])
            limb = (skeleton.names[int(skeleton.parents[h])], skeleton.names[h],
                    skeleton.names[int(skeleton.primary_child[h])])
            if all(n in drawn for n in limb):
                hinge, secondary = limb, _rest_hinge_normal(skeleton, h)
        frame = None if secondary is None else _frame(rest_bone, secondary).T
        steps.append(_Step(j, p, kind, start, skeleton.names[target], rest_bone, frame, hinge))
    return tuple(steps)


def quick_world_rotations(skeleton: Skeleton, points: dict[str, np.ndarray]) -> np.ndarray:
    """(F, J, 3, 3) world rotations as :func:`stick_world_rotations`, lean, for scoring.

    Each drawn joint turns its bone onto the drawn one; trunk joints twist to their lateral
    references, the upper bone and hinge of a bent limb to its bend plane (hard switch at
    :data:`BENT_SINE`; a straight limb takes the smallest turn from its parent), every other
    joint the smallest turn. Pure numpy, its plan cached per set of drawn joints: thousands
    of candidate joints a pose.
    """
    frames = len(next(iter(points.values())))
    lateral = lateral_references(points)
    world = np.empty((frames, len(skeleton), 3, 3))
    normals: dict[tuple[str, ...], np.ndarray] = {}
    for step in _plan(skeleton, frozenset(points)):
        parent = np.broadcast_to(np.eye(3), (frames, 3, 3)) if step.parent < 0 \
            else world[:, step.parent]
        if step.kind == "copy":
            world[:, step.joint] = parent
            continue
        start = points[step.start[0]] if len(step.start) == 1 \
            else 0.5 * (points[step.start[0]] + points[step.start[1]])
        bone = _unit(points[step.target] - start)
        if step.kind == "lateral":
            name = skeleton.names[step.joint]
            world[:, step.joint] = _frame(bone, lateral[name]) @ step.rest_frame
            continue
        world[:, step.joint] = _arc(parent @ step.rest_bone, bone) @ parent
        if not step.hinge:
            continue
        if step.hinge not in normals:
            grand, hinge, end = (points[n] for n in step.hinge)
            normals[step.hinge] = _cross(_unit(hinge - grand), _unit(end - hinge))
        normal = normals[step.hinge]
        bent = np.einsum("fi,fi->f", normal, normal) > BENT_SINE**2
        if np.any(bent):
            twisted = _frame(bone[bent], normal[bent]) @ step.rest_frame
            world[bent, step.joint] = twisted
    return world


def local_angles(skeleton: Skeleton, world: np.ndarray) -> np.ndarray:
    """(F, J, 3) intrinsic 'XYZ' local angles, radians, of world rotations (F, J, 3, 3)."""
    parents = skeleton.parents.copy()
    parents[0] = 0
    local = np.swapaxes(world[:, parents], -1, -2) @ world
    local[:, 0] = world[:, 0]
    return euler_xyz(local)


@functools.lru_cache(maxsize=64)
def effective_limits(skeleton: Skeleton, drawn: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(J, 3) lower and upper limits, radians, of each joint posed from ``drawn`` joints.

    An undrawn joint between two drawn ones takes its parent's world rotation, so its child's
    local rotation holds both turns: their ranges add. Cached (read-only arrays).
    """
    lower = skeleton.lower_limits.copy()
    upper = skeleton.upper_limits.copy()
    present = set(drawn)
    for j in range(1, len(skeleton)):
        p = int(skeleton.parents[j])
        while p > 0 and skeleton.names[p] not in present:
            lower[j] += skeleton.lower_limits[p]
            upper[j] += skeleton.upper_limits[p]
            p = int(skeleton.parents[p])
    lower, upper = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    lower.setflags(write=False)
    upper.setflags(write=False)
    return lower, upper


def _wrap(angles: np.ndarray) -> np.ndarray:
    return (angles + np.pi) % (2.0 * np.pi) - np.pi


def outside_range(angles: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(...) radians 'XYZ' angles (..., 3) lie outside their range, summed over the axes."""
    return np.sum(np.maximum(lower - angles, 0.0) + np.maximum(angles - upper, 0.0), axis=-1)


def within_range(angles: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The 'XYZ' angles (..., 3) of the same rotations that lie nearer their range.

    Every rotation has two 'XYZ' triples, ``(x, y, z)`` and ``(x + pi, pi - y, z + pi)``;
    :func:`euler_xyz` gives the one with ``|y| <= 90`` degrees, but an elbow flexes about
    its middle axis by up to 150.
    """
    other = _wrap(angles * [1.0, -1.0, 1.0] + [np.pi, np.pi, np.pi])
    better = outside_range(other, lower, upper) < outside_range(angles, lower, upper)
    return np.where(better[..., None], other, angles)


def range_excess(angles: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(F, J) radians each joint's local angles (F, J, 3) lie outside its range, summed."""
    return outside_range(within_range(angles, lower, upper), lower, upper)


def clamp_angles(angles: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The same rotations' angles (..., 3) moved to the nearest boundary of the range."""
    return np.clip(within_range(angles, lower, upper), lower, upper)


def xyz_matrix(angles: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of intrinsic 'XYZ' angles (3,), radians (``Rx Ry Rz``)."""
    cx, cy, cz = np.cos(angles)
    sx, sy, sz = np.sin(angles)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rx @ ry @ rz
