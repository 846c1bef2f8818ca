"""The template body as an implicit surface.

Tapered elliptical capsules along the bones, joined by a smooth union.

Only IEEE-exact arithmetic (``+ - * / sqrt``, min, max) is used to evaluate the field, so it is
bit-identical on every machine and the meshing that follows is reproducible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sheetanim.errors import InputError
from sheetanim.skeleton import Skeleton
from sheetanim.template.body_shape import BodyShape, bone_frames, perpendicular_frames

#: Radius of the smooth-min fillet where body parts meet (armpit, crotch, neck), metres.
BLEND_RADIUS = 0.025
#: Radius of the fillet between consecutive primitives of one limb: a wide fillet there would
#: bulge into a ring around every joint.
CHAIN_BLEND_RADIUS = 0.008


@dataclass(frozen=True)
class _PrimitiveSpec:
    """One primitive placed relative to its bone.

    The segment runs from ``t0`` to ``t1`` (fractions of the bone), shifted along the bone's side
    direction by ``s0`` / ``s1`` side radii; ``cap0`` / ``cap1`` are the lengths of the rounded
    ends in mean radii. A ``round_radius`` primitive (the thumb) is circular with that many of
    the bone's starting front radius.
    """

    bone: str
    part: str
    t0: float = 0.0
    t1: float = 1.0
    cap0: float = 0.8
    cap1: float = 0.8
    s0: float = 0.0
    s1: float = 0.0
    round_radius: float = 0.0


_CENTRE_SPECS = (
    # Pelvis shifted back (seat) and chest forward, for a less cylindrical profile.
    _PrimitiveSpec("pelvis", "torso", cap0=0.72, cap1=0.3, s0=-0.1, s1=-0.05),
    _PrimitiveSpec("spine", "torso", cap0=0.3, cap1=0.3),
    _PrimitiveSpec("chest", "torso", t1=0.85, cap0=0.3, cap1=0.4, s0=0.05, s1=0.0),
    _PrimitiveSpec("neck", "head", cap0=0.5, cap1=0.5),
    # An egg-shaped head: a short segment with long caps reaching chin and crown.
    _PrimitiveSpec("head", "head", t0=0.4, t1=0.55, cap0=1.12, cap1=0.97),
)
_SIDE_SPECS = (
    _PrimitiveSpec("clavicle", "arm", cap0=0.5, cap1=0.8),
    _PrimitiveSpec("shoulder", "arm", cap0=1.0, cap1=0.8),
    _PrimitiveSpec("elbow", "arm", cap0=0.8, cap1=0.8),
    _PrimitiveSpec("wrist", "arm", t1=0.82, cap0=0.8, cap1=0.9),
    # Mitten thumb, pointing forward (+side = +z for the T-pose arms).
    _PrimitiveSpec("wrist", "thumb", t0=0.2, t1=0.48, s0=0.4, s1=1.3, cap0=1.0, cap1=1.0,
                   round_radius=0.75),
    _PrimitiveSpec("hip", "leg", cap0=0.8, cap1=0.8),
    _PrimitiveSpec("knee", "leg", cap0=0.8, cap1=0.6),
    # Foot from the heel (behind and below the ankle, resting on y = 0) to the toe.
    _PrimitiveSpec("ankle", "foot", t0=-0.11, t1=1.0, s0=-1.19, s1=0.1, cap0=0.95, cap1=0.6),
)


def primitive_specs() -> tuple[_PrimitiveSpec, ...]:
    """Placement of every primitive, left and right limbs spelled out."""
    sides = tuple(
        _PrimitiveSpec(**{**spec.__dict__, "bone": f"{side}_{spec.bone}",
                           "part": f"{side}_{spec.part}"})
        for side in ("left", "right") for spec in _SIDE_SPECS
    )
    return _CENTRE_SPECS + sides


@dataclass(frozen=True, eq=False)
class BodyPrimitives:
    """Tapered capsules with elliptical cross-sections that make up the body.

    Parameters
    ----------
    bones : (P,) int64
        Joint index of the bone each primitive belongs to.
    parts : (P,) int64
        Body part (torso, head, each arm, thumb, leg, foot) of each primitive; primitives of
        one part are joined with a tighter fillet than parts with each other.
    starts, ends : (P, 3) float64
        Segment end points, metres.
    fronts, sides : (P, 3) float64
        Unit cross-section axes, perpendicular to the segment.
    front_radii, side_radii : (P, 2) float64
        Cross-section semi-axes at the start and end of the segment, metres.
    caps : (P, 2) float64
        Length of the half-ellipsoid cap beyond the start and the end, metres.
    """

    bones: np.ndarray
    parts: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    fronts: np.ndarray
    sides: np.ndarray
    front_radii: np.ndarray
    side_radii: np.ndarray
    caps: np.ndarray

    def __len__(self) -> int:
        return len(self.bones)

    def bounds(self, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned boxes around each primitive, grown by ``margin``: (P, 3) lo and hi."""
        reach = np.max(np.concatenate([self.front_radii, self.side_radii, self.caps], axis=1),
                       axis=1)[:, None] + margin
        lo = np.minimum(self.starts, self.ends) - reach
        hi = np.maximum(self.starts, self.ends) + reach
        return lo, hi


