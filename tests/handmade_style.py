"""Stroke styles built by hand for tests and benchmarks: a closed contour cut into strokes.

No capture module involved: segments are chosen directly, and each stroke sample's contour
index n_ij is its closest segment sample.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter1d

from sheetanim.strokes._stroke import CapturedStroke, Stroke, StrokeStyle


def resample_closed(points: np.ndarray, spacing: float) -> np.ndarray:
    """(k, 2) samples of a closed polyline at uniform arc length ~``spacing``."""
    p = np.vstack([points, points[:1]]).astype(np.float64)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    count = max(int(round(arc[-1] / spacing)), 3)
    at = np.arange(count) * (arc[-1] / count)
    return np.stack([np.interp(at, arc, p[:, 0]), np.interp(at, arc, p[:, 1])], axis=1)


def contour_style(contour: np.ndarray, spacing: float = 2.0, lengths=(20, 60),
                  overlap: int = 3, wobble: float = 0.5, stroke_spacing: float | None = None,
                  seed: int = 0) -> StrokeStyle:
    """Cut a closed contour (already sampled at ``spacing``) into overlapping strokes.

    Segment lengths (samples) are drawn uniformly from ``lengths``; consecutive segments
    share ``overlap`` samples; each stroke is its segment displaced along the normal by a
    smooth random wobble of amplitude ``wobble`` px, resampled at ``stroke_spacing``.
    """
    rng = np.random.default_rng(seed)
    c = np.asarray(contour, dtype=np.float64)
    m = len(c)
    strokes = []
    start = 0
    while start < m:
        length = int(rng.integers(lengths[0], lengths[1] + 1))
        length = min(length, m - start + overlap) if start + length > m else length
        idx = (start + np.arange(length)) % m
        seg = c[idx]
        tangent = np.gradient(seg, axis=0)
        normal = np.stack([-tangent[:, 1], tangent[:, 0]], 1)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-12
        phase = rng.uniform(0, 2 * np.pi)
        bend = wobble * np.sin(np.linspace(0, np.pi * rng.uniform(1, 3), length) + phase)
        pts = seg + bend[:, None] * normal
        if stroke_spacing is not None:
            arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
            at = np.linspace(0, arc[-1], max(int(arc[-1] / stroke_spacing), 2) + 1)
            pts = np.stack([np.interp(at, arc, pts[:, 0]), np.interp(at, arc, pts[:, 1])], 1)
        nearest = np.argmin(np.linalg.norm(pts[:, None] - seg[None], axis=2), axis=1)
        pressure = 0.5 + 0.5 * np.sin(np.linspace(0, np.pi, len(pts)))
        strokes.append(CapturedStroke(Stroke(pts, pressure, 2.0), start % m, length, nearest,
                                      float(overlap if strokes else 0)))
        start += length - overlap
        if start + overlap >= m:
            break
    return StrokeStyle(c, spacing, tuple(strokes), float(overlap))


def mask_contour(mask: np.ndarray, spacing: float = 2.0) -> np.ndarray:
    """A mask's outer contour at pixel centres, lightly smoothed, counter-clockwise on screen
    (like the sheet tracer's), resampled at ``spacing``."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    points = max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64) + 0.5
    points = gaussian_filter1d(points, 1.0, axis=0, mode="wrap")
    x, y = points[:, 0], points[:, 1]
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0:
        points = points[::-1]
    return resample_closed(points, spacing)
