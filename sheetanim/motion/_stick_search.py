"""The ranges-of-motion and coherence layers: a small exhaustive search over depth signs.

The trunk's foreshortened bones (chest, neck, head, shoulders, hips) and each limb's (upper
bone, lower bone, hand or foot) take every sign pattern; a limb's joint ranges depend only on
its own pattern and the trunk's, so each trunk pattern is scored with the best pattern of each
limb: ``2^trunk x 2^limb`` candidate poses (the hip line moving as one piece), posed and
checked at once. Scores add the radians by which joints leave their ranges, weak priors that
break the ranges' ties (the joints' local angles against their spread over the bundled default
motions; the trunk's lean against an upright posture's, neck forward and chest slightly back;
the shoulders' spacing against the template's) and the angle of each bone from the previous
key pose. A bone is settled by the first layer whose best pose with the bone flipped scores
worse by :data:`MARGIN`; else ambiguous.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sheetanim.motion._stick_figure import StickFigure
from sheetanim.motion._stick_ranges import (
    effective_limits,
    local_angles,
    outside_range,
    quick_world_rotations,
    within_range,
)
from sheetanim.skeleton import canonical_skeleton

_SKELETON = canonical_skeleton()
_LIMBS = (("left_elbow", "left_wrist", "left_hand"), ("right_elbow", "right_wrist", "right_hand"),
          ("left_knee", "left_ankle", "left_toe"), ("right_knee", "right_ankle", "right_toe"))
#: Bones whose depth change is below this, metres, are taken as drawn in the picture plane.
MIN_DEPTH = 0.01
#: Score difference (radians of range, or its equivalent) that settles a sign.
MARGIN = 0.02
#: Score per radian of a bone's turn from the previous key pose.
COHERENCE_WEIGHT = 0.5
_MAX_TRUNK, _MAX_LIMB = 7, 3
#: Score per squared spread of a joint's local angles from the bundled motions' mean.
PRIOR_WEIGHT = 0.02
_PRIORS: dict = {}
#: Score per squared spread of the trunk's lean from an upright posture's.
POSTURE_WEIGHT = 0.03
#: Score per squared share the shoulders' spacing is off the template's (near rigid).
WIDTH_WEIGHT = 5.0
_LEANS = (("chest", "pelvis", "left_hip", "right_hip", -5.0),
          ("neck", "chest", "left_shoulder", "right_shoulder", 15.0),
          ("head", "neck", "left_shoulder", "right_shoulder", 5.0))
_LEAN_SPREAD = np.radians(10.0)


def _prior(names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(J, 3) mean and spread of local angles over the bundled default motions."""
    if names not in _PRIORS:
        from sheetanim.motion._default_motions import DEFAULT_MOTIONS

        index = [_SKELETON.index(n) for n in names]
        lower, upper = effective_limits(_SKELETON, names)
        angles = []
        for make in DEFAULT_MOTIONS.values():
            positions = make(fps=10.0).positions[:, index]
            positions = positions - positions[:, :1]
            points = {n: positions[:, i] for i, n in enumerate(names)}
            world = quick_world_rotations(_SKELETON, points)
            angles.append(within_range(local_angles(_SKELETON, world), lower, upper))
        angles = np.concatenate(angles)
        spread = np.maximum(angles.std(axis=0), np.radians(15))
        spread[0] = np.inf  # the pelvis faces anywhere
        _PRIORS[names] = (angles.mean(axis=0), spread)
    return _PRIORS[names]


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


@functools.cache
def _joint_groups() -> np.ndarray:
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
    """(F, n) angle of each candidate bone from the reference poses', radians, summed.

    ``reference`` is one pose (n, 3) or several (m, n, 3), NaN for joints they lack.
    """
    out = np.zeros(z.shape)
    if reference is None:
        return out
    parents = figure.parents
    bones = np.empty(z.shape + (3,))
    bones[..., :2] = xy - xy[np.maximum(parents, 0)]
    bones[..., 2] = z - z[:, np.maximum(parents, 0)]
    bones /= np.maximum(np.linalg.norm(bones, axis=-1, keepdims=True), 1e-12)
    for pose in np.reshape(reference, (-1, len(figure), 3)):
        before = pose - pose[np.maximum(parents, 0)]
        length = np.linalg.norm(before, axis=-1)
        usable = np.isfinite(length) & (length > 1e-9) & (parents >= 0)
        before = np.where(usable[:, None], before, 0.0) / np.where(usable, length, 1.0)[:, None]
        cos = np.einsum("fnk,nk->fn", bones, before)
        out += np.where(usable, np.arccos(np.clip(cos, -1.0, 1.0)), 0.0)
    return out