def body_primitives(skeleton: Skeleton, shape: BodyShape) -> BodyPrimitives:
    """Place the body's primitives on a (possibly rescaled) canonical skeleton.

    Parameters
    ----------
    skeleton : Skeleton
        Canonical joint names, usually ``shape.skeleton()``.
    shape : BodyShape
        Girths (radii) of each bone.
    """
    axes, _, bone_sides = bone_frames(skeleton)
    lengths = skeleton.bone_lengths
    rest = skeleton.rest_positions
    rows = []
    for spec in primitive_specs():
        j = skeleton.index(spec.bone)
        if lengths[j] <= 0:
            raise InputError(f"bone {spec.bone!r} has no length", argument="skeleton")
        fr, sr = shape.front_radii[j].copy(), shape.side_radii[j].copy()
        if spec.round_radius:
            fr[:] = sr[:] = spec.round_radius * fr[0]
        start = rest[j] + spec.t0 * lengths[j] * axes[j] + spec.s0 * sr[0] * bone_sides[j]
        end = rest[j] + spec.t1 * lengths[j] * axes[j] + spec.s1 * sr[1] * bone_sides[j]
        caps = np.array([spec.cap0 * (fr[0] + sr[0]) / 2, spec.cap1 * (fr[1] + sr[1]) / 2])
        rows.append((j, start, end, fr, sr, caps, spec.part))
    starts = np.array([r[1] for r in rows])
    ends = np.array([r[2] for r in rows])
    seg = ends - starts
    fronts, sides = perpendicular_frames(seg / np.linalg.norm(seg, axis=1, keepdims=True))
    # Keep each primitive's front on the same side as its bone's, so girth signs agree.
    _, bone_fronts, _ = bone_frames(skeleton)
    bones = np.array([r[0] for r in rows], dtype=np.int64)
    flip = np.sum(fronts * bone_fronts[bones], axis=1) < 0
    fronts[flip] *= -1
    sides[flip] *= -1
    names = [r[6] for r in rows]
    parts = np.array([names.index(name) for name in names], dtype=np.int64)
    return BodyPrimitives(bones, parts, starts, ends, fronts, sides,
                          np.array([r[3] for r in rows]), np.array([r[4] for r in rows]),
                          np.array([r[5] for r in rows]))


def _dot3(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    # Written out rather than ``a @ v`` so no BLAS kernel (which varies by CPU) is involved.
    return a[:, 0] * v[0] + a[:, 1] * v[1] + a[:, 2] * v[2]


def primitive_distance(primitives: BodyPrimitives, index: int, points: np.ndarray) -> np.ndarray:
    """Approximate signed distance from points to one primitive (negative inside).

    Parameters
    ----------
    primitives : BodyPrimitives
    index : int
    points : (n, 3) float64

    Returns
    -------
    (n,) float64
        Metres; exact on spheres and close to the surface of elongated ones.
    """
    i = index
    start, axis = primitives.starts[i], primitives.ends[i] - primitives.starts[i]
    length = float(np.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]))
    axis = axis / length
    rel = points - start
    h = _dot3(rel, axis)
    t = np.clip(h / length, 0.0, 1.0)
    beyond = h - t * length
    cap = np.where(beyond < 0, primitives.caps[i, 0], primitives.caps[i, 1])
    fr = primitives.front_radii[i, 0] + t * (primitives.front_radii[i, 1]
                                             - primitives.front_radii[i, 0])
    sr = primitives.side_radii[i, 0] + t * (primitives.side_radii[i, 1]
                                            - primitives.side_radii[i, 0])
    uf = _dot3(rel, primitives.fronts[i]) / fr
    us = _dot3(rel, primitives.sides[i]) / sr
    ua = beyond / cap
    k0 = np.sqrt(uf * uf + us * us + ua * ua)
    vf, vs, va = uf / fr, us / sr, ua / cap
    k1 = np.sqrt(vf * vf + vs * vs + va * va)
    # Quilez's ellipsoid distance estimate k0 (k0 - 1) / k1, hand-written (no library has it);
    # on the axis itself fall back to the smallest semi-axis.
    inner = np.minimum(np.minimum(fr, sr), cap)
    safe = k1 > 1e-12
    return np.where(safe, k0 * (k0 - 1.0) / np.where(safe, k1, 1.0), -inner)


def smooth_union(a: np.ndarray, b: np.ndarray, radius: float = BLEND_RADIUS) -> np.ndarray:
    """Polynomial smooth minimum of two distance fields (a fillet of ``radius`` metres)."""
    h = np.maximum(radius - np.abs(a - b), 0.0) / radius
    return np.minimum(a, b) - h * h * (radius * 0.25)


def body_field(primitives: BodyPrimitives, points: np.ndarray, reach: float = 0.1) -> np.ndarray:
    """Signed distance estimate of the whole body (negative inside).

    Parameters
    ----------
    primitives : BodyPrimitives
    points : (n, 3) float64
    reach : float
        Each primitive is evaluated only within this many metres of its bounding box; farther
        points cannot change the field within ``reach - BLEND_RADIUS`` of the surface.

    Returns
    -------
    (n,) float64
        Metres. Far from the body (beyond ``reach``) the value is only a lower bound of ``reach``.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise InputError(f"expected (n, 3) points, got {points.shape}", argument="points")
    field = np.full(len(points), reach)
    lo, hi = primitives.bounds(reach)
    for part in np.unique(primitives.parts):
        part_field = np.full(len(points), reach)
        for i in np.flatnonzero(primitives.parts == part):
            inside = np.all((points >= lo[i]) & (points <= hi[i]), axis=1)
            idx = np.flatnonzero(inside)
            if idx.size:
                part_field[idx] = smooth_union(part_field[idx],
                                               primitive_distance(primitives, i, points[idx]),
                                               CHAIN_BLEND_RADIUS)
        field = smooth_union(field, part_field)
    return field
