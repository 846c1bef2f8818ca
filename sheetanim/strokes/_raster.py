"""Strokes rendered to a transparent RGBA layer, anti-aliased, width following pen pressure.

Each stroke is the union of round-capped segments whose radius runs linearly from one
sample's half width to the next. A pixel's coverage by a segment is the overlap of the pixel's
width with the segment's cross-section along the line to the nearest point of its axis (the
box filter across the edge, exact for straight edges, and right for hairlines thinner than a
pixel); a stroke's coverage is the most any of its segments gives. Strokes are composited
over each other in order with their colour and alpha; the layer stays transparent elsewhere.

Hand-written (numba): OpenCV fills polygons and discs only with 8-connected edges or its own
1-pixel anti-aliasing without sub-pixel widths, so matching widths needed a 4x supersampled
mask and a Python call per segment and disc; the distance kernel draws a frame in one pass.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from sheetanim.errors import InputError
from sheetanim.render import premultiplied_to_straight
from sheetanim.strokes._stroke import Stroke


def _normals(points: np.ndarray) -> np.ndarray:
    tangent = np.gradient(points, axis=0)
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = np.where(norm > 1e-12, tangent / np.maximum(norm, 1e-12), [1.0, 0.0])
    return np.column_stack([-tangent[:, 1], tangent[:, 0]])


def stroke_radii(stroke: Stroke, scale: float = 1.0, min_width_px: float = 0.5) -> np.ndarray:
    """(n,) float64: half the drawn width at each sample, output pixels."""
    return np.maximum(stroke.width * stroke.pressure * scale, min_width_px) / 2.0


def stroke_outline(stroke: Stroke, scale: float = 1.0, min_width_px: float = 0.5,
                   cap_points: int = 6) -> np.ndarray:
    """The stroke's variable-width outline as one closed polygon with round caps.

    Parameters
    ----------
    stroke : Stroke
    scale : float
        Output pixels per stroke pixel.
    min_width_px : float
        Narrowest drawn width, output pixels.
    cap_points : int
        Points on each half-circle cap.

    Returns
    -------
    (k, 2) float64
        Left side forward, end cap, right side backward, start cap. On very tight bends the
        sides may cross; fill it with the nonzero rule.
    """
    points = stroke.points * scale
    radii = stroke_radii(stroke, scale, min_width_px)
    normals = _normals(points)
    left = points + normals * radii[:, None]
    right = points - normals * radii[:, None]
    caps = []
    for centre, normal, radius, sign in ((points[-1], normals[-1], radii[-1], -1.0),
                                         (points[0], normals[0], radii[0], 1.0)):
        # Half circle from the left side round the stroke's end to the right side.
        angle0 = np.arctan2(normal[1], normal[0])
        t = angle0 + sign * np.linspace(0.0, np.pi, cap_points + 2)[1:-1]
        caps.append(centre + radius * np.column_stack([np.cos(t), np.sin(t)]))
    return np.vstack([left, caps[0], right[::-1], caps[1]])


def render_strokes(strokes: Sequence[Stroke], size: tuple[int, int], *, scale: float = 1.0,
                   min_width_px: float = 0.5) -> np.ndarray:
    """Draw strokes on a transparent layer.

    Parameters
    ----------
    strokes : sequence of Stroke
        Drawn in order, later ones over earlier ones.
    size : (2,) int
        (width, height) of the strokes' pixel frame.
    scale : float
        Output pixels per stroke pixel: the layer is ``round(size * scale)``.
    min_width_px : float
        Narrowest drawn width, output pixels (keeps zero-pressure tips visible as hairlines).

    Returns
    -------
    (H, W, 4) uint8
        RGBA, straight (not premultiplied) alpha; alpha 0 where nothing is drawn.
    """
    try:
        width, height = (int(round(float(v) * scale)) for v in size)
    except (TypeError, ValueError) as error:
        raise InputError(f"expected (width, height), got {size!r}", argument="size") from error
    if not (np.isfinite(scale) and scale > 0):
        raise InputError(f"expected a positive scale, got {scale!r}", argument="scale")
    if not (1 <= width <= 32768 and 1 <= height <= 32768):
        raise InputError(f"expected an output of 1..32768 px a side, got {width}x{height}",
                         argument="size")
    out = np.zeros((height, width, 4), dtype=np.uint8)
    shapes = []
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
        shape = _StrokeShape.of(stroke, scale, min_width_px, width, height)
        if shape is not None:
            shapes.append(shape)
    if not shapes:
        return out
    # Work in the box all strokes lie in: a figure covers a small part of its frame.
    x0, y0 = min(s.box[0] for s in shapes), min(s.box[1] for s in shapes)
    x1, y1 = max(s.box[2] for s in shapes), max(s.box[3] for s in shapes)
    premultiplied = np.zeros((y1 - y0, x1 - x0, 4), dtype=np.float32)
    for group in _opaque_runs(shapes):
        _composite(premultiplied, (x0, y0), group)
    premultiplied_to_straight(premultiplied, out[y0:y1, x0:x1])
    return out


@dataclass(frozen=True, eq=False)
class _StrokeShape:
    """A stroke in output pixels: samples (n, 2), half widths (n,), its colour, its box."""

    points: np.ndarray
    radii: np.ndarray
    colour: tuple[float, float, float, float]
    box: tuple[int, int, int, int]

    @classmethod
    def of(cls, stroke: Stroke, scale: float, min_width_px: float, width: int,
           height: int) -> _StrokeShape | None:
        points = stroke.points * scale
        radii = stroke_radii(stroke, scale, min_width_px)
        reach = radii.max() + 1.0
        x0 = max(int(np.floor(points[:, 0].min() - reach)), 0)
        y0 = max(int(np.floor(points[:, 1].min() - reach)), 0)
        x1 = min(int(np.ceil(points[:, 0].max() + reach)) + 1, width)
        y1 = min(int(np.ceil(points[:, 1].max() + reach)) + 1, height)
        if x1 <= x0 or y1 <= y0:
            return None
        return cls(points, radii, tuple(float(c) for c in stroke.colour), (x0, y0, x1, y1))


def _opaque_runs(shapes: list[_StrokeShape]) -> list[list[_StrokeShape]]:
    """Consecutive strokes grouped while they share one opaque colour.

    Opaque ink of one colour drawn over itself is their union: one coverage mask for the run
    gives the same pixels as compositing stroke by stroke, except where anti-aliased edges
    overlap, where the union is the true coverage (no darker seams). Translucent strokes
    stay alone, so their overlaps build up as drawn.
    """
    runs: list[list[_StrokeShape]] = []
    for shape in shapes:
        if (runs and shape.colour[3] >= 1.0 and runs[-1][-1].colour == shape.colour):
            runs[-1].append(shape)
        else:
            runs.append([shape])
    return runs


@numba.njit(cache=True, nogil=True)
def _segments_coverage(coverage: np.ndarray, points: np.ndarray, radii: np.ndarray) -> None:
    """Raise ``coverage`` (h, w) to each segment's coverage; points (n, 2) in its pixels."""
    height, width = coverage.shape
    n = len(points)
    for i in range(max(n - 1, 1)):
        j = min(i + 1, n - 1)
        ax, ay, bx, by = points[i, 0], points[i, 1], points[j, 0], points[j, 1]
        ra, rb = radii[i], radii[j]
        dx, dy = bx - ax, by - ay
        length2 = dx * dx + dy * dy
        reach = max(ra, rb) + 1.0
        x0 = max(int(np.floor(min(ax, bx) - reach)), 0)
        x1 = min(int(np.ceil(max(ax, bx) + reach)) + 1, width)
        y0 = max(int(np.floor(min(ay, by) - reach)), 0)
        y1 = min(int(np.ceil(max(ay, by) + reach)) + 1, height)
        for y in range(y0, y1):
            py = y + 0.5 - ay
            for x in range(x0, x1):
                px = x + 0.5 - ax
                t = 0.0
                if length2 > 0.0:
                    t = min(max((px * dx + py * dy) / length2, 0.0), 1.0)
                ex, ey = px - t * dx, py - t * dy
                d = np.sqrt(ex * ex + ey * ey)
                r = ra + t * (rb - ra)
                c = min(d + r, 0.5) - max(d - r, -0.5)
                if c > coverage[y, x]:
                    coverage[y, x] = min(c, 1.0)