@dataclass(frozen=True, eq=False)
class Patterns:
    """Every sign pattern of one figure, posed and scored by ranges of motion.

    Parameters
    ----------
    xy : (n, 2) float64
    trunk : list of int
        The trunk's searched bones; ``limbs`` each limb's.
    limbs : list of list of int
    trunk_rows : (T, t) int8
        Sign patterns of the trunk's searched bones; ``limb_rows`` each limb's.
    limb_rows : list of (L, l) int8
    signs : (T, W, n) int8
        Candidate ``(trunk pattern, limb pattern column)``: each limb takes its pattern
        ``column % L``.
    z : (T, W, n) float64
        Joint depths of each candidate.
    rom : (T, W, 5) float64
        Range-of-motion score of the trunk and of each limb of each candidate.
    fixed : (n,) int8
    depth : (n,) float64
    """

    xy: np.ndarray
    trunk: list[int]
    limbs: list[list[int]]
    trunk_rows: np.ndarray
    limb_rows: list[np.ndarray]
    signs: np.ndarray
    z: np.ndarray
    rom: np.ndarray
    fixed: np.ndarray
    depth: np.ndarray


def score_patterns(figure: StickFigure, xy: np.ndarray, depth: np.ndarray, fixed: np.ndarray,
                   *, use_ranges: bool = True) -> Patterns:
    """Pose and score every sign pattern of ``figure``.

    Parameters
    ----------
    figure : StickFigure
    xy : (n, 2) float64
        Joint positions in the picture plane, metres, y up, pelvis at 0.
    depth : (n,) float64
        Size of each bone's depth change, metres.
    fixed : (n,) int8
        Signs the thickness layer settled (0 where it did not).
    use_ranges : bool
        Score ranges of motion (else every pattern scores 0).
    """
    trunk, limbs = _free_bones(figure, depth, fixed)
    trunk_rows = _patterns(len(trunk))
    hips = [c for c, j in enumerate(trunk) if figure.names[j] in ("left_hip", "right_hip")]
    if len(hips) == 2:
        # The hip line is rigid about the pelvis: its two ends move in depth opposite ways
        # (in 98% of the shared capture's keys where both move over 1 cm).
        trunk_rows = trunk_rows[trunk_rows[:, hips[0]] != trunk_rows[:, hips[1]]]
    limb_rows = [_patterns(len(limb)) for limb in limbs]
    width = max(len(rows) for rows in limb_rows)
    n, t_count = len(figure), len(trunk_rows)
    signs = np.where(fixed != 0, fixed, 1).astype(np.int8)
    signs = np.broadcast_to(signs, (t_count, width, n)).copy()
    signs[:, :, trunk] = trunk_rows[:, None, :]
    for limb, rows in zip(limbs, limb_rows, strict=True):
        signs[:, :, limb] = rows[np.arange(width) % len(rows)][None]
    z = _candidate_z(figure, depth, signs.reshape(-1, n))
    rom = _range_scores(figure, xy, z) if use_ranges else np.zeros((len(z), 5))
    return Patterns(xy, trunk, limbs, trunk_rows, limb_rows, signs,
                    z.reshape(t_count, width, n), rom.reshape(t_count, width, 5), fixed, depth)


def search_signs(figure: StickFigure, xy: np.ndarray, depth: np.ndarray, fixed: np.ndarray,
                 reference: np.ndarray | None, *, use_ranges: bool = True) -> SearchResult:
    """The best sign pattern by ranges of motion and coherence with ``reference``.

    ``reference`` (n, 3) is the previous key pose (NaN for joints it lacks) or None; the
    other parameters are :func:`score_patterns`'s.
    """
    patterns = score_patterns(figure, xy, depth, fixed, use_ranges=use_ranges)
    return choose_signs(figure, patterns, reference)


