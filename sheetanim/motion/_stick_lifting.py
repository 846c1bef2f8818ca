"""A drawn stick figure lifted to a 3D pose (Mao et al., section 4).

Under orthographic projection each bone's depth change has a known size,
``dz = sqrt(L^2 - d^2)`` for true length ``L`` and drawn length ``d``, and an unknown sign
(the back-front ambiguity). The signs are settled layer by layer: thickness contrast
(:mod:`._stick_thickness`), then joint ranges of motion (with weak posture priors breaking
their ties), then coherence with the previous key pose, by a small exhaustive search over the
sign patterns of the trunk and of each limb (:mod:`._stick_search`); a whole sequence of keys
is chained by Viterbi over each key's best candidates, so a key agrees with the keys before
and after it. Bones no layer settles are reported ambiguous. The
overall pose check then swaps a bone whose thickness cue breaks a range, or clamps a joint
to its range boundary (:mod:`._stick_correction`); the pose before it is kept for a user who
refuses the correction.

Pose frame: metres, x right, y up, z toward the viewer (the drawing's camera), pelvis at 0.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.motion._stick_correction import PoseCorrection, correct_pose
from sheetanim.motion._stick_figure import StickFigure
from sheetanim.motion._stick_search import (
    COHERENCE_WEIGHT,
    SearchResult,
    choose_signs,
    score_patterns,
    top_poses,
)
from sheetanim.motion._stick_thickness import thickness_signs
from sheetanim.skeleton import CANONICAL_JOINTS, canonical_skeleton

#: The ambiguity clarifier's layers, in the order they apply.
LAYERS: tuple[str, ...] = ("thickness", "ranges", "coherence")
#: A bone drawn longer than its true length by more than this share is refused.
LENGTH_TOLERANCE = 0.15
#: Candidate poses per key that the sequence's coherence chooses among.
SEQUENCE_CANDIDATES = 64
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
            raise InputError(f"frame {figure.frame}: joint {name}: a bone length is given but "
                             "the figure draws no bone ending there", argument="bone_lengths")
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
    drawn = _Drawn.of(figure, bone_lengths, pixels_per_metre, layers, tolerance)
    patterns = score_patterns(figure, drawn.xy, drawn.depth, drawn.fixed,
                              use_ranges="ranges" in layers)
    reference = _reference(figure, previous) if "coherence" in layers else None
    return _finish(figure, drawn, choose_signs(figure, patterns, reference), correct)


@dataclass(frozen=True, eq=False)
class _Drawn:
    """A figure's scale, picture-plane points (n, 2) m, bone depths (n,) m, thickness signs."""

    scale: float
    xy: np.ndarray
    depth: np.ndarray
    fixed: np.ndarray

    @classmethod
    def of(cls, figure: StickFigure, bone_lengths: Mapping[str, float] | None,
           pixels_per_metre: float | None, layers: Collection[str], tolerance: float) -> _Drawn:
        unknown = set(layers) - set(LAYERS)
        if unknown:
            raise InputError(f"unknown layers {sorted(unknown)}; expected some of {LAYERS}",
                             argument="layers")
        if not isinstance(figure, StickFigure):
            raise InputError(f"expected a StickFigure, got {type(figure).__name__}",
                             argument="figure")
        lengths = true_lengths(figure, bone_lengths)
        scale = drawing_scale(figure, lengths, pixels_per_metre, tolerance)
        xy = (figure.points - figure.points[0]) / scale
        xy[:, 1] *= -1.0  # y up
        drawn = np.minimum(figure.drawn_lengths / scale, lengths)
        depth = np.sqrt(np.maximum(lengths**2 - drawn**2, 0.0))
        fixed = (thickness_signs(figure) if "thickness" in layers
                 else np.zeros(len(figure), np.int8))
        return cls(scale, xy, depth, fixed)


def _finish(figure: StickFigure, drawn: _Drawn, found: SearchResult, correct: bool
            ) -> LiftedPose:
    positions = found.positions
    corrections: tuple[PoseCorrection, ...] = ()
    if correct:
        positions, corrections = correct_pose(figure, positions, found.signs, drawn.fixed)
    ambiguous = tuple(n for n, how in zip(figure.names, found.settled_by, strict=True)
                      if how == "ambiguous")
    return LiftedPose(figure.names, positions, ambiguous, corrections, found.positions,
                      found.settled_by, figure.points[0], drawn.scale, figure.frame)


