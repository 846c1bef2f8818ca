"""A drawn stick figure lifted to a 3D pose (Mao et al., section 4).

Under orthographic projection each bone's depth change has a known size,
``dz = sqrt(L^2 - d^2)`` for true length ``L`` and drawn length ``d``, and an unknown sign
(the back-front ambiguity). The signs are settled layer by layer: thickness contrast
(:mod:`._stick_thickness`), then joint ranges of motion together with balance, then coherence
with the previous key pose, by a small exhaustive search over the sign patterns of the trunk
and of each limb (:mod:`._stick_search`). Bones no layer settles are reported ambiguous. The
overall pose check then swaps a bone whose thickness cue breaks a range, or clamps a joint
to its range boundary (:mod:`._stick_correction`); the pose before it is kept for a user who
refuses the correction.

Pose frame: metres, x right, y up, z toward the viewer (the drawing's camera), pelvis at 0.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass

import numpy as np

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.motion._stick_correction import PoseCorrection, correct_pose
from sheetanim.motion._stick_figure import StickFigure
from sheetanim.motion._stick_search import SearchResult, search_signs
from sheetanim.motion._stick_thickness import thickness_signs
from sheetanim.skeleton import CANONICAL_JOINTS, canonical_skeleton

#: The ambiguity clarifier's layers, in the order they apply.
LAYERS: tuple[str, ...] = ("thickness", "ranges", "coherence")
#: A bone drawn longer than its true length by more than this share is refused.
LENGTH_TOLERANCE = 0.15
_SKELETON = canonical_skeleton()


@dataclass(frozen=True, eq=False)
class LiftedPose:
    """A stick figure's 3D pose.

    Parameters
    ----------
    names : tuple of str
        The figure's joints, ``n``, canonical order.
    positions : (n, 3) float64
        Metres in the drawing's camera frame: x right, y up, z toward the viewer; pelvis at 0.
    ambiguous : tuple of str
        Bones (named by their end joint) whose depth sign no layer settled; the pose takes
        the likelier sign, and more strokes over the nearer end would settle it.
    corrections : tuple of PoseCorrection
        What the overall pose check changed, in the order applied.
    uncorrected : (n, 3) float64
        The pose before the corrections (``positions`` when there were none).
    settled_by : tuple of str
        For each joint's bone: ``'root'`` (pelvis), ``'drawing'`` (drawn at full length, no
        depth), ``'thickness'``, ``'ranges'``, ``'coherence'`` or ``'ambiguous'``.
    origin : (2,) float64
        Where the pelvis is in the drawing, pixels (x right, y down).
    pixels_per_metre : float
        The drawing's scale, given or estimated.
    frame : int
        The figure's position in its sequence.
    """

    names: tuple[str, ...]
    positions: np.ndarray
    ambiguous: tuple[str, ...]
    corrections: tuple[PoseCorrection, ...]
    uncorrected: np.ndarray
    settled_by: tuple[str, ...]
    origin: np.ndarray
    pixels_per_metre: float
    frame: int = 0

    def __post_init__(self) -> None:
        n = len(self.names)
        for attr, shape in (("positions", (n, 3)), ("uncorrected", (n, 3)), ("origin", (2,))):
            value = frozen_array(getattr(self, attr))
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise InputError(f"expected finite {shape}, got {value.shape}", argument=attr)
            object.__setattr__(self, attr, value)

    def position(self, name: str) -> np.ndarray:
        """(3,) position of joint ``name``, metres."""
        if name not in self.names:
            raise InputError(f"the pose has no joint {name}", argument="name")
        return self.positions[self.names.index(name)]

    def as_dict(self) -> dict[str, np.ndarray]:
        """``{joint: (3,) position}``."""
        return dict(zip(self.names, self.positions, strict=True))


def true_lengths(figure: StickFigure, bone_lengths: Mapping[str, float] | None) -> np.ndarray:
    """(n,) true length of the bone ending at each joint, metres (pelvis 0).

    Lengths not given are the template's (the distance between the bone's two joints in the
    rest pose), scaled by the median ratio of the given lengths to the template's.
    """
    rest = _SKELETON.rest_positions
    index = [CANONICAL_JOINTS.index(n) for n in figure.names]
    parents = figure.parents
    template = np.zeros(len(figure))
    has = parents >= 0
    template[has] = np.linalg.norm(rest[np.array(index)[has]]
                                   - rest[np.array(index)[parents[has]]], axis=1)
    given = dict(bone_lengths or {})
    for name, value in given.items():
        if name not in figure.names or name == figure.names[0]:
            raise InputError(f"frame {figure.frame}: bone length given for {name!r}, which "
                             "ends no bone of the figure", argument="bone_lengths")
        if not (isinstance(value, (int, float, np.number)) and np.isfinite(value) and value > 0):
            raise InputError(f"frame {figure.frame}: joint {name}: expected a positive bone "
                             f"length in metres, got {value!r}", argument="bone_lengths")
    ratio = np.median([given[n] / template[figure.index(n)] for n in given]) if given else 1.0
    out = template * ratio
    for name, value in given.items():
        out[figure.index(name)] = float(value)
    return out


def drawing_scale(figure: StickFigure, lengths: np.ndarray,
                  pixels_per_metre: float | None, tolerance: float = LENGTH_TOLERANCE) -> float:
    """Pixels per metre: the given one after checking no bone is overlong, else estimated.

    The estimate is the largest ratio of drawn to true length: the bone least foreshortened
    is taken to lie in the drawing's plane, so no bone is drawn longer than it is.

    Raises
    ------
    InputError
        A bone drawn longer than its true length by more than ``tolerance``, naming the frame
        and the joint it ends at.
    """
    drawn = figure.drawn_lengths
    has = lengths > 0
    if pixels_per_metre is None:
        return float(np.max(drawn[has] / lengths[has]))
    if not (np.isfinite(pixels_per_metre) and pixels_per_metre > 0):
        raise InputError(f"expected a positive scale, got {pixels_per_metre!r}",
                         argument="pixels_per_metre")
    over = drawn / pixels_per_metre - lengths * (1.0 + tolerance)
    if np.any(over[has] > 0):
        j = int(np.argmax(np.where(has, over, -np.inf)))
        raise InputError(
            f"frame {figure.frame}: joint {figure.names[j]}: its bone is drawn "
            f"{drawn[j] / pixels_per_metre:.3f} m long, longer than its true "
            f"{lengths[j]:.3f} m by over {tolerance:.0%}", argument="joints")
    return float(pixels_per_metre)


def lift_stick_figure(
    figure: StickFigure,
    *,
    bone_lengths: Mapping[str, float] | None = None,
    pixels_per_metre: float | None = None,
    previous: LiftedPose | None = None,
    layers: Collection[str] = LAYERS,
    correct: bool = True,
    tolerance: float = LENGTH_TOLERANCE,
) -> LiftedPose:
    """Lift one drawn stick figure to 3D.

    Parameters
    ----------
    figure : StickFigure
    bone_lengths : mapping of str to float, optional
        True length, metres, of the bone ending at each named joint; the others (or all) are
        the template's scaled to these (:func:`true_lengths`).
    pixels_per_metre : float, optional
        The drawing's scale; default the largest drawn-to-true length ratio.
    previous : LiftedPose, optional
        The key pose before this one, the coherence layer's reference.
    layers : collection of str
        Which of :data:`LAYERS` to use.
    correct : bool
        Run the overall pose check and apply its corrections.
    tolerance : float
        Share by which a bone may be drawn longer than its true length (then taken at it).

    Returns
    -------
    LiftedPose

    Raises
    ------
    InputError
        Unknown layers, bad lengths or scale, or an overlong bone (naming frame and joint).
    """
    unknown = set(layers) - set(LAYERS)
    if unknown:
        raise InputError(f"unknown layers {sorted(unknown)}; expected some of {LAYERS}",
                         argument="layers")
    lengths = true_lengths(figure, bone_lengths)
    scale = drawing_scale(figure, lengths, pixels_per_metre, tolerance)
    origin = figure.points[0]
    xy = (figure.points - origin) / scale
    xy[:, 1] *= -1.0  # y up
    drawn = np.minimum(figure.drawn_lengths / scale, lengths)
    depth = np.sqrt(np.maximum(lengths**2 - drawn**2, 0.0))
    fixed = thickness_signs(figure) if "thickness" in layers else np.zeros(len(figure), np.int8)
    reference = _reference(figure, previous) if "coherence" in layers else None
    found = search_signs(figure, xy, depth, fixed, reference,
                         use_ranges="ranges" in layers)
    positions = found.positions
    corrections: tuple[PoseCorrection, ...] = ()
    if correct:
        positions, corrections = correct_pose(figure, positions, found.signs, fixed)
    return LiftedPose(figure.names, positions, _ambiguous(figure, found), corrections,
                      found.positions, found.settled_by, origin, scale, figure.frame)


def lift_stick_figures(figures: Collection[StickFigure], **options) -> tuple[LiftedPose, ...]:
    """Lift figures in time order, each with the one before as its coherence reference.

    ``options`` are :func:`lift_stick_figure`'s (``previous`` excepted).
    """
    if "previous" in options:
        raise InputError("the previous pose of each figure is the one lifted before it",
                         argument="previous")
    out: list[LiftedPose] = []
    for figure in figures:
        out.append(lift_stick_figure(figure, previous=out[-1] if out else None, **options))
    return tuple(out)


def _reference(figure: StickFigure, previous: LiftedPose | None) -> np.ndarray | None:
    """(n, 3) previous positions of the figure's joints (NaN where it lacks them), or None."""
    if previous is None:
        return None
    if not isinstance(previous, LiftedPose):
        raise InputError(f"expected a LiftedPose, got {type(previous).__name__}",
                         argument="previous")
    out = np.full((len(figure), 3), np.nan)
    for i, name in enumerate(figure.names):
        if name in previous.names:
            out[i] = previous.position(name)
    return out


def _ambiguous(figure: StickFigure, found: SearchResult) -> tuple[str, ...]:
    return tuple(n for n, how in zip(figure.names, found.settled_by, strict=True)
                 if how == "ambiguous")
