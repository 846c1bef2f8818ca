"""The canonical humanoid skeleton that the whole project speaks.

Conventions: right-handed, Y up, metres; the character faces +Z, so its left side is +X.
Every joint frame is aligned with the world axes in the rest pose (a T-pose), so an identity
local rotation everywhere reproduces the rest pose and bone directions are the rest offsets.

A *bone* is named after the joint that drives it: bone ``left_elbow`` is the forearm, from the
elbow to the wrist. Skin weights, bone-id buffers and silhouette curves all index bones by
joint index.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array

# name, parent, rest position (x, y, z) in metres. Anatomical placement for a 1.75 m adult.
_CANONICAL: tuple[tuple[str, str | None, tuple[float, float, float]], ...] = (
    ("pelvis", None, (0.0, 0.95, 0.0)),
    ("spine", "pelvis", (0.0, 1.07, -0.01)),
    ("chest", "spine", (0.0, 1.25, -0.01)),
    ("neck", "chest", (0.0, 1.45, -0.02)),
    ("head", "neck", (0.0, 1.55, 0.0)),
    ("head_top", "head", (0.0, 1.75, 0.0)),
    ("left_clavicle", "chest", (0.03, 1.40, 0.0)),
    ("left_shoulder", "left_clavicle", (0.18, 1.41, -0.01)),
    ("left_elbow", "left_shoulder", (0.45, 1.41, -0.01)),
    ("left_wrist", "left_elbow", (0.70, 1.41, -0.01)),
    ("left_hand", "left_wrist", (0.87, 1.41, -0.01)),
    ("right_clavicle", "chest", (-0.03, 1.40, 0.0)),
    ("right_shoulder", "right_clavicle", (-0.18, 1.41, -0.01)),
    ("right_elbow", "right_shoulder", (-0.45, 1.41, -0.01)),
    ("right_wrist", "right_elbow", (-0.70, 1.41, -0.01)),
    ("right_hand", "right_wrist", (-0.87, 1.41, -0.01)),
    ("left_hip", "pelvis", (0.09, 0.91, 0.0)),
    ("left_knee", "left_hip", (0.09, 0.50, 0.01)),
    ("left_ankle", "left_knee", (0.09, 0.08, -0.02)),
    ("left_toe", "left_ankle", (0.09, 0.02, 0.13)),
    ("right_hip", "pelvis", (-0.09, 0.91, 0.0)),
    ("right_knee", "right_hip", (-0.09, 0.50, 0.01)),
    ("right_ankle", "right_knee", (-0.09, 0.08, -0.02)),
    ("right_toe", "right_ankle", (-0.09, 0.02, 0.13)),
)

#: Canonical joint names, in index order. Part of the public interface.
CANONICAL_JOINTS: tuple[str, ...] = tuple(name for name, _, _ in _CANONICAL)

#: Joints that only mark the end of a chain; they carry no skin and no bone of their own.
END_JOINTS: frozenset[str] = frozenset(
    {"head_top", "left_hand", "right_hand", "left_toe", "right_toe"}
)

# Ranges of motion of the local rotation as intrinsic 'XYZ' Euler angles in degrees,
# (lower xyz, upper xyz). X flexes forward/back, Y twists or (for arms) swings forward,
# Z abducts sideways. Values follow common clinical ranges, widened a little because drawn
# poses exaggerate.
_RANGE_OF_MOTION: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "pelvis": ((-180, -180, -180), (180, 180, 180)),
    "spine": ((-30, -35, -30), (60, 35, 30)),
    "chest": ((-25, -35, -25), (40, 35, 25)),
    "neck": ((-40, -60, -35), (50, 60, 35)),
    "head": ((-30, -40, -20), (30, 40, 20)),
    "head_top": ((0, 0, 0), (0, 0, 0)),
    "left_clavicle": ((-15, -20, -10), (15, 20, 30)),
    "left_shoulder": ((-90, -120, -100), (90, 60, 90)),
    "left_elbow": ((-10, -150, -10), (10, 5, 10)),
    "left_wrist": ((-45, -30, -80), (45, 30, 80)),
    "left_hand": ((0, 0, 0), (0, 0, 0)),
    "right_clavicle": ((-15, -20, -30), (15, 20, 10)),
    "right_shoulder": ((-90, -60, -90), (90, 120, 100)),
    "right_elbow": ((-10, -5, -10), (10, 150, 10)),
    "right_wrist": ((-45, -30, -80), (45, 30, 80)),
    "right_hand": ((0, 0, 0), (0, 0, 0)),
    "left_hip": ((-120, -45, -30), (30, 45, 70)),
    "left_knee": ((0, -10, -5), (150, 10, 5)),
    "left_ankle": ((-45, -25, -25), (30, 25, 25)),
    "left_toe": ((0, 0, 0), (0, 0, 0)),
    "right_hip": ((-120, -45, -70), (30, 45, 30)),
    "right_knee": ((0, -10, -5), (150, 10, 5)),
    "right_ankle": ((-45, -25, -25), (30, 25, 25)),
    "right_toe": ((0, 0, 0), (0, 0, 0)),
}


def quaternions_to_matrices(quaternions: np.ndarray) -> np.ndarray:
    """Turn scalar-last unit quaternions into rotation matrices.

    Parameters
    ----------
    quaternions : (..., 4) float64
        Quaternions ``(x, y, z, w)`` as scipy writes them.

    Returns
    -------
    (..., 3, 3) float64
    """
    q = np.asarray(quaternions, dtype=np.float64)
    flat = q.reshape(-1, 4)
    return Rotation.from_quat(flat).as_matrix().reshape(q.shape[:-1] + (3, 3))


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy with its rest pose.

    Parameters
    ----------
    names : tuple of str
        Joint names, ``J`` of them. Parents come before children.
    parents : (J,) int64
        Parent index of each joint, ``-1`` for the root (joint 0).
    rest_positions : (J, 3) float64
        World position of each joint in the rest pose, metres. Joint frames are world-aligned
        in the rest pose.
    lower_limits, upper_limits : (J, 3) float64
        Range of motion of each local rotation as intrinsic 'XYZ' Euler angles, radians.
    """

    names: tuple[str, ...]
    parents: np.ndarray
    rest_positions: np.ndarray
    lower_limits: np.ndarray = field(default=None)  # type: ignore[assignment]
    upper_limits: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        names = tuple(self.names)
        n = len(names)
        parents = frozen_array(self.parents, np.int64)
        rest = frozen_array(self.rest_positions)
        if len(set(names)) != n or n == 0:
            raise InputError("expected at least one joint and unique joint names", argument="names")
        if parents.shape != (n,):
            raise InputError(f"expected shape ({n},), got {parents.shape}", argument="parents")
        if parents[0] != -1 or np.any(parents[1:] < 0) or np.any(parents[1:] >= np.arange(1, n)):
            raise InputError(
                "expected joint 0 to be the root (-1) and every parent to precede its child",
                argument="parents",
            )
        if rest.shape != (n, 3) or not np.all(np.isfinite(rest)):
            raise InputError(f"expected finite ({n}, 3) positions, got {rest.shape}",
                             argument="rest_positions")
        lower = np.full((n, 3), -np.pi) if self.lower_limits is None else self.lower_limits
        upper = np.full((n, 3), np.pi) if self.upper_limits is None else self.upper_limits
        lower = frozen_array(lower)
        upper = frozen_array(upper)
        if lower.shape != (n, 3) or upper.shape != (n, 3):
            raise InputError(f"expected ({n}, 3) limits", argument="lower_limits/upper_limits")
        for attr, value in (("names", names), ("parents", parents), ("rest_positions", rest),
                            ("lower_limits", lower), ("upper_limits", upper)):
            object.__setattr__(self, attr, value)

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of joint ``name``; raises :class:`InputError` naming the known joints."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InputError(f"unknown joint {name!r}; expected one of {', '.join(self.names)}",
                             argument="name") from None

    @cached_property
    def offsets(self) -> np.ndarray:
        """(J, 3) float64: rest offset of each joint from its parent (root: from origin)."""
        parent_pos = np.where(self.parents[:, None] >= 0, self.rest_positions[self.parents], 0.0)
        return self.rest_positions - parent_pos

    @cached_property
    def children(self) -> tuple[tuple[int, ...], ...]:
        """Child indices of each joint."""
        kids: list[list[int]] = [[] for _ in self.names]
        for j, p in enumerate(self.parents[1:], start=1):
            kids[p].append(j)
        return tuple(tuple(k) for k in kids)

    @cached_property
    def primary_child(self) -> np.ndarray:
        """(J,) int64: the child that gives each bone its direction, -1 for leaf joints.

        Where a joint has several children (pelvis, chest) the one continuing the chain
        upward (spine, neck) is chosen, else the farthest.
        """
        out = np.full(len(self), -1, dtype=np.int64)
        for j, kids in enumerate(self.children):
            if not kids:
                continue
            names = [self.names[k] for k in kids]
            for preferred in ("spine", "chest", "neck", "head", "head_top"):
                if preferred in names:
                    out[j] = kids[names.index(preferred)]
                    break
            else:
                lengths = [np.linalg.norm(self.offsets[k]) for k in kids]
                out[j] = kids[int(np.argmax(lengths))]
        return out

    @cached_property
    def bone_lengths(self) -> np.ndarray:
        """(J,) float64: length of each joint's bone (to its primary child), 0 for leaves."""
        child = self.primary_child
        lengths = np.zeros(len(self))
        has = child >= 0
        lengths[has] = np.linalg.norm(self.offsets[child[has]], axis=1)
        return lengths

    @cached_property
    def leg_length(self) -> float:
        """Rest height of the hip joints above the lowest joint, metres (for root scaling)."""
        legs = [j for j, n in enumerate(self.names) if n.endswith("_hip")]
        hips = self.rest_positions[legs, 1].mean() if legs else self.rest_positions[0, 1]
        return float(hips - self.rest_positions[:, 1].min())

    def forward_kinematics(
        self, rotations: np.ndarray, root_positions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """World rotations and positions of every joint.

        Parameters
        ----------
        rotations : (..., J, 4) float64
            Local joint rotations as scalar-last quaternions.
        root_positions : (..., 3) float64
            World position of the root joint, metres.

        Returns
        -------
        global_rotations : (..., J, 3, 3) float64
        positions : (..., J, 3) float64
        """
        rotations = np.asarray(rotations, dtype=np.float64)
        root_positions = np.asarray(root_positions, dtype=np.float64)
        n = len(self)
        if rotations.shape[-2:] != (n, 4):
            raise InputError(f"expected (..., {n}, 4) quaternions, got {rotations.shape}",
                             argument="rotations")
        if root_positions.shape != rotations.shape[:-2] + (3,):
            raise InputError(f"expected shape {rotations.shape[:-2] + (3,)}, got "
                             f"{root_positions.shape}", argument="root_positions")
        local = quaternions_to_matrices(rotations)
        world = np.empty_like(local)
        pos = np.empty(rotations.shape[:-2] + (n, 3))
        world[..., 0, :, :] = local[..., 0, :, :]
        pos[..., 0, :] = root_positions
        offsets = self.offsets
        for j in range(1, n):
            p = self.parents[j]
            world[..., j, :, :] = world[..., p, :, :] @ local[..., j, :, :]
            pos[..., j, :] = pos[..., p, :] + world[..., p, :, :] @ offsets[j]
        return world, pos

    def with_rest_positions(self, rest_positions: np.ndarray) -> Skeleton:
        """The same hierarchy and limits with other rest positions (another body)."""
        return Skeleton(self.names, self.parents, rest_positions, self.lower_limits,
                        self.upper_limits)

    def with_bone_scale(self, scale: np.ndarray) -> Skeleton:
        """Scale each joint's offset from its parent.

        Parameters
        ----------
        scale : (J,) float64
            Factor for each joint's offset; the root's entry scales nothing.
        """
        scale = np.asarray(scale, dtype=np.float64)
        if scale.shape != (len(self),) or np.any(scale <= 0):
            raise InputError(f"expected ({len(self)},) positive factors", argument="scale")
        offsets = self.offsets * scale[:, None]
        offsets[0] = self.rest_positions[0]
        rest = np.empty_like(offsets)
        for j in range(len(self)):
            p = self.parents[j]
            rest[j] = offsets[j] if p < 0 else rest[p] + offsets[j]
        return self.with_rest_positions(rest)

    def identity_rotations(self, frames: int | None = None) -> np.ndarray:
        """Identity local rotations, ``(J, 4)`` or ``(frames, J, 4)``."""
        shape = (len(self), 4) if frames is None else (frames, len(self), 4)
        q = np.zeros(shape)
        q[..., 3] = 1.0
        return q


def canonical_skeleton() -> Skeleton:
    """The canonical humanoid skeleton in its T-pose rest, with ranges of motion."""
    names = CANONICAL_JOINTS
    index = {n: i for i, n in enumerate(names)}
    parents = np.array([-1 if p is None else index[p] for _, p, _ in _CANONICAL])
    rest = np.array([pos for _, _, pos in _CANONICAL], dtype=np.float64)
    lower = np.radians([_RANGE_OF_MOTION[n][0] for n in names])
    upper = np.radians([_RANGE_OF_MOTION[n][1] for n in names])
    return Skeleton(names, parents, rest, lower, upper)
