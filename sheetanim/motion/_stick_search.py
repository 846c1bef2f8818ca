"""The ranges-of-motion and coherence layers: a small exhaustive search over depth signs.

The trunk's foreshortened bones (chest, neck, head, shoulders, hips) and each limb's (upper
bone, lower bone, hand or foot) take every sign pattern; a limb's joint ranges depend only on
its own pattern and the trunk's, so each trunk pattern is scored with the best pattern of each
limb: ``2^trunk x 2^limb`` candidate poses, posed and checked at once. Scores add the radians
by which joints leave their ranges, the balance (the centre of the joints over the feet, in
depth) and the angle of each bone from the previous key pose. A bone is settled by the first
layer whose best pose with the bone flipped scores worse by :data:`MARGIN`; else ambiguous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sheetanim.motion._stick_figure import StickFigure
from sheetanim.motion._stick_ranges import (
    effective_limits,
    local_angles,
    quick_world_rotations,
    range_excess,
)
from sheetanim.skeleton import canonical_skeleton

_SKELETON = canonical_skeleton()
_LIMBS = (("left_elbow", "left_wrist", "left_hand"), ("right_elbow", "right_wrist", "right_hand"),
          ("left_knee", "left_ankle", "left_toe"), ("right_knee", "right_ankle", "right_toe"))
#: Bones whose depth change is below this, metres, are taken as drawn in the picture plane.
MIN_DEPTH = 0.01
#: Score difference (radians of range, or its equivalent) that settles a sign.
MARGIN = 0.02
#: Score per metre of the joints' centre off the feet, in depth.
BALANCE_WEIGHT = 0.5
#: Score per radian of a bone's turn from the previous key pose.
COHERENCE_WEIGHT = 0.05
_MAX_TRUNK, _MAX_LIMB = 7, 3


@dataclass(frozen=True, eq=False)
class SearchResult:
    """The chosen signs and pose.

    Parameters
    ----------
    signs : (n,) int8
        +1 where the bone ending at each joint comes toward the viewer, -1 away (pelvis +1).
    positions : (n, 3) float64
        The pose, metres, pelvis at 0.
    settled_by : tuple of str
        Per joint, as :attr:`LiftedPose.settled_by`.
    """

    signs: np.ndarray
    positions: np.ndarray
    settled_by: tuple[str, ...]


def _free_bones(figure: StickFigure, depth: np.ndarray, fixed: np.ndarray
                ) -> tuple[list[int], list[list[int]]]:
    """Indices of the trunk's and each limb's bones to search, deepest first, capped."""
    free = [j for j in range(1, len(figure)) if depth[j] > MIN_DEPTH and fixed[j] == 0]
    limbs = [[j for j in free if figure.names[j] in limb] for limb in _LIMBS]
    in_limb = {j for limb in limbs for j in limb}
    trunk = [j for j in free if j not in in_limb]

    def deepest(items: list[int], cap: int) -> list[int]:
        return sorted(sorted(items, key=lambda j: -depth[j])[:cap])

    return deepest(trunk, _MAX_TRUNK), [deepest(limb, _MAX_LIMB) for limb in limbs]


def _patterns(count: int) -> np.ndarray:
    """(2^count, count) int8 signs, row 0 all +1."""
    bits = (np.arange(2**count)[:, None] >> np.arange(count)[None]) & 1
    return (1 - 2 * bits).astype(np.int8)


def _joint_groups(figure: StickFigure) -> np.ndarray:
    """(J,) group of each canonical joint's range: 0 trunk, 1 + limb index."""
    groups = np.zeros(len(_SKELETON), np.int64)
    for k, limb in enumerate(_LIMBS):
        for name in limb:
            parent = _SKELETON.parents[_SKELETON.index(name)]
            groups[parent] = k + 1  # the joint whose rotation turns this bone
            groups[_SKELETON.index(name)] = k + 1
    return groups


