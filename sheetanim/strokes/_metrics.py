"""How well synthesised strokes draw a frame's curves, and how close they stay to the style.

- **Fidelity**: share of the strokes' length (samples every 0.5 px) within ``tolerance_px`` of
  the boundary curves; strokes wandering off the body lower it.
- **Coverage**: share of the boundary curves' length (samples every 0.5 px) within
  ``tolerance_px`` of some stroke; gaps lower it.
- **Style distance**: the strokes' length distribution (relative differences of median and mean
  and the two-sample Kolmogorov-Smirnov statistic) and their mean overlap against the captured
  style's. Overlap is measured as in capture (:mod:`sheetanim.strokes._capture`): each stroke's
  run of closest curve samples, and the samples it shares with the previous stroke when that one
  lies on the same curve within range (one shared sample is abutting, no overlap); in pixels,
  so styles and frames sampled at other rates compare.

Distances use ``scipy.spatial.cKDTree`` over densely resampled curves (a point-to-polyline
distance accurate to a quarter pixel).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from sheetanim.errors import InputError
from sheetanim.strokes._capture import OVERLAP_RANGE_PX, covering_arc, stroke_overlap
from sheetanim.strokes._sampling import resample_polyline, resample_stroke
from sheetanim.strokes._stroke import Stroke, StrokeStyle

_DENSE_PX = 0.5


def _curves(curves) -> list[tuple[np.ndarray, bool]]:
    """(points, closed) of BoneCurve-like objects or bare (n, 2) arrays (open)."""
    out = []
    for n, curve in enumerate(curves):
        if hasattr(curve, "points"):
            points, closed = np.asarray(curve.points, np.float64), bool(curve.closed)
        else:
            points, closed = np.asarray(curve, np.float64), False
        if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
            raise InputError(f"curve {n}: expected finite (n, 2) points", argument="curves")
        if len(points) >= (3 if closed else 2):
            out.append((points, closed))
    return out


def _dense_curves(curves) -> np.ndarray:
    parts = [resample_polyline(p, _DENSE_PX, closed=c) for p, c in _curves(curves)]
    return np.vstack(parts) if parts else np.zeros((0, 2))


def _dense_strokes(strokes: Sequence[Stroke]) -> np.ndarray:
    parts = []
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
        parts.append(resample_stroke(stroke, _DENSE_PX).points)
    return np.vstack(parts) if parts else np.zeros((0, 2))


def fidelity(strokes: Sequence[Stroke], curves, *, tolerance_px: float = 2.0) -> float:
    """Share of stroke length within ``tolerance_px`` of the curves (0 with no strokes).

    Parameters
    ----------
    strokes : sequence of Stroke
    curves : sequence of BoneCurve or (n, 2) float64
        The frame's boundary curves, same pixel frame (the paper's numbers are at 1024 px).
    tolerance_px : float
    """
    samples, target = _dense_strokes(strokes), _dense_curves(curves)
    if not len(samples) or not len(target):
        return 0.0
    distance, _ = cKDTree(target).query(samples, distance_upper_bound=tolerance_px + 1.0)
    return float(np.mean(distance <= tolerance_px))


def coverage(strokes: Sequence[Stroke], curves, *, tolerance_px: float = 2.0) -> float:
    """Share of curve length within ``tolerance_px`` of some stroke (0 with no strokes)."""
    samples, target = _dense_strokes(strokes), _dense_curves(curves)
    if not len(target):
        return 1.0
    if not len(samples):
        return 0.0
    distance, _ = cKDTree(samples).query(target, distance_upper_bound=tolerance_px + 1.0)
    return float(np.mean(distance <= tolerance_px))


def stroke_overlaps(strokes: Sequence[Stroke], curves, *, spacing: float = 2.0,
                    overlap_range_px: float = OVERLAP_RANGE_PX) -> np.ndarray:
    """Overlap of each stroke with the previous one along the curves, pixels.

    Parameters
    ----------
    strokes : sequence of Stroke
        In drawing (or synthesis) order.
    curves : sequence of BoneCurve or (n, 2) float64
        Curves the strokes run along (a style's contour: ``[style_contour_as_closed]``).
    spacing : float
        Sample spacing the runs are measured in.
    overlap_range_px : float
        As in :func:`sheetanim.strokes.capture_strokes`.

    Returns
    -------
    (len(strokes),) float64
        Shared length with the previous stroke; NaN for the first stroke and where the previous
        one lies on another curve or farther than ``overlap_range_px``.
    """
    sampled = [(resample_polyline(p, spacing, closed=c), c) for p, c in _curves(curves)]
    out = np.full(len(strokes), np.nan)
    if not sampled:
        return out
    owner = np.concatenate([np.full(len(s), k) for k, (s, _) in enumerate(sampled)])
    offset = np.concatenate([[0], np.cumsum([len(s) for s, _ in sampled])])
    tree = cKDTree(np.vstack([s for s, _ in sampled]))
    previous = None
    for n, stroke in enumerate(strokes):
        _, idx = tree.query(resample_stroke(stroke, spacing).points)
        curve = int(np.bincount(owner[idx]).argmax())
        points, closed = sampled[curve]
        local = idx[owner[idx] == curve] - offset[curve]
        run = covering_arc(local, len(points), closed)
        if previous is not None and previous[0] == curve:
            shared, gap = stroke_overlap(previous[1], run, len(points), closed)
            if gap * spacing <= overlap_range_px:
                out[n] = shared * spacing
        previous = (curve, run)
    return out


@dataclass(frozen=True)
class StyleDistance:
    """Output strokes against a captured style.

    Parameters
    ----------
    median_length_difference, mean_length_difference : float
        ``|output - captured| / captured`` of the stroke lengths' median and mean.
    length_ks_statistic, length_ks_pvalue : float
        Two-sample Kolmogorov-Smirnov test of the two length distributions.
    mean_overlap_output, mean_overlap_captured : float
        Mean overlap with the previous neighbouring stroke, pixels (0 when no stroke has
        a neighbour).
    overlap_difference : float
        ``|output - captured| / max(captured, spacing)`` of the mean overlaps: strokes that
        do not overlap (line art) compare on the scale of one measuring sample.
    """

    median_length_difference: float
    mean_length_difference: float
    length_ks_statistic: float
    length_ks_pvalue: float
    mean_overlap_output: float
    mean_overlap_captured: float
    overlap_difference: float


def _relative(output: float, captured: float, floor: float = 0.0) -> float:
    """``|output - captured| / max(|captured|, floor)`` (inf when both scales are 0)."""
    scale = max(abs(captured), floor)
    if scale == 0:
        return 0.0 if output == 0 else float("inf")
    return abs(output - captured) / scale


def style_distance(output: Sequence[Stroke], curves, style: StrokeStyle, *,
                   overlap_range_px: float = OVERLAP_RANGE_PX,
                   spacing: float = 2.0) -> StyleDistance:
    """Compare synthesised strokes on a frame's ``curves`` with the captured ``style``.

    Overlaps on both sides are measured at ``spacing`` (pixels), not at the style's
    synthesis rate, so styles synthesized at different rates compare on one scale.
    """
    if not isinstance(style, StrokeStyle):
        raise InputError(f"expected a StrokeStyle, got {type(style).__name__}",
                         argument="style")
    if not len(output) or not style.strokes:
        raise InputError("expected strokes on both sides", argument="output")
    out_lengths = np.array([s.length for s in output])
    cap_strokes = [c.stroke for c in style.strokes]
    cap_lengths = np.array([s.length for s in cap_strokes])
    from scipy.stats import ks_2samp  # ~0.5 s to import, which a render never needs

    ks = ks_2samp(out_lengths, cap_lengths)
    out_overlap = stroke_overlaps(output, curves, spacing=spacing,
                                  overlap_range_px=overlap_range_px)
    cap_overlap = stroke_overlaps(cap_strokes, [_Closed(style.contour)], spacing=spacing,
                                  overlap_range_px=overlap_range_px)
    mean_out = float(np.nanmean(out_overlap)) if np.isfinite(out_overlap).any() else 0.0
    mean_cap = float(np.nanmean(cap_overlap)) if np.isfinite(cap_overlap).any() else 0.0
    return StyleDistance(
        _relative(float(np.median(out_lengths)), float(np.median(cap_lengths))),
        _relative(float(out_lengths.mean()), float(cap_lengths.mean())),
        float(ks.statistic), float(ks.pvalue), mean_out, mean_cap,
        _relative(mean_out, mean_cap, floor=spacing))


@dataclass(frozen=True)
class _Closed:
    points: np.ndarray
    closed: bool = True
