"""Hand-drawn look for synthetic model sheets: wobbly pressure strokes, paper, offset fills.

An animator inks a model sheet in many short strokes that overlap where one ends and the next
begins, wander a pixel or two off the ideal curve, swell in the middle under pen pressure and
taper at both ends; a quick colourist then lays flat colour that does not quite register with
the lines. This module imitates that from exact curves. Nothing here is a library algorithm
(OpenCV only rasterises): the stroke splitting, wobble and pressure profile are hand-written.

Every length in :class:`SketchStyle` is in pixels for a figure 800 px tall; callers pass
``scale = height_px / 800`` so a sheet looks the same at any size.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter, gaussian_filter1d

from sheetanim.errors import InputError

_SHIFT = 4  # fixed-point fraction bits for cv2.fillPoly's sub-pixel coordinates


@dataclass(frozen=True)
class SketchStyle:
    """How the synthetic sheet is inked and coloured (lengths in px at 800 px figure height).

    Parameters
    ----------
    ink : (3,) int
        RGB of the ink.
    line_width : float
        Width of an outline stroke at full pressure.
    interior_weight, seam_weight : float
        Width factors for occluding contours and colour seams relative to the outline.
    wobble : float
        Standard deviation of the low-frequency sideways wander of a stroke.
    wobble_wavelength : float
        Arc length over which the wander changes direction (Gaussian smoothing of white noise).
    stroke_length : (2,) float
        Range of stroke lengths along a curve.
    overlap : (2,) float
        Range of how far a stroke runs on past the start of the next one.
    double_stroke : float
        Probability that a stroke gets a second, thinner pass over part of it.
    fill_offset : float
        Largest shift of the colour fill against the lines.
    paper : (3,) int
        RGB of the paper.
    paper_grain : float
        Standard deviation of the paper's low-frequency brightness variation, grey levels.
    """

    ink: tuple[int, int, int] = (38, 34, 46)
    line_width: float = 3.0
    interior_weight: float = 0.75
    seam_weight: float = 0.55
    wobble: float = 0.7
    wobble_wavelength: float = 18.0
    stroke_length: tuple[float, float] = (45.0, 140.0)
    overlap: tuple[float, float] = (3.0, 10.0)
    double_stroke: float = 0.3
    fill_offset: float = 1.6
    paper: tuple[int, int, int] = (247, 244, 235)
    paper_grain: float = 2.0

    def __post_init__(self) -> None:
        for name in ("line_width", "wobble_wavelength"):
            if not getattr(self, name) > 0:
                raise InputError(f"expected a positive number, got {getattr(self, name)!r}",
                                 argument=name)
        for name in ("interior_weight", "seam_weight", "wobble", "fill_offset", "paper_grain"):
            if not getattr(self, name) >= 0:
                raise InputError(f"expected a non-negative number, got {getattr(self, name)!r}",
                                 argument=name)
        for name in ("stroke_length", "overlap"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi or (name == "stroke_length" and lo <= 0):
                raise InputError(f"expected a range 0 < lo <= hi, got {(lo, hi)}", argument=name)
        if not 0 <= self.double_stroke <= 1:
            raise InputError(f"expected a probability, got {self.double_stroke}",
                             argument="double_stroke")


@dataclass(frozen=True, eq=False)
class InkCurve:
    """One exact curve to ink.

    Parameters
    ----------
    points : (n, 2) float64
        Pixel positions (x right, y down), roughly evenly spaced.
    closed : bool
        Whether the curve joins back to its first point.
    weight : float
        Line width factor (1 for the outline).
    """

    points: np.ndarray
    closed: bool
    weight: float = 1.0


def resample_curve(points: np.ndarray, closed: bool, spacing: float) -> np.ndarray:
    """(m, 2) float64: points at uniform arc-length ``spacing`` along a polyline."""
    p = np.asarray(points, dtype=np.float64)
    q = np.vstack([p, p[:1]]) if closed else p
    seg = np.linalg.norm(np.diff(q, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    if total <= spacing:
        return p[[0, -1]] if not closed else p
    count = max(int(round(total / spacing)), 3)
    t = np.linspace(0.0, total, count, endpoint=not closed)
    return np.column_stack([np.interp(t, s, q[:, 0]), np.interp(t, s, q[:, 1])])


def _normals(points: np.ndarray, smooth: float, closed: bool) -> np.ndarray:
    mode = "wrap" if closed else "nearest"
    p = gaussian_filter1d(points, smooth, axis=0, mode=mode) if len(points) > 3 else points
    tangent = np.gradient(p, axis=0) if len(p) > 1 else np.array([[1.0, 0.0]])
    if closed and len(p) > 2:
        tangent = (np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)) / 2.0
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = tangent / np.maximum(norm, 1e-9)
    return np.column_stack([-tangent[:, 1], tangent[:, 0]])


def _smooth_noise(count: int, wavelength: float, rng: np.random.Generator) -> np.ndarray:
    """(count,) float64 unit-variance noise that changes over ``wavelength`` samples."""
    pad = int(3 * wavelength) + 2
    white = rng.normal(size=count + 2 * pad)
    smooth = gaussian_filter1d(white, max(wavelength / 2.0, 0.5), mode="nearest")[pad:pad + count]
    std = smooth.std() if count > 1 else 1.0
    return smooth / max(std, 1e-9) if count > 1 else smooth * 0.0


def _stroke_spans(count: int, closed: bool, spacing: float, style: SketchStyle, scale: float,
                  rng: np.random.Generator) -> list[np.ndarray]:
    """Index runs covering a curve of ``count`` samples with overlapping strokes."""
    total = count * spacing
    lo, hi = (v * scale for v in style.stroke_length)
    cuts = [0.0]
    while cuts[-1] < total:
        cuts.append(cuts[-1] + rng.uniform(lo, hi))
    if len(cuts) > 2 and total - cuts[-2] < 0.4 * lo:
        cuts.pop(-2)  # no stub at the end: the last stroke takes the remainder
    cuts[-1] = total
    spans = []
    o_lo, o_hi = (v * scale for v in style.overlap)
    for a, b in itertools.pairwise(cuts):
        a -= rng.uniform(o_lo, o_hi) / 2.0
        b += rng.uniform(o_lo, o_hi) / 2.0
        if not closed:
            a, b = max(a, 0.0), min(b, total - spacing)
        idx = np.arange(int(np.floor(a / spacing)), int(np.ceil(b / spacing)) + 1)
        idx = np.mod(idx, count) if closed else idx[(idx >= 0) & (idx < count)]
        if len(idx) >= 2:
            spans.append(idx)
    return spans


def _stroke_outline(points: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """(2 n, 2) polygon around a centre line with per-point widths."""
    normals = _normals(points, 1.0, closed=False)
    half = widths[:, None] / 2.0
    return np.vstack([points + normals * half, (points - normals * half)[::-1]])


def _fill(coverage: np.ndarray, polygon: np.ndarray) -> None:
    pts = np.round(polygon * (1 << _SHIFT)).astype(np.int32)
    cv2.fillPoly(coverage, [pts], 255, lineType=cv2.LINE_AA, shift=_SHIFT)


def _draw_stroke(coverage: np.ndarray, centre: np.ndarray, normals: np.ndarray, width: float,
                 style: SketchStyle, scale: float, rng: np.random.Generator,
                 spacing: float) -> None:
    n = len(centre)
    wander = style.wobble * scale * _smooth_noise(n, style.wobble_wavelength * scale / spacing,
                                                  rng)
    # A whole-stroke sideways drift as well: each stroke sits a little off its neighbours.
    wander += rng.normal(0.0, 0.35 * style.wobble * scale)
    # The pen lands and lifts a little off the line: a drift that grows over the ends.
    ends = np.clip(1.0 - np.minimum(np.arange(n), np.arange(n)[::-1]) * spacing / (8.0 * scale),
                   0.0, 1.0) ** 2
    flick = rng.normal(0.0, 0.8 * style.wobble * scale, size=2)
    wander += ends * np.where(np.arange(n) < n / 2, flick[0], flick[1])
    points = centre + normals * np.clip(wander, -1.4 * scale, 1.4 * scale)[:, None]
    t = np.linspace(0.0, 1.0, n)
    pressure = rng.uniform(0.8, 1.15)
    profile = 0.3 + 0.7 * np.sin(np.pi * t) ** 0.6  # swell in the middle, taper at both ends
    widths = np.maximum(width * pressure * profile, 0.45)
    _fill(coverage, _stroke_outline(points, widths))


def ink_curves(size: tuple[int, int], curves: Sequence[InkCurve], style: SketchStyle,
               scale: float, rng: np.random.Generator) -> np.ndarray:
    """Ink coverage of curves drawn as overlapping wobbly strokes.

    Parameters
    ----------
    size : (width, height)
    curves : sequence of InkCurve
    style : SketchStyle
    scale : float
        Figure height / 800 px.
    rng : numpy Generator

    Returns
    -------
    (height, width) uint8
        0 where no ink, 255 where fully inked (anti-aliased edges in between).
    """
    width, height = size
    coverage = np.zeros((height, width), dtype=np.uint8)
    spacing = max(scale, 0.5)
    for curve in curves:
        centre = resample_curve(curve.points, curve.closed, spacing)
        if len(centre) < 2:
            continue
        normals = _normals(centre, 3.0 / spacing, curve.closed)
        line = style.line_width * scale * curve.weight
        for span in _stroke_spans(len(centre), curve.closed, spacing, style, scale, rng):
            _draw_stroke(coverage, centre[span], normals[span], line, style, scale, rng,
                         spacing)
            if len(span) > 8 and rng.random() < style.double_stroke:
                k = len(span)
                a = int(rng.uniform(0.0, 0.4) * k)
                b = max(a + 4, int(rng.uniform(0.6, 1.0) * k))
                sub = span[a:b]
                _draw_stroke(coverage, centre[sub], normals[sub], 0.6 * line, style, scale,
                             rng, spacing)
    return coverage


def paper(size: tuple[int, int], style: SketchStyle, scale: float,
          rng: np.random.Generator) -> np.ndarray:
    """(height, width, 3) float32 paper colour in [0, 255] with faint blotchy grain.

    The grain is low-frequency (blurred noise), which keeps the sheet's PNG small.
    """
    width, height = size
    coarse = gaussian_filter(rng.normal(size=(height, width)), 6.0 * scale)
    coarse *= style.paper_grain / max(float(coarse.std()), 1e-9)
    base = np.asarray(style.paper, dtype=np.float32)
    return np.clip(base[None, None, :] + coarse[:, :, None].astype(np.float32), 0, 255)


def offset_fill(labels: np.ndarray, palette: np.ndarray, style: SketchStyle, scale: float,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Flat colour fill that registers loosely with the lines.

    Parameters
    ----------
    labels : (H, W) int
        Colour index per pixel, negative for no colour.
    palette : (K, 3) uint8
        RGB per colour index.
    style : SketchStyle
    scale : float
    rng : numpy Generator

    Returns
    -------
    colour : (H, W, 3) float32
    filled : (H, W) bool
    """
    filled = labels >= 0
    # Shrink a pixel, then shift: the fill leaves a sliver of paper on one side of a shape
    # and creeps under (or just past) the line on the other, like quick marker work.
    filled = cv2.erode(filled.view(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    angle = rng.uniform(0.0, 2.0 * np.pi)
    shift = style.fill_offset * scale * np.array([np.cos(angle), np.sin(angle)])
    m = np.float32([[1, 0, shift[0]], [0, 1, shift[1]]])
    h, w = labels.shape
    moved = cv2.warpAffine(np.where(filled, labels, -1).astype(np.float32), m, (w, h),
                           flags=cv2.INTER_NEAREST, borderValue=-1.0).astype(np.int64)
    filled = moved >= 0
    colour = np.zeros((h, w, 3), dtype=np.float32)
    colour[filled] = palette[moved[filled]]
    return colour, filled


def compose(paper_rgb: np.ndarray, colour: np.ndarray, filled: np.ndarray,
            coverage: np.ndarray, style: SketchStyle) -> np.ndarray:
    """(H, W, 3) uint8: fills multiplied into the paper, then the ink laid on top."""
    out = paper_rgb.copy()
    out[filled] = paper_rgb[filled] * colour[filled] / 255.0
    alpha = (coverage.astype(np.float32) / 255.0 * 0.96)[:, :, None]
    out = out * (1.0 - alpha) + np.asarray(style.ink, np.float32) * alpha
    return np.clip(np.round(out), 0, 255).astype(np.uint8)
