"""Parametric body proportions: bone lengths and girths around the canonical skeleton.

Girths are radii of an elliptical cross-section at the start and end of each bone, measured
along two directions perpendicular to the bone (see :func:`bone_frames`): *front* lies in the
front-view image plane (x for upright bones, y for the T-pose arms, x for the feet) and *side*
is the remaining direction (z for upright bones and arms, roughly up for the feet). So a front
radius is half the limb's width in a front drawing and a side radius half its width in a side
drawing.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.skeleton import CANONICAL_JOINTS, END_JOINTS, Skeleton, canonical_skeleton

# Default girths for a 1.75 m mannequin: bone -> ((front start, front end), (side start, end)).
# Arm bones' front radius is their vertical half-thickness; the hand is a flat mitten.
_DEFAULT_GIRTHS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "pelvis": ((0.150, 0.135), (0.112, 0.098)),
    "spine": ((0.135, 0.150), (0.098, 0.110)),
    "chest": ((0.150, 0.125), (0.110, 0.088)),
    "neck": ((0.048, 0.046), (0.052, 0.050)),
    "head": ((0.078, 0.078), (0.098, 0.098)),
    "clavicle": ((0.055, 0.055), (0.060, 0.055)),
    "shoulder": ((0.050, 0.040), (0.052, 0.042)),
    "elbow": ((0.040, 0.028), (0.042, 0.030)),
    "wrist": ((0.018, 0.014), (0.042, 0.040)),
    "hip": ((0.085, 0.055), (0.090, 0.060)),
    "knee": ((0.052, 0.035), (0.058, 0.038)),
    "ankle": ((0.035, 0.042), (0.040, 0.022)),
}


def _girth_key(name: str) -> str:
    return name.removeprefix("left_").removeprefix("right_")


def bone_frames(skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-pose frame of every bone: its direction and the front and side girth directions.

    Parameters
    ----------
    skeleton : Skeleton

    Returns
    -------
    axes, fronts, sides : (J, 3) float64
        Unit bone directions (joint to primary child; +y for leaf joints), unit front
        directions and unit side directions, mutually orthogonal per bone.
    """
    child = skeleton.primary_child
    axes = np.tile([0.0, 1.0, 0.0], (len(skeleton), 1))
    has = child >= 0
    offsets = skeleton.offsets[child[has]]
    axes[has] = offsets / np.linalg.norm(offsets, axis=1, keepdims=True)
    return (axes,) + perpendicular_frames(axes)


def perpendicular_frames(axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Front and side directions, (n, 3) each, for unit axes (n, 3); see the module docstring."""
    # Bones mostly in the front-view plane get front = the in-plane perpendicular; bones
    # pointing at the viewer (feet) get front = x, as their width shows in a front view.
    in_plane = np.stack([-axes[:, 1], axes[:, 0], np.zeros(len(axes))], axis=1)
    toward = axes[:, 0:1] * axes
    toward = np.array([1.0, 0.0, 0.0]) - toward
    fronts = np.where(np.abs(axes[:, 2:3]) > 0.7, toward, in_plane)
    fronts = fronts / np.linalg.norm(fronts, axis=1, keepdims=True)
    sides = np.cross(axes, fronts)
    return fronts, sides


@dataclass(frozen=True, eq=False)
class BodyShape:
    """Bone lengths and girths of a body built on the canonical skeleton.

    Parameters
    ----------
    bone_scale : (J,) float64
        Length factor of each bone: scales every rest offset from joint ``j`` to its children
        (bone ``j`` and, at branching joints, the branches), so 1 keeps the canonical length.
    front_radii : (J, 2) float64
        Front half-width of each bone at its start and end joint, metres. Zero for end joints.
    side_radii : (J, 2) float64
        Side half-width of each bone at its start and end joint, metres. Zero for end joints.
    """

    bone_scale: np.ndarray
    front_radii: np.ndarray
    side_radii: np.ndarray

    def __post_init__(self) -> None:
        n = len(CANONICAL_JOINTS)
        scale = frozen_array(self.bone_scale)
        front = frozen_array(self.front_radii)
        side = frozen_array(self.side_radii)
        if scale.shape != (n,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise InputError(f"expected ({n},) finite positive factors, got shape {scale.shape}",
                             argument="bone_scale")
        bones = np.array([name not in END_JOINTS for name in CANONICAL_JOINTS])
        for name, value in (("front_radii", front), ("side_radii", side)):
            if value.shape != (n, 2) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise InputError(f"expected ({n}, 2) finite non-negative radii in metres, got "
                                 f"shape {value.shape}", argument=name)
            if np.any(value[bones] <= 0):
                raise InputError("expected positive radii for every bone that is not an end "
                                 "joint", argument=name)
        for name, value in (("bone_scale", scale), ("front_radii", front), ("side_radii", side)):
            object.__setattr__(self, name, value)

    @classmethod
    def default(cls) -> BodyShape:
        """The canonical 1.75 m mannequin."""
        n = len(CANONICAL_JOINTS)
        front = np.zeros((n, 2))
        side = np.zeros((n, 2))
        for j, name in enumerate(CANONICAL_JOINTS):
            if name not in END_JOINTS:
                front[j], side[j] = _DEFAULT_GIRTHS[_girth_key(name)]
        return cls(np.ones(n), front, side)

    @classmethod
    def from_parameters(cls, parameters: np.ndarray) -> BodyShape:
        """Inverse of :attr:`parameters`: ``(5 J,)`` = bone_scale, front_radii, side_radii."""
        n = len(CANONICAL_JOINTS)
        p = np.asarray(parameters, dtype=np.float64)
        if p.shape != (5 * n,):
            raise InputError(f"expected ({5 * n},) parameters, got {p.shape}",
                             argument="parameters")
        return cls(p[:n], p[n:3 * n].reshape(n, 2), p[3 * n:].reshape(n, 2))

    @cached_property
    def parameters(self) -> np.ndarray:
        """(5 J,) float64: bone_scale, front_radii and side_radii flattened (for fitting)."""
        return np.concatenate([self.bone_scale, self.front_radii.ravel(),
                               self.side_radii.ravel()])

    def scaled(self, bone: str, length: float = 1.0, front: float = 1.0,
               side: float = 1.0) -> BodyShape:
        """The shape with one bone's length and girths multiplied by the given factors."""
        j = CANONICAL_JOINTS.index(bone) if bone in CANONICAL_JOINTS else None
        if j is None:
            raise InputError(f"unknown bone {bone!r}; expected one of "
                             f"{', '.join(CANONICAL_JOINTS)}", argument="bone")
        scale, fr, sr = (self.bone_scale.copy(), self.front_radii.copy(),
                         self.side_radii.copy())
        scale[j] *= length
        fr[j] *= front
        sr[j] *= side
        return replace(self, bone_scale=scale, front_radii=fr, side_radii=sr)

    def joint_offset_scale(self, skeleton: Skeleton) -> np.ndarray:
        """(J,) float64: factor on each joint's offset from its parent (root: 1)."""
        parents = skeleton.parents
        return np.where(parents >= 0, self.bone_scale[np.maximum(parents, 0)], 1.0)

    def skeleton(self) -> Skeleton:
        """The canonical skeleton with this shape's bone lengths (root left in place)."""
        base = canonical_skeleton()
        return base.with_bone_scale(self.joint_offset_scale(base))
