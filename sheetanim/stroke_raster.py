"""Strokes rendered to a transparent RGBA layer, anti-aliased, width following pen pressure.

Each stroke is the union of round-capped segments: a filled quad per segment (width from the
pressure at its two ends) and a disc at every sample, drawn with ``cv2.fillConvexPoly`` and
``cv2.circle`` at sub-pixel precision into a 4x supersampled coverage mask of the stroke's
bounding box, then box-filtered down (``cv2.resize`` INTER_AREA). Strokes are composited over
each other in order with their colour and alpha; the layer stays transparent elsewhere.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from sheetanim.errors import InputError
from sheetanim.strokes import Stroke

_SHIFT = 4  # fractional bits of OpenCV's fixed-point drawing coordinates
_ONE = 1 << _SHIFT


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
                   supersample: int = 4, min_width_px: float = 0.5) -> np.ndarray:
    """Draw strokes on a transparent layer.

    Parameters
    ----------
    strokes : sequence of Stroke
        Drawn in order, later ones over earlier ones.
    size : (2,) int
        (width, height) of the strokes' pixel frame.
    scale : float
        Output pixels per stroke pixel: the layer is ``round(size * scale)``.
    supersample : int
        Sub-samples per pixel along each axis, 1..8.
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
    if not (isinstance(supersample, int | np.integer) and 1 <= supersample <= 8):
        raise InputError(f"expected a supersampling of 1..8, got {supersample!r}",
                         argument="supersample")
    premultiplied = np.zeros((height, width, 4), dtype=np.float32)
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
        _composite(premultiplied, stroke, scale, supersample, min_width_px)
    out = np.zeros((height, width, 4), dtype=np.uint8)
    ys, xs = np.nonzero(premultiplied[..., 3] > 1e-6)
    drawn = premultiplied[ys, xs]
    drawn[:, :3] /= np.maximum(drawn[:, 3:], 1e-6)
    out[ys, xs] = np.clip(np.rint(drawn * 255.0), 0, 255).astype(np.uint8)
    return out


def _composite(premultiplied: np.ndarray, stroke: Stroke, scale: float, ss: int,
               min_width_px: float) -> None:
    height, width = premultiplied.shape[:2]
    points = stroke.points * scale
    radii = stroke_radii(stroke, scale, min_width_px)
    reach = radii.max() + 1.0
    x0 = max(int(np.floor(points[:, 0].min() - reach)), 0)
    y0 = max(int(np.floor(points[:, 1].min() - reach)), 0)
    x1 = min(int(np.ceil(points[:, 0].max() + reach)) + 1, width)
    y1 = min(int(np.ceil(points[:, 1].max() + reach)) + 1, height)
    if x1 <= x0 or y1 <= y0:
        return
    coverage = np.zeros(((y1 - y0) * ss, (x1 - x0) * ss), dtype=np.uint8)
    # Output coordinate x lies at x * ss - 0.5 in the supersampled image's pixel-centre frame.
    local = (points - [x0, y0]) * ss - 0.5
    fixed = np.rint(local * _ONE).astype(np.int64)
    # OpenCV fills every sub-pixel its edge touches: one sub-pixel too wide, so pull each edge
    # in by half a sub-pixel.
    sub_radii = np.maximum(radii * ss - 0.5, 0.25)
    fixed_radii = np.maximum(np.rint(sub_radii * _ONE), 1).astype(np.int64)
    # Each segment's own normal: with the discs at its ends the quad makes a capsule, also
    # where the stroke turns sharply.
    step = np.diff(local, axis=0)
    length = np.linalg.norm(step, axis=1, keepdims=True)
    seg_normals = np.column_stack([-step[:, 1], step[:, 0]]) / np.maximum(length, 1e-12)
    r = sub_radii[:, None]
    quads = np.stack([local[:-1] + seg_normals * r[:-1], local[1:] + seg_normals * r[1:],
                      local[1:] - seg_normals * r[1:], local[:-1] - seg_normals * r[:-1]],
                     axis=1)
    quads = np.rint(quads * _ONE).astype(np.int32)
    for i in range(len(points)):
        cv2.circle(coverage, (int(fixed[i, 0]), int(fixed[i, 1])), int(fixed_radii[i]), 255,
                   thickness=-1, lineType=cv2.LINE_8, shift=_SHIFT)
        if i + 1 < len(points) and length[i, 0] > 0:
            cv2.fillConvexPoly(coverage, quads[i], 255, lineType=cv2.LINE_8, shift=_SHIFT)
    cover = cv2.resize(coverage, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    # Only covered pixels change (elsewhere the blend multiplies by exactly 1 and adds 0), and
    # a stroke covers a sliver of its bounding box: blend just those.
    ys, xs = np.nonzero(cover)
    if not len(ys):
        return
    a = cover[ys, xs].astype(np.float32) / 255.0 * np.float32(stroke.colour[3])
    region = premultiplied[y0:y1, x0:x1]
    pixels = region[ys, xs]
    keep = 1.0 - a
    pixels[:, :3] = pixels[:, :3] * keep[:, None] + a[:, None] * stroke.colour[:3]
    pixels[:, 3] = pixels[:, 3] * keep + a
    region[ys, xs] = pixels