def lift_stick_figures(
    figures: Sequence[StickFigure],
    *,
    bone_lengths: Mapping[str, float] | Sequence[Mapping[str, float]] | None = None,
    pixels_per_metre: float | None = None,
    layers: Collection[str] = LAYERS,
    correct: bool = True,
    tolerance: float = LENGTH_TOLERANCE,
) -> tuple[LiftedPose, ...]:
    """Lift key figures in time order, coherent over the whole sequence.

    With the coherence layer, each figure's best poses by thickness and ranges
    (:data:`SEQUENCE_CANDIDATES` of them) are chained by dynamic programming (Viterbi) so the
    sum of range scores and of bone turns between consecutive keys is least: a key drawn
    ambiguously takes the reading its neighbours, before and after, agree with. Options are
    :func:`lift_stick_figure`'s; ``bone_lengths`` may also be one mapping per figure.
    """
    figures = tuple(figures)
    if bone_lengths is None or isinstance(bone_lengths, Mapping):
        lengths = [bone_lengths] * len(figures)
    else:
        lengths = list(bone_lengths)
        if len(lengths) != len(figures):
            raise InputError(f"expected one bone-length mapping or {len(figures)}, got "
                             f"{len(lengths)}", argument="bone_lengths")
    drawn = [_Drawn.of(f, b, pixels_per_metre, layers, tolerance)
             for f, b in zip(figures, lengths, strict=True)]
    patterns = [score_patterns(f, d.xy, d.depth, d.fixed, use_ranges="ranges" in layers)
                for f, d in zip(figures, drawn, strict=True)]
    if "coherence" not in layers or len(figures) < 2:
        return tuple(_finish(f, d, choose_signs(f, p, None), correct)
                     for f, d, p in zip(figures, drawn, patterns, strict=True))
    chosen = _chain(figures, patterns)
    out = []
    for i, (f, d, p) in enumerate(zip(figures, drawn, patterns, strict=True)):
        # Each key against its chained neighbours: what they settle is 'coherence', what
        # neither ranges nor they settle stays ambiguous.
        neighbours = np.stack([_reference(f, chosen[k], figures[k])
                               for k in (i - 1, i + 1) if 0 <= k < len(figures)])
        out.append(_finish(f, d, choose_signs(f, p, neighbours), correct))
    return tuple(out)


def _chain(figures: tuple[StickFigure, ...], patterns: list) -> list[np.ndarray]:
    """The sequence of candidate poses with the least range score plus bone turns."""
    candidates = [top_poses(f, p, SEQUENCE_CANDIDATES)
                  for f, p in zip(figures, patterns, strict=True)]
    cost = candidates[0][1].copy()
    back = []
    for (before, _), (after, score), f_before, f_after in zip(
            candidates[:-1], candidates[1:], figures[:-1], figures[1:], strict=True):
        total = cost[:, None] + COHERENCE_WEIGHT * _turns(f_before, before, f_after, after)
        back.append(np.argmin(total, axis=0))
        cost = total.min(axis=0) + score
    pick = [int(np.argmin(cost))]
    for step in reversed(back):
        pick.append(int(step[pick[-1]]))
    pick.reverse()
    return [candidates[i][0][k] for i, k in enumerate(pick)]


def _turns(figure_a: StickFigure, poses_a: np.ndarray, figure_b: StickFigure,
           poses_b: np.ndarray) -> np.ndarray:
    """(A, B) summed angles, radians, between the shared bones of two sets of poses."""
    shared = [n for n in figure_b.names[1:] if n in figure_a.names]

    def bones(figure: StickFigure, poses: np.ndarray) -> np.ndarray:
        index = np.array([figure.index(n) for n in shared])
        vectors = poses[:, index] - poses[:, figure.parents[index]]
        return vectors / np.maximum(np.linalg.norm(vectors, axis=-1, keepdims=True), 1e-12)

    cos = np.einsum("abk,cbk->acb", bones(figure_a, poses_a), bones(figure_b, poses_b))
    return np.arccos(np.clip(cos, -1.0, 1.0)).sum(axis=-1)


def _reference(figure: StickFigure, previous: LiftedPose | np.ndarray | None,
               drawn: StickFigure | None = None) -> np.ndarray | None:
    """(n, 3) a reference pose's positions of the figure's joints (NaN where it lacks them).

    ``previous`` is a lifted pose, or positions (m, 3) of the joints of ``drawn``.
    """
    if previous is None:
        return None
    if isinstance(previous, LiftedPose):
        names, positions = previous.names, previous.positions
    elif drawn is not None:
        names, positions = drawn.names, previous
    else:
        raise InputError(f"expected a LiftedPose, got {type(previous).__name__}",
                         argument="previous")
    out = np.full((len(figure), 3), np.nan)
    for i, name in enumerate(figure.names):
        if name in names:
            out[i] = positions[names.index(name)]
    return out