def _candidate_z(figure: StickFigure, depth: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """(F, n) joint depths of the sign patterns (F, n)."""
    z = np.zeros(signs.shape)
    for j in range(1, len(figure)):
        z[:, j] = z[:, figure.parents[j]] + signs[:, j] * depth[j]
    return z


def _coherence(figure: StickFigure, xy: np.ndarray, z: np.ndarray,
               reference: np.ndarray | None) -> np.ndarray:
    """(F, n) angle of each candidate bone from the previous pose's, radians (0 unknown)."""
    out = np.zeros(z.shape)
    if reference is None:
        return out
    parents = figure.parents
    for j in range(1, len(figure)):
        before = reference[j] - reference[parents[j]]
        if not np.all(np.isfinite(before)) or np.linalg.norm(before) < 1e-9:
            continue
        bone = np.empty((len(z), 3))
        bone[:, :2] = xy[j] - xy[parents[j]]
        bone[:, 2] = z[:, j] - z[:, parents[j]]
        cos = bone @ before / np.maximum(np.linalg.norm(bone, axis=1) * np.linalg.norm(before),
                                         1e-12)
        out[:, j] = np.arccos(np.clip(cos, -1.0, 1.0))
    return out


def _balance(figure: StickFigure, z: np.ndarray) -> np.ndarray:
    """(F,) metres in depth between the joints' mean and the ankles' mean."""
    feet = [figure.index("left_ankle"), figure.index("right_ankle")]
    return np.abs(z.mean(axis=1) - z[:, feet].mean(axis=1))


def search_signs(figure: StickFigure, xy: np.ndarray, depth: np.ndarray, fixed: np.ndarray,
                 reference: np.ndarray | None, *, use_ranges: bool = True) -> SearchResult:
    """The best sign pattern by ranges of motion, balance and coherence.

    Parameters
    ----------
    figure : StickFigure
    xy : (n, 2) float64
        Joint positions in the picture plane, metres, y up, pelvis at 0.
    depth : (n,) float64
        Size of each bone's depth change, metres.
    fixed : (n,) int8
        Signs the thickness layer settled (0 where it did not).
    reference : (n, 3) float64 or None
        The previous key pose (NaN for joints it lacks), for coherence.
    use_ranges : bool
        Score ranges of motion and balance (else coherence alone decides).

    Returns
    -------
    SearchResult
    """
    trunk, limbs = _free_bones(figure, depth, fixed)
    trunk_rows = _patterns(len(trunk))
    limb_rows = [_patterns(len(limb)) for limb in limbs]
    width = max(len(rows) for rows in limb_rows)
    n, t_count = len(figure), len(trunk_rows)
    signs = np.where(fixed != 0, fixed, 1).astype(np.int8)
    signs = np.broadcast_to(signs, (t_count, width, n)).copy()
    signs[:, :, trunk] = trunk_rows[:, None, :]
    for limb, rows in zip(limbs, limb_rows, strict=True):
        signs[:, :, limb] = rows[np.arange(width) % len(rows)][None]
    signs = signs.reshape(-1, n)
    z = _candidate_z(figure, depth, signs)
    turn = COHERENCE_WEIGHT * _coherence(figure, xy, z, reference)
    rom = _range_scores(figure, xy, z) if use_ranges else np.zeros((len(z), 5))
    groups = _bone_groups(figure)
    coherence = np.stack([turn[:, groups == g].sum(axis=1) for g in range(5)], axis=1)
    rom = rom.reshape(t_count, width, 5)
    coherence = coherence.reshape(t_count, width, 5)
    sizes = [len(r) for r in limb_rows]
    z_grid = z.reshape(t_count, width, n)
    best = _choose(rom + coherence, z_grid, figure, use_ranges, sizes)
    plain = _choose(rom, z_grid, figure, use_ranges, sizes, best.trunk)
    chosen = signs.reshape(t_count, width, n)[best.trunk, 0].copy()
    for limb, k in zip(limbs, best.limbs, strict=True):
        chosen[limb] = signs.reshape(t_count, width, n)[best.trunk, k, limb]
    settled = _settled(figure, depth, fixed, trunk, limbs, trunk_rows, limb_rows, chosen,
                       best, plain)
    positions = np.column_stack([xy, _candidate_z(figure, depth, chosen[None])[0]])
    return SearchResult(chosen, positions, settled)


def _bone_groups(figure: StickFigure) -> np.ndarray:
    """(n,) group of each of the figure's bones: 0 trunk, 1 + limb index."""
    return np.array([next((k + 1 for k, limb in enumerate(_LIMBS) if name in limb), 0)
                     for name in figure.names])


def _range_scores(figure: StickFigure, xy: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(F, 5) radians out of range, trunk joints then each limb's."""
    points = {name: np.column_stack([np.broadcast_to(xy[i], (len(z), 2)), z[:, i]])
              for i, name in enumerate(figure.names)}
    world = quick_world_rotations(_SKELETON, points)
    lower, upper = effective_limits(_SKELETON, figure.names)
    excess = range_excess(local_angles(_SKELETON, world), lower, upper)
    groups = _joint_groups(figure)
    return np.stack([excess[:, groups == g].sum(axis=1) for g in range(5)], axis=1)


@dataclass(frozen=True)
class _Choice:
    trunk: int
    limbs: tuple[int, ...]
    totals: np.ndarray  # (T,) best score of each trunk pattern
    limb_scores: np.ndarray  # (W, 4) scores of each limb's patterns under the chosen trunk


def _choose(scores: np.ndarray, z: np.ndarray, figure: StickFigure, use_ranges: bool,
            sizes: list[int], trunk: int | None = None) -> _Choice:
    """Best trunk pattern (or ``trunk``) with each limb's best pattern under it."""
    t_count = scores.shape[0]
    limb = scores[:, :, 1:].copy()
    for k, size in enumerate(sizes):
        limb[:, size:, k] = np.inf
    pick = np.argmin(limb, axis=1)  # (T, 4)
    totals = scores[:, 0, 0] + np.take_along_axis(limb, pick[:, None], axis=1)[:, 0].sum(axis=1)
    if use_ranges:
        posed = z[:, 0].copy()
        for k, name_group in enumerate(_LIMBS):
            cols = [figure.index(n) for n in name_group if n in figure.names]
            posed[:, cols] = z[np.arange(t_count), pick[:, k]][:, cols]
        totals = totals + BALANCE_WEIGHT * _balance(figure, posed)
    trunk = int(np.argmin(totals)) if trunk is None else trunk
    return _Choice(trunk, tuple(int(k) for k in pick[trunk]), totals, limb[trunk])


def _settled(figure: StickFigure, depth: np.ndarray, fixed: np.ndarray, trunk: list[int],
             limbs: list[list[int]], trunk_rows: np.ndarray, limb_rows: list[np.ndarray],
             chosen: np.ndarray, best: _Choice, plain: _Choice) -> tuple[str, ...]:
    """Which layer settled each bone's sign."""
    out = ["root"] + ["drawing" if depth[j] <= MIN_DEPTH else "ambiguous"
                      for j in range(1, len(figure))]
    for j in range(1, len(figure)):
        if fixed[j] != 0 and depth[j] > MIN_DEPTH:
            out[j] = "thickness"

    def gap(scores: np.ndarray, rows: np.ndarray, column: int, sign: int) -> float:
        same = scores[rows[:, column] == sign]
        other = scores[rows[:, column] != sign]
        return float(np.min(other, initial=np.inf) - np.min(same, initial=np.inf))

    for c, j in enumerate(trunk):
        out[j] = _layer(gap(plain.totals, trunk_rows, c, chosen[j]),
                        gap(best.totals, trunk_rows, c, chosen[j]))
    for k, (limb, rows) in enumerate(zip(limbs, limb_rows, strict=True)):
        for c, j in enumerate(limb):
            out[j] = _layer(gap(plain.limb_scores[:len(rows), k], rows, c, chosen[j]),
                            gap(best.limb_scores[:len(rows), k], rows, c, chosen[j]))
    return tuple(out)


def _layer(ranges_gap: float, coherence_gap: float) -> str:
    if ranges_gap > MARGIN:
        return "ranges"
    return "coherence" if coherence_gap > MARGIN else "ambiguous"
