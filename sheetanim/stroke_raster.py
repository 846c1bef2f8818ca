"""Strokes rendered to a transparent RGBA layer, anti-aliased, width following pen pressure.

Each stroke is the union of round-capped segments: a filled quad per segment (width from the
pressure at its two ends) and a disc at every sample, drawn with ``cv2.fillConvexPoly`` and
``cv2.circle`` at sub-pixel precision into a 4x supersampled coverage mask of the stroke's
bounding box, then box-filtered down (``cv2.resize`` INTER_AREA). Strokes are composited over
each other in order with their colour and alpha; the layer stays transparent elsewhere.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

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
        _composite(premultiplied, (x0, y0), group, supersample)
    ys, xs = np.nonzero(premultiplied[..., 3] > 1e-6)
    drawn = premultiplied[ys, xs]
    drawn[:, :3] /= np.maximum(drawn[:, 3:], 1e-6)
    out[y0:y1, x0:x1][ys, xs] = np.clip(np.rint(drawn * 255.0), 0, 255).astype(np.uint8)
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


SHARP_TURN_DEG = 40.0
"""Turns sharper than this split a stroke's outline into separately filled pieces."""


def _draw_coverage(coverage: np.ndarray, shape: _StrokeShape, origin: tuple[int, int],
                   ss: int) -> None:
    """Fill one stroke into a supersampled mask whose pixel 0 is ``origin``.

    A quad per segment between the samples' sides (offset by the half width along the
    mitred normal, so neighbouring quads share an edge and tile the stroke); discs make the
    round caps and fill the joints of turns sharper than :data:`SHARP_TURN_DEG`.
    """
    # Output coordinate x lies at x * ss - 0.5 in the supersampled image's pixel-centre frame.
    local = (shape.points - origin) * ss - 0.5
    # OpenCV fills every sub-pixel its edge touches: one sub-pixel too wide, so pull each edge
    # in by half a sub-pixel.
    sub_radii = np.maximum(shape.radii * ss - 0.5, 0.25)
    step = np.diff(local, axis=0)
    length = np.linalg.norm(step, axis=1)
    moving = length > 1e-9
    local, sub_radii = local[np.r_[True, moving]], sub_radii[np.r_[True, moving]]
    step, length = step[moving], length[moving]
    ends = [0, len(local) - 1]
    if len(step):
        direction = step / length[:, None]
        seg_normals = np.column_stack([-direction[:, 1], direction[:, 0]])
        cos_turn = np.einsum("ij,ij->i", direction[:-1], direction[1:])
        sharp = np.flatnonzero(cos_turn < np.cos(np.radians(SHARP_TURN_DEG))) + 1
        normals = np.vstack([seg_normals[:1], seg_normals[:-1] + seg_normals[1:],
                             seg_normals[-1:]])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        # Mitre: keep the perpendicular width on both segments at a joint.
        cos_half = np.ones(len(local))
        cos_half[1:-1] = np.sqrt(np.clip((1.0 + cos_turn) / 2.0, 0.0, 1.0))
        offset = normals * (sub_radii / np.maximum(cos_half, 0.5))[:, None]
        left, right = local + offset, local - offset
        # Sharp-turn joints take each segment's own normal (the discs there fill the joint).
        joint_off = seg_normals * sub_radii[:-1, None]
        start_left, start_right = left[:-1].copy(), right[:-1].copy()
        end_left, end_right = left[1:].copy(), right[1:].copy()
        ends = [0, *sharp.tolist(), len(local) - 1]
        start_left[sharp] = local[sharp] + joint_off[sharp]
        start_right[sharp] = local[sharp] - joint_off[sharp]
        before = sharp - 1
        end_off = seg_normals[before] * sub_radii[sharp, None]
        end_left[before] = local[sharp] + end_off
        end_right[before] = local[sharp] - end_off
        # Neighbouring quads share their mitred edges, so they tile the stroke without gaps.
        quads = np.rint(np.stack([start_left, end_left, end_right, start_right], axis=1)
                        * _ONE).astype(np.int32)
        for quad in quads:
            cv2.fillConvexPoly(coverage, quad, 255, lineType=cv2.LINE_8, shift=_SHIFT)
    for i in sorted(set(ends)):
        centre = np.rint(local[i] * _ONE).astype(np.int64)
        radius = max(int(np.rint(sub_radii[i] * _ONE)), 1)
        cv2.circle(coverage, (int(centre[0]), int(centre[1])), radius, 255, thickness=-1,
                   lineType=cv2.LINE_8, shift=_SHIFT)


def _composite(premultiplied: np.ndarray, origin: tuple[int, int], run: list[_StrokeShape],
               ss: int) -> None:
    """Draw a run of strokes into one coverage mask and blend it over ``premultiplied``.

    ``premultiplied`` holds the layer's pixels from ``origin`` (output pixels) on.
    """
    x0, y0 = min(s.box[0] for s in run), min(s.box[1] for s in run)
    x1, y1 = max(s.box[2] for s in run), max(s.box[3] for s in run)
    coverage = np.zeros(((y1 - y0) * ss, (x1 - x0) * ss), dtype=np.uint8)
    for shape in run:
        _draw_coverage(coverage, shape, (x0, y0), ss)
    cover = cv2.resize(coverage, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    # Only covered pixels change (elsewhere the blend multiplies by exactly 1 and adds 0), and
    # strokes cover a sliver of their box: blend just those.
    ys, xs = np.nonzero(cover)
    if not len(ys):
        return
    colour = run[0].colour
    a = cover[ys, xs].astype(np.float32) * np.float32(colour[3] / 255.0)
    region = premultiplied[y0 - origin[1]:y1 - origin[1], x0 - origin[0]:x1 - origin[0]]
    pixels = region[ys, xs]
    keep = 1.0 - a
    pixels[:, :3] = pixels[:, :3] * keep[:, None] + a[:, None] * np.float32(colour[:3])
    pixels[:, 3] = pixels[:, 3] * keep + a
    region[ys, xs] = pixels