def choose_signs(figure: StickFigure, patterns: Patterns, reference: np.ndarray | None,
                 weight: float = COHERENCE_WEIGHT) -> SearchResult:
    """The best of scored ``patterns`` with coherence to ``reference`` at ``weight``."""
    t_count, width, n = patterns.signs.shape
    z = patterns.z.reshape(-1, n)
    turn = weight * _coherence(figure, patterns.xy, z, reference)
    groups = _bone_groups(figure.names)
    coherence = np.stack([turn[:, groups == g].sum(axis=1) for g in range(5)], axis=1)
    coherence = coherence.reshape(t_count, width, 5)
    sizes = [len(r) for r in patterns.limb_rows]
    best = _choose(patterns.rom + coherence, sizes)
    plain = _choose(patterns.rom, sizes, best.trunk)
    chosen = patterns.signs[best.trunk, 0].copy()
    for limb, k in zip(patterns.limbs, best.limbs, strict=True):
        chosen[limb] = patterns.signs[best.trunk, k, limb]
    settled = _settled(figure, patterns, chosen, best, plain)
    positions = np.column_stack([patterns.xy,
                                 _candidate_z(figure, patterns.depth, chosen[None])[0]])
    return SearchResult(chosen, positions, settled)


def top_poses(figure: StickFigure, patterns: Patterns, count: int
              ) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` best-scoring poses (count, n, 3) by ranges alone, and their scores.

    The best trunk patterns each combine the two best patterns of every limb.
    """
    sizes = [len(r) for r in patterns.limb_rows]
    limb = _limb_scores(patterns.rom, sizes)
    totals = patterns.rom[:, 0, 0] + limb.min(axis=1).sum(axis=1)
    trunks = np.argsort(totals)[:max(1, count // 4)]  # (M,)
    options = np.argsort(limb[trunks], axis=1)[:, :2]  # (M, 2, 4) best two columns per limb
    if options.shape[1] == 1:
        options = np.repeat(options, 2, axis=1)
    choice = _patterns(4) < 0  # (16, 4): second best where True
    columns = np.where(choice[None], options[:, 1][:, None], options[:, 0][:, None])  # M,16,4
    z = np.repeat(patterns.z[trunks, 0][:, None], 16, axis=1)  # (M, 16, n)
    scores = np.repeat(patterns.rom[trunks, 0, 0][:, None], 16, axis=1)
    rows = trunks[:, None]
    for k, bones in enumerate(_limb_columns(figure)):
        scores = scores + limb[rows, columns[..., k], k]
        z[..., bones] = patterns.z[rows, columns[..., k]][..., bones]
    z, scores = z.reshape(-1, z.shape[-1]), scores.reshape(-1)
    order = np.argsort(scores, kind="stable")[:count]
    z = z[order]
    xy = np.broadcast_to(patterns.xy, (len(z),) + patterns.xy.shape)
    return np.concatenate([xy, z[..., None]], axis=-1), scores[order]


def _limb_columns(figure: StickFigure) -> list[list[int]]:
    """Each limb's joints in the figure (all its bones, searched or not)."""
    return [[figure.index(n) for n in limb if n in figure.names] for limb in _LIMBS]


@functools.lru_cache(maxsize=64)
def _bone_groups(names: tuple[str, ...]) -> np.ndarray:
    """(n,) group of each of the figure's bones: 0 trunk, 1 + limb index."""
    return np.array([next((k + 1 for k, limb in enumerate(_LIMBS) if name in limb), 0)
                     for name in names])


def _range_scores(figure: StickFigure, xy: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(F, 5) radians out of range, trunk joints then each limb's."""
    stacked = np.empty(z.shape + (3,))
    stacked[..., :2] = xy
    stacked[..., 2] = z
    points = {name: stacked[:, i] for i, name in enumerate(figure.names)}
    world = quick_world_rotations(_SKELETON, points)
    lower, upper = effective_limits(_SKELETON, figure.names)
    angles = within_range(local_angles(_SKELETON, world), lower, upper)
    mean, spread = _prior(figure.names)
    excess = outside_range(angles, lower, upper) + PRIOR_WEIGHT * np.sum(
        ((angles - mean) / spread) ** 2, axis=-1)
    groups = _joint_groups()
    scores = np.stack([excess[:, groups == g].sum(axis=1) for g in range(5)], axis=1)
    scores[:, 0] += POSTURE_WEIGHT * _posture(points) + WIDTH_WEIGHT * _shoulder_width(points)
    return scores


def _shoulder_width(at: dict[str, np.ndarray]) -> np.ndarray:
    """(F,) squared share by which the shoulders' spacing differs from the template's.

    The spacing is scaled by the drawn chest-to-shoulder bones' lengths against the
    template's: the upper trunk is near rigid, its clavicles move little.
    """
    rest = _SKELETON.rest_positions
    left, right, chest = (rest[_SKELETON.index(n)] for n in
                          ("left_shoulder", "right_shoulder", "chest"))
    arms = np.linalg.norm(at["left_shoulder"][0] - at["chest"][0]) + np.linalg.norm(
        at["right_shoulder"][0] - at["chest"][0])
    expected = np.linalg.norm(left - right) * arms / (
        np.linalg.norm(left - chest) + np.linalg.norm(right - chest))
    width = np.linalg.norm(at["left_shoulder"] - at["right_shoulder"], axis=-1)
    return ((width - expected) / expected) ** 2


def _posture(at: dict[str, np.ndarray]) -> np.ndarray:
    """(F,) squared spreads of the trunk's lean, joints ``at`` (F, 3), from an upright one's."""
    out = np.zeros(len(at["pelvis"]))
    for bone, parent, left, right, mean in _LEANS:
        side = at[left] - at[right]
        forward = np.stack([-side[:, 2], np.zeros(len(side)), side[:, 0]], axis=-1)  # x up
        forward /= np.maximum(np.linalg.norm(forward, axis=-1, keepdims=True), 1e-12)
        direction = at[bone] - at[parent]
        sine = np.sum(direction * forward, -1) / np.maximum(
            np.linalg.norm(direction, axis=-1), 1e-12)
        out += ((np.arcsin(np.clip(sine, -1, 1)) - np.radians(mean)) / _LEAN_SPREAD) ** 2
    return out


@dataclass(frozen=True)
class _Choice:
    trunk: int
    limbs: tuple[int, ...]
    totals: np.ndarray  # (T,) best score of each trunk pattern
    limb_scores: np.ndarray  # (W, 4) scores of each limb's patterns under the chosen trunk


def _limb_scores(scores: np.ndarray, sizes: list[int]) -> np.ndarray:
    """(T, W, 4) each limb's scores, infinite in columns past its pattern count."""
    limb = scores[:, :, 1:].copy()
    for k, size in enumerate(sizes):
        limb[:, size:, k] = np.inf
    return limb


def _choose(scores: np.ndarray, sizes: list[int], trunk: int | None = None) -> _Choice:
    """Best trunk pattern (or ``trunk``) with each limb's best pattern under it."""
    limb = _limb_scores(scores, sizes)
    pick = np.argmin(limb, axis=1)  # (T, 4)
    totals = scores[:, 0, 0] + np.take_along_axis(limb, pick[:, None], axis=1)[:, 0].sum(axis=1)
    trunk = int(np.argmin(totals)) if trunk is None else trunk
    return _Choice(trunk, tuple(int(k) for k in pick[trunk]), totals, limb[trunk])


def _settled(figure: StickFigure, patterns: Patterns, chosen: np.ndarray, best: _Choice,
             plain: _Choice) -> tuple[str, ...]:
    """Which layer settled each bone's sign."""
    depth, fixed = patterns.depth, patterns.fixed
    out = ["root"] + ["drawing" if depth[j] <= MIN_DEPTH else "ambiguous"
                      for j in range(1, len(figure))]
    for j in range(1, len(figure)):
        if fixed[j] != 0 and depth[j] > MIN_DEPTH:
            out[j] = "thickness"

    def gap(scores: np.ndarray, rows: np.ndarray, column: int, sign: int) -> float:
        same = scores[rows[:, column] == sign]
        other = scores[rows[:, column] != sign]
        return float(np.min(other, initial=np.inf) - np.min(same, initial=np.inf))

    for c, j in enumerate(patterns.trunk):
        out[j] = _layer(gap(plain.totals, patterns.trunk_rows, c, chosen[j]),
                        gap(best.totals, patterns.trunk_rows, c, chosen[j]))
    for k, (limb, rows) in enumerate(zip(patterns.limbs, patterns.limb_rows, strict=True)):
        for c, j in enumerate(limb):
            out[j] = _layer(gap(plain.limb_scores[:len(rows), k], rows, c, chosen[j]),
                            gap(best.limb_scores[:len(rows), k], rows, c, chosen[j]))
    return tuple(out)


def _layer(ranges_gap: float, coherence_gap: float) -> str:
    if ranges_gap > MARGIN:
        return "ranges"
    return "coherence" if coherence_gap > MARGIN else "ambiguous"
