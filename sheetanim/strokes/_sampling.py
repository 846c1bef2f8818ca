"""Uniform arc-length resampling of polylines and strokes.

Stroke capture, synthesis and the stroke metrics all compare curves sample by sample, so every
curve is first resampled at one spacing along its length.
"""

from __future__ import annotations

import numpy as np

from sheetanim.errors import InputError
from sheetanim.strokes._stroke import Stroke


def arc_lengths(points: np.ndarray, closed: bool = False) -> np.ndarray:
    """Cumulative arc length at each vertex.

    Parameters
    ----------
    points : (n, 2) float64
    closed : bool
        When true the result has n + 1 entries, the last one the length including the closing
        segment back to the first vertex.

    Returns
    -------
    (n,) or (n + 1,) float64
    """
    p = np.asarray(points, dtype=np.float64)
    q = np.vstack([p, p[:1]]) if closed else p
    seg = np.linalg.norm(np.diff(q, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def resample_polyline(points: np.ndarray, spacing: float, closed: bool = False) -> np.ndarray:
    """Points at uniform arc-length spacing along a polyline.

    Parameters
    ----------
    points : (n, 2) float64
        n >= 2 (n >= 3 when closed), finite.
    spacing : float
        Target distance between consecutive samples, pixels; the actual spacing is the length
        divided by a whole number of steps, so both ends (open) or the whole loop (closed) are
        sampled exactly.
    closed : bool
        Treat the last vertex as joined to the first; the result does not repeat the first
        sample.

    Returns
    -------
    (m, 2) float64
        Open: m >= 2 and the first and last samples are the polyline's ends. Closed: m >= 3.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < (3 if closed else 2):
        raise InputError(f"expected ({'>= 3' if closed else '>= 2'}, 2) points, got {p.shape}",
                         argument="points")
    if not np.all(np.isfinite(p)):
        raise InputError("expected finite coordinates", argument="points")
    if not (np.isfinite(spacing) and spacing > 0):
        raise InputError(f"expected a positive spacing, got {spacing!r}", argument="spacing")
    s = arc_lengths(p, closed)
    q = np.vstack([p, p[:1]]) if closed else p
    total = s[-1]
    if total <= 0:
        return p[:3].copy() if closed else p[[0, -1]].copy()
    steps = max(int(round(total / spacing)), 3 if closed else 1)
    t = np.linspace(0.0, total, steps + 1)
    if closed:
        t = t[:-1]
    # np.interp needs strictly increasing abscissae: drop repeated vertices.
    keep = np.concatenate([[True], np.diff(s) > 0])
    return np.column_stack([np.interp(t, s[keep], q[keep, 0]),
                            np.interp(t, s[keep], q[keep, 1])])


def resample_stroke(stroke: Stroke, spacing: float) -> Stroke:
    """The stroke with its samples at uniform ``spacing`` and pressure interpolated along it."""
    s = arc_lengths(stroke.points)
    total = s[-1]
    if not (np.isfinite(spacing) and spacing > 0):
        raise InputError(f"expected a positive spacing, got {spacing!r}", argument="spacing")
    if total <= 0:
        return stroke
    steps = max(int(round(total / spacing)), 1)
    t = np.linspace(0.0, total, steps + 1)
    keep = np.concatenate([[True], np.diff(s) > 0])
    pts = np.column_stack([np.interp(t, s[keep], stroke.points[keep, 0]),
                           np.interp(t, s[keep], stroke.points[keep, 1])])
    pressure = np.clip(np.interp(t, s[keep], stroke.pressure[keep]), 0.0, 1.0)
    return Stroke(pts, pressure, stroke.width, stroke.colour)
