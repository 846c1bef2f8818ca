"""Capturing style strokes against the sheet's contour curve (SheetAnim section 5.2).

For every stroke S_i drawn over a view of the model sheet this finds the closest contour sample
of each stroke sample, the contour segment C_i between the least and greatest of them, each
sample's index n_ij within C_i, the overlap O_i with the previously drawn stroke and the running
average overlap O_avg. Strokes drawn away from the contour (a pocket, glasses) are details.

The contour is closed, so "between the least and greatest index" is read on a circle: C_i is the
shortest arc that covers the stroke's closest samples (the complement of the largest gap between
them). The arc bookkeeping is hand-written; nearest points come from ``scipy.spatial.cKDTree``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from sheetanim.errors import InputError
from sheetanim.strokes._sampling import resample_polyline, resample_stroke
from sheetanim.strokes._stroke import CapturedStroke, Stroke, StrokeStyle

#: Default distance (median over a stroke's samples) beyond which a stroke is a detail.
MAX_DISTANCE_PX = 8.0
#: Default gap between two strokes' segments within which they count as neighbours for O_avg.
OVERLAP_RANGE_PX = 8.0
#: Finest spacing strokes are resampled at: a coarse contour (synthesis) spacing must not
#: coarsen the drawn strokes themselves.
STROKE_SPACING_PX = 2.0


def covering_arc(indices: np.ndarray, count: int, closed: bool = True) -> tuple[int, int]:
    """The shortest run of curve samples that contains every index.

    Parameters
    ----------
    indices : (n,) int64
        Sample indices on a curve of ``count`` samples, n >= 1.
    count : int
    closed : bool
        On a closed curve the run may wrap past the last sample; on an open one it is simply
        ``min .. max``.

    Returns
    -------
    start, length : int
        The run is ``(start + arange(length)) % count``; length >= 1.
    """
    u = np.unique(np.asarray(indices, dtype=np.int64))
    if not closed or len(u) == 1:
        return int(u[0]), int(u[-1] - u[0] + 1)
    gaps = np.diff(np.concatenate([u, u[:1] + count]))
    g = int(np.argmax(gaps))
    start = int(u[(g + 1) % len(u)])
    return start, int((u[g] - start) % count + 1)


def arc_relation(first: tuple[int, int], second: tuple[int, int], count: int,
                 closed: bool = True) -> tuple[int, int]:
    """How two runs of curve samples lie: shared samples and the gap between them.

    Parameters
    ----------
    first, second : (start, length)
        Runs as returned by :func:`covering_arc`.
    count : int
        Samples on the curve.
    closed : bool

    Returns
    -------
    overlap : int
        Samples in both runs.
    gap : int
        Samples strictly between the runs where they do not overlap (0 when they abut);
        ``-overlap`` when they overlap.
    """
    a = np.zeros(count, dtype=bool)
    b = np.zeros(count, dtype=bool)
    if closed:
        a[(first[0] + np.arange(first[1])) % count] = True
        b[(second[0] + np.arange(second[1])) % count] = True
    else:
        a[first[0]:first[0] + first[1]] = True
        b[second[0]:second[0] + second[1]] = True
    overlap = int(np.count_nonzero(a & b))
    if overlap:
        return overlap, -overlap
    end_a, end_b = first[0] + first[1] - 1, second[0] + second[1] - 1
    if closed:
        gap = min((second[0] - end_a) % count, (first[0] - end_b) % count) - 1
    else:
        gap = max(second[0] - end_a, first[0] - end_b) - 1
    return 0, int(gap)


def stroke_overlap(first: tuple[int, int], second: tuple[int, int], count: int,
                   closed: bool = True) -> tuple[int, int]:
    """Overlap of two strokes' runs of closest curve samples, and the gap between them.

    As :func:`arc_relation`, except that runs sharing a single sample count as abutting
    (overlap 0, gap 0): two strokes that meet end to end, or a traced line cut into pieces
    at a corner, both snap their shared end to one curve sample without running past it.
    """
    shared, gap = arc_relation(first, second, count, closed)
    return (0, 0) if shared == 1 else (shared, gap)


def _tied_indices(points: np.ndarray, tree: cKDTree, count: int,
                  contour: np.ndarray) -> np.ndarray:
    """Closest contour sample of every stroke sample, kept on one stretch of the contour.

    Near a thin part (a finger, between the legs) a few samples may snap to the far side;
    the stretch holding most samples wins and the strays take their closest sample on it.
    """
    _, idx = tree.query(points)
    u, counts = np.unique(idx, return_counts=True)
    if len(u) == 1:
        return idx
    # Split the hit samples into stretches where consecutive hits are far apart on the loop.
    max_gap = max(8, len(points) // 4)
    gaps = np.diff(np.concatenate([u, u[:1] + count]))
    breaks = np.flatnonzero(gaps > max_gap)
    if len(breaks) <= 1:
        return idx
    label = np.zeros(len(u), dtype=np.int64)
    for n, b in enumerate(breaks[:-1]):
        label[b + 1:breaks[n + 1] + 1] = n + 1
    # Hits after the last break wrap round to the first stretch.
    label[breaks[-1] + 1:] = 0
    votes = np.bincount(label, weights=counts)
    chosen = u[label == int(np.argmax(votes))]
    on_stretch = np.isin(idx, chosen)
    start, length = covering_arc(chosen, count)
    arc = (start + np.arange(length)) % count
    stray = ~on_stretch
    d = np.linalg.norm(points[stray, None, :] - contour[arc][None, :, :], axis=2)
    idx = idx.copy()
    idx[stray] = arc[np.argmin(d, axis=1)]
    return idx


def _fractional_positions(points: np.ndarray, idx: np.ndarray, contour: np.ndarray
                          ) -> np.ndarray:
    """Each point's fractional position on the contour polyline.

    Each point's projection onto the contour polyline next to its closest sample ``idx``, as ``idx +
    u`` with u in [-1/2, 1/2] (the nearer of the two adjoining edges).
    """
    count = len(contour)
    best_u = np.zeros(len(points))
    best_d = np.full(len(points), np.inf)
    for step in (-1, 1):
        other = contour[(idx + step) % count]
        edge = other - contour[idx]
        length2 = np.maximum(np.sum(edge * edge, axis=1), 1e-12)
        u = np.clip(np.sum((points - contour[idx]) * edge, axis=1) / length2, 0.0, 0.5)
        d = np.linalg.norm(contour[idx] + u[:, None] * edge - points, axis=1)
        better = d < best_d
        best_d[better] = d[better]
        best_u[better] = step * u[better]
    return idx + best_u


def capture_strokes(strokes: Sequence[Stroke], contour: np.ndarray, *, spacing: float = 2.0,
                    max_distance_px: float = MAX_DISTANCE_PX,
                    overlap_range_px: float = OVERLAP_RANGE_PX,
                    resample: bool = True) -> StrokeStyle:
    """Tie strokes drawn over a view to its closed contour curve.

    Parameters
    ----------
    strokes : sequence of Stroke
        In drawing order, in the contour's pixel frame.
    contour : (m, 2) float64
        The view's closed contour (e.g. ``SheetView.contour``), any sampling; resampled at
        ``spacing`` to give the style's contour samples.
    spacing : float
        Sample spacing along the contour, pixels: the rate synthesis samples boundary curves
        at (SheetAnim: "at the same rate"). Strokes are resampled at the finer of this and
        :data:`STROKE_SPACING_PX`, so a coarse rate keeps the strokes' own detail.
    max_distance_px : float
        A stroke whose samples lie farther than this from the contour (median) is a detail.
    overlap_range_px : float
        The previous stroke's segment counts as a neighbour (its overlap O_i enters O_avg)
        when the gap between the two segments is at most this; overlapping segments always
        count.
    resample : bool
        Resample each stroke first (so every stretch of its segment has samples); off keeps
        the drawn samples as they are.

    Returns
    -------
    StrokeStyle
        Style strokes (drawing order, overlaps O_i in contour samples), O_avg and details.
    """
    if not (np.isfinite(spacing) and spacing > 0):
        raise InputError(f"expected a positive spacing, got {spacing!r}", argument="spacing")
    if not (np.isfinite(max_distance_px) and max_distance_px > 0):
        raise InputError(f"expected a positive distance, got {max_distance_px!r}",
                         argument="max_distance_px")
    if not (np.isfinite(overlap_range_px) and overlap_range_px >= 0):
        raise InputError(f"expected a distance >= 0, got {overlap_range_px!r}",
                         argument="overlap_range_px")
    strokes = tuple(strokes)
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
    samples = resample_polyline(contour, spacing, closed=True)
    count = len(samples)
    tree = cKDTree(samples)
    range_samples = overlap_range_px / spacing
    captured: list[CapturedStroke] = []
    details: list[Stroke] = []
    previous: tuple[int, int] | None = None
    average, counted = 0.0, 0
    for stroke in strokes:
        drawn = resample_stroke(stroke, min(spacing, STROKE_SPACING_PX)) if resample else stroke
        distance, _ = tree.query(drawn.points)
        if np.median(distance) > max_distance_px:
            details.append(stroke)
            continue
        idx = _tied_indices(drawn.points, tree, count, samples)
        start, length = covering_arc(idx, count)
        if length < 2:
            # A stroke shorter than one contour step still needs a two-sample segment.
            length = 2
        overlap = 0
        if previous is not None:
            shared, gap = stroke_overlap(previous, (start, length), count)
            if gap <= range_samples:
                overlap = shared
                counted += 1
                average = ((counted - 1) * average + overlap) / counted
        local = (idx - start) % count
        positions = local + (_fractional_positions(drawn.points, idx, samples) - idx)
        captured.append(CapturedStroke(drawn, start, length, local, float(overlap),
                                       np.clip(positions, 0.0, length - 1)))
        previous = (start, length)
    return StrokeStyle(samples, float(spacing), tuple(captured), float(average), tuple(details))