@numba.njit(cache=True, nogil=True)
def _blend(premultiplied: np.ndarray, coverage: np.ndarray, colour: np.ndarray) -> None:
    """Blend ``colour`` (4,) (straight, 0..1) at ``coverage`` over ``premultiplied``, in place.

    ``premultiplied`` holds colour in 0..255 units times alpha, and alpha in 0..1.
    """
    height, width = coverage.shape
    for y in range(height):
        for x in range(width):
            c = coverage[y, x]
            if c <= 0.0:
                continue
            a = np.float32(c * colour[3])
            keep = np.float32(1.0) - a
            for k in range(3):
                premultiplied[y, x, k] = premultiplied[y, x, k] * keep + a * np.float32(
                    colour[k] * 255.0)
            premultiplied[y, x, 3] = premultiplied[y, x, 3] * keep + a


def _composite(premultiplied: np.ndarray, origin: tuple[int, int],
               run: list[_StrokeShape]) -> None:
    """Draw a run of strokes into one coverage mask and blend it over ``premultiplied``.

    ``premultiplied`` holds the layer's pixels from ``origin`` (output pixels) on.
    """
    x0, y0 = min(s.box[0] for s in run), min(s.box[1] for s in run)
    x1, y1 = max(s.box[2] for s in run), max(s.box[3] for s in run)
    coverage = np.zeros((y1 - y0, x1 - x0), dtype=np.float32)
    for shape in run:
        _segments_coverage(coverage, shape.points - [x0, y0], shape.radii)
    region = premultiplied[y0 - origin[1]:y1 - origin[1], x0 - origin[0]:x1 - origin[0]]
    _blend(region, coverage, np.asarray(run[0].colour, np.float64))
