"""Bundled stroke styles: hand-drawn-looking stroke sets over a view's contour.

Four styles, as an animator might ink the same model sheet (the paper's figure 8):

- ``'long'``: long smooth strokes (80 to 150 px, four times the short ones) that end at the
  outline's corners, slightly overlapping. Not longer: synthesis moves strokes rigidly, and a
  rigid copy of more of the sheet's outline no longer follows a posed, bent body within 2 px,
  so longer captured strokes come out shorter (about 120 px at most);
- ``'short'``: short strokes, each overlapping the last by about a third of its length;
- ``'sketchy'``: stretches drawn in two or three slightly offset passes, like a pencil sketch;
- ``'line_art'``: the sheet's own line art vectorised (:mod:`sheetanim.strokes._line_art`).

The first three are generated from the contour: its corners cut it into runs, the runs into
strokes of randomised length, and each stroke wanders a little off the contour (smoothed noise)
and tapers in pressure at both ends. Lengths are for a figure 800 px tall and follow the
contour's height. Deterministic given the seed. The generators are hand-written.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import cKDTree

from sheetanim.errors import InputError
from sheetanim.strokes._capture import MAX_DISTANCE_PX, capture_strokes
from sheetanim.strokes._line_art import line_art_strokes, line_ink_mask
from sheetanim.strokes._sampling import resample_polyline
from sheetanim.strokes._stroke import Stroke, StrokeStyle
from sheetanim.strokes._synthesis import MIN_PART_SAMPLES

STYLE_NAMES = ("long", "short", "sketchy", "line_art")

LINE_ART_DISTANCE_PX = 2.5
"""Median distance from the centre-line contour beyond which a line-art stroke is a detail."""
#: ... or this share of the lines' width, when wider (felt pen).
LINE_ART_DISTANCE_SHARE = 0.3

LINE_ART_CORNER_DEG = 60.0
"""Turns sharper than this (over :data:`LINE_ART_CORNER_WINDOW_PX`) cut a line-art stroke."""

LINE_ART_CORNER_WINDOW_PX = 20.0
"""Length over which a line-art stroke's turn is measured for the corner cut."""

BREAK_PENALTIES = {"long": 1500.0, "line_art": 3000.0}
"""b_p (px^3, for a figure 800 px tall; scales with its cube) of the bundled styles whose
strokes are longer than the synthesis default gives: a 1-D search over b_p for the captured
median and mean stroke length on frames the tests do not use (walk 20, run 4, jump 15, dance
25 at 0, 25 and 45 degrees azimuth), fidelity and coverage kept >= 0.95 (w_b = 0.75). Output
strokes top out near 120 px whatever b_p: longer rigid copies miss a posed outline."""

LINE_ART_LONGEST_PX = 240.0
"""Line-art strokes longer than this are cut into equal pieces (synthesis places nothing as
long on a posed body; see :data:`BREAK_PENALTIES`)."""

DEFAULT_SPACING_PX = 5.0
"""Synthesis rate of the bundled styles, pixels (see benchmarks/bench_stroke_synthesis.py for
the quality and speed at 2 to 8 px)."""


@dataclass(frozen=True)
class GeneratedStyle:
    """How a generated style's strokes are laid (lengths in px at 800 px figure height).

    Parameters
    ----------
    length : (2,) float
        Range of a stroke's (a stretch's, when sketchy) length along the contour.
    overlap : (2,) float
        Range of how far a stroke runs past the start of the next.
    passes : (2,) int
        Range of passes per stretch (1, 1 for one stroke each).
    pass_offset : float
        Standard deviation of a pass's sideways offset from the contour.
    pass_jitter : float
        Standard deviation of where a pass starts and ends, along the contour.
    wobble : float
        Standard deviation of the slow sideways wander along a stroke.
    wobble_wavelength : float
        Length over which the wander changes direction.
    width : float
        Width at full pressure.
    taper : float
        Share of the stroke's length over which pressure rises at the start and falls at
        the end.
    colour : (4,) float
        RGBA in [0, 1].
    corner_angle_deg : float
        Turns of the contour sharper than this end strokes.
    """

    length: tuple[float, float]
    overlap: tuple[float, float]
    passes: tuple[int, int] = (1, 1)
    pass_offset: float = 0.0
    pass_jitter: float = 0.0
    wobble: float = 0.6
    wobble_wavelength: float = 40.0
    width: float = 3.0
    taper: float = 0.2
    colour: tuple[float, float, float, float] = (0.12, 0.11, 0.14, 1.0)
    corner_angle_deg: float = 60.0


GENERATED_STYLES = {
    # Long for a posed body: a rigid copy of a longer stretch of the sheet's outline no longer
    # follows a bent limb within 2 px (see BREAK_PENALTIES), so longer captured strokes could
    # only come out shorter (tests/test_frame_strokes.py shows it).
    "long": GeneratedStyle(length=(80.0, 150.0), overlap=(6.0, 14.0), wobble=0.7,
                           wobble_wavelength=60.0, width=3.2, taper=0.12),
    # Offsets stay within about a pixel of the outline: frames are judged (and look drawn
    # on the body) by how closely the strokes follow the boundary, at 2 px.
    "short": GeneratedStyle(length=(24.0, 44.0), overlap=(9.0, 15.0), pass_offset=0.35,
                            wobble=0.35, wobble_wavelength=20.0, width=2.6, taper=0.3),
    "sketchy": GeneratedStyle(length=(50.0, 100.0), overlap=(4.0, 10.0), passes=(2, 3),
                              pass_offset=0.55, pass_jitter=6.0, wobble=0.4,
                              wobble_wavelength=25.0, width=1.4, taper=0.25,
                              colour=(0.2, 0.19, 0.22, 0.85)),
}


def _smooth_noise(count: int, wavelength: float, rng: np.random.Generator) -> np.ndarray:
    """(count,) unit-variance noise that changes over ``wavelength`` samples."""
    sigma = max(wavelength / 4.0, 1.0)
    pad = int(3 * sigma) + 2
    noise = gaussian_filter1d(rng.normal(size=count + 2 * pad), sigma)[pad:pad + count]
    return noise / max(float(noise.std()), 1e-9) if count > 1 else noise


def _corners(loop: np.ndarray, angle_deg: float, window: int) -> np.ndarray:
    n = len(loop)
    idx = np.arange(n)
    u = loop - loop[(idx - window) % n]
    v = loop[(idx + window) % n] - loop
    cos = np.einsum("ij,ij->i", u, v) / np.maximum(
        np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-9)
    turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    out = [i for i in np.flatnonzero(turn > angle_deg)
           if turn[i] >= turn[(idx[i] + np.arange(-window, window + 1)) % n].max()]
    # Plateaus give neighbouring maxima: keep one per window.
    kept: list[int] = []
    for i in out:
        if not kept or i - kept[-1] > window:
            kept.append(int(i))
    if len(kept) > 1 and kept[0] + n - kept[-1] <= window:
        kept.pop()
    return np.array(kept, dtype=np.int64)


def _taper(count: int, taper: float) -> np.ndarray:
    t = np.linspace(0.0, 1.0, count)
    ramp = np.clip(np.minimum(t, 1.0 - t) / max(taper, 1e-6), 0.0, 1.0)
    return 0.25 + 0.75 * ramp * ramp * (3.0 - 2.0 * ramp)


def _span_stroke(loop: np.ndarray, normals: np.ndarray, start: float, stop: float,
                 offset: float, spec: GeneratedStyle, scale: float,
                 rng: np.random.Generator) -> Stroke | None:
    n = len(loop)
    idx = np.arange(int(np.floor(start)), int(np.ceil(stop)) + 1) % n
    if len(idx) < 3:
        return None
    wander = spec.wobble * scale * _smooth_noise(len(idx), spec.wobble_wavelength * scale, rng)
    # A pass sits off the line by a constant plus a slow tilt, as a hand drifts.
    tilt = rng.normal(0.0, spec.pass_offset * scale * 0.5) * np.linspace(-1.0, 1.0, len(idx))
    points = loop[idx] + normals[idx] * (offset + wander + tilt)[:, None]
    pressure = _taper(len(idx), spec.taper) * rng.uniform(0.85, 1.0)
    pressure = np.clip(pressure * (1.0 + 0.05 * _smooth_noise(len(idx), 15.0, rng)), 0.0, 1.0)
    return Stroke(points, pressure, spec.width * scale, spec.colour)


def generated_strokes(name: str, contour: np.ndarray, *, seed: int = 0,
                      scale: float | None = None) -> tuple[Stroke, ...]:
    """Strokes of a generated style (``'long'``, ``'short'``, ``'sketchy'``) over a contour.

    Parameters
    ----------
    name : str
    contour : (m, 2) float64
        Closed contour of the view, pixels.
    seed : int
    scale : float, optional
        Multiplies every length; default the contour's height / 800.

    Returns
    -------
    tuple of Stroke
        In drawing order along the contour.
    """
    if name not in GENERATED_STYLES:
        raise InputError(f"expected one of {', '.join(GENERATED_STYLES)}, got {name!r}",
                         argument="name")
    spec = GENERATED_STYLES[name]
    contour = np.asarray(contour, dtype=np.float64)
    loop = resample_polyline(contour, 1.0, closed=True)
    if scale is None:
        scale = max(float(np.ptp(contour[:, 1])) / 800.0, 0.05)
    if not (np.isfinite(scale) and scale > 0):
        raise InputError(f"expected a positive scale, got {scale!r}", argument="scale")
    # A hand follows the outline's shape, not its pixel steps.
    loop = gaussian_filter1d(loop, max(1.5, 3.0 * scale), axis=0, mode="wrap")
    rng = np.random.default_rng(seed)
    n = len(loop)
    tangent = np.roll(loop, -1, axis=0) - np.roll(loop, 1, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normals = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    corners = _corners(loop, spec.corner_angle_deg, max(3, int(round(6 * scale))))
    if not len(corners):
        corners = np.array([int(rng.integers(n))])
    bounds = np.concatenate([corners, [corners[0] + n]])
    strokes: list[Stroke] = []
    lo, hi = (v * scale for v in spec.length)
    for a, b in itertools.pairwise(bounds):
        run = float(b - a)
        count = max(1, int(round(run / (0.5 * (lo + hi)))))
        # Randomised cuts, each piece within the style's length range where the run allows.
        weights = rng.uniform(lo, hi, count)
        cuts = a + np.concatenate([[0.0], np.cumsum(weights) / weights.sum() * run])
        for s, e in itertools.pairwise(cuts):
            half = 0.5 * rng.uniform(*spec.overlap) * scale
            first, last = (s - half, e + half)
            passes = int(rng.integers(spec.passes[0], spec.passes[1] + 1))
            for _ in range(passes):
                jitter = spec.pass_jitter * scale
                p0 = first + (rng.normal(0.0, jitter) if jitter else 0.0)
                p1 = last + (rng.normal(0.0, jitter) if jitter else 0.0)
                offset = rng.normal(0.0, spec.pass_offset * scale) if spec.pass_offset else 0.0
                stroke = _span_stroke(loop, normals, p0, p1, offset, spec, scale, rng)
                if stroke is not None:
                    strokes.append(stroke)
    return tuple(strokes)


def style_strokes(name: str, contour: np.ndarray, *, seed: int = 0, scale: float | None = None,
                  ink: np.ndarray | None = None,
                  image: np.ndarray | None = None) -> tuple[Stroke, ...]:
    """Strokes of a bundled style.

    ``'line_art'`` vectorises the sheet's lines: ``ink`` when given, else the lines of ``image``
    (:func:`sheetanim.strokes._line_art.line_ink_mask`), both in the contour's pixel frame;
    strokes take their colours from ``image`` when given.
    """
    if name not in STYLE_NAMES:
        raise InputError(f"expected one of {', '.join(STYLE_NAMES)}, got {name!r}",
                         argument="name")
    if name == "line_art":
        if ink is None and image is None:
            raise InputError("the line_art style needs the sheet image or its ink mask",
                             argument="image")
        return line_art_strokes(line_ink_mask(image) if ink is None else ink, image=image)
    return generated_strokes(name, contour, seed=seed, scale=scale)


def line_centre_contour(strokes, contour: np.ndarray,
                        max_distance_px: float = MAX_DISTANCE_PX) -> np.ndarray:
    """The contour moved inward onto the centre of the sheet's outline strokes.

    The traced contour bounds the figure's mask, which includes the ink line and a pixel or
    two of growth, so the line art's centre lines run a few pixels inside it. Capturing them
    against the contour as it is would carry that inset into every frame (strokes inside the
    mesh silhouette); the median inset of the strokes near the contour is taken off first.

    Returns
    -------
    (k, 2) float64
        The closed contour, resampled at 1 px and offset along its normals.
    """
    loop = resample_polyline(np.asarray(contour, dtype=np.float64), 1.0, closed=True)
    points = [s.points for s in strokes]
    if not points:
        return loop
    distance, _ = cKDTree(loop).query(np.vstack(points))
    near = distance[distance <= max_distance_px]
    if len(near) < 10:
        return loop
    inset = float(np.median(near))
    smooth = gaussian_filter1d(loop, 3.0, axis=0, mode="wrap")
    tangent = np.roll(smooth, -1, axis=0) - np.roll(smooth, 1, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    candidates = [loop + inset * normal, loop - inset * normal]
    return min(candidates, key=lambda c: abs(_area(c)))


def _outline_runs(strokes, contour: np.ndarray, min_samples: int = 5,
                  shortest_px: float = 0.0,
                  near_px: float = LINE_ART_DISTANCE_PX) -> list[Stroke]:
    """Strokes cut to their runs along ``contour``.

    Strokes cut to their runs within ``near_px`` of ``contour``, the runs cut at corners
    (:func:`_cut_at_corners`, pieces under ``shortest_px`` dropped); strokes with no such run are
    kept whole (capture files them as details), and so are shorter ones inked about as wide as the
    median stroke that stand alone, a stroke width clear of every other stroke (a dot for an eye,
    not a crumb the vectorising leaves at a junction or a fleck of crayon grain).
    """
    tree = cKDTree(resample_polyline(contour, 1.0, closed=True))
    strokes = list(strokes)
    # A dot is inked about as boldly as the lines are (its skeleton is short, so its width
    # reads a little under theirs); thinner crumbs are texture (crayon grain).
    boldest_crumb = 0.75 * float(np.median([s.width for s in strokes])) if strokes else 0.0
    owner = np.concatenate([np.full(len(s.points), n) for n, s in enumerate(strokes)]) \
        if strokes else np.zeros(0, int)
    samples = cKDTree(np.vstack([s.points for s in strokes])) if strokes else None
    out: list[Stroke] = []
    for n, stroke in enumerate(strokes):
        near = tree.query(stroke.points)[0] <= near_px
        edges = np.flatnonzero(np.diff(np.concatenate([[0], near.view(np.int8), [0]])))
        runs = [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True)
                if b - a >= min_samples]
        if not runs and (stroke.length >= shortest_px
                         or (stroke.width >= boldest_crumb
                             and _stands_alone(n, stroke, samples, owner))):
            out.append(stroke)
        out += _cut_at_corners([Stroke(stroke.points[a:b], stroke.pressure[a:b], stroke.width,
                                       stroke.colour) for a, b in runs],
                               min_length_px=shortest_px)
    return out


def _over_figure(strokes, contour: np.ndarray, margin_px: float) -> list[Stroke]:
    """The strokes drawn over the figure ``contour`` bounds.

    Most of their samples inside it or within ``margin_px`` of it. The sheet's other view, its
    labels and any doodle beside the figure are no lines of this view (as details they would be
    pinned, far off, to the nearest point of the body).
    """
    loop = np.asarray(contour, dtype=np.float64)
    reach = int(np.ceil(max(margin_px, 1.0)))
    origin = np.floor(loop.min(axis=0)) - reach - 1
    size = np.ceil(loop.max(axis=0) - origin).astype(int) + reach + 2
    inside = np.zeros((size[1], size[0]), np.uint8)
    cv2.fillPoly(inside, [np.rint(loop - origin).astype(np.int32)], 1)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * reach + 1, 2 * reach + 1))
    inside = cv2.dilate(inside, kernel) > 0
    kept = []
    for stroke in strokes:
        cells = np.floor(stroke.points - origin).astype(int)
        within = ((cells >= 0) & (cells < size)).all(axis=1)
        hits = np.zeros(len(cells), bool)
        hits[within] = inside[cells[within, 1], cells[within, 0]]
        if hits.mean() >= 0.5:
            kept.append(stroke)
    return kept


def _line_width(strokes) -> float:
    """The drawn lines' width, pixels.

    The strokes' median width by length (the outline's long strokes count, not the crumbs of the
    vectorising).
    """
    if not strokes:
        return 0.0
    widths = np.array([s.width for s in strokes])
    lengths = np.array([s.length for s in strokes])
    order = np.argsort(widths)
    cumulative = np.cumsum(lengths[order])
    return float(widths[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def _stands_alone(n: int, stroke: Stroke, samples: cKDTree, owner: np.ndarray) -> bool:
    """No sample of another stroke within a stroke width of stroke ``n``'s samples."""
    hits = samples.query_ball_point(stroke.points, r=max(stroke.width, 1.0))
    return all((owner[h] == n).all() for h in hits)


def _cut_at_corners(strokes, angle_deg: float = LINE_ART_CORNER_DEG,
                    window_px: float = LINE_ART_CORNER_WINDOW_PX,
                    min_length_px: float = 0.0,
                    max_px: float = LINE_ART_LONGEST_PX) -> list[Stroke]:
    """Strokes cut at corners and into parts no longer than ``max_px``.

    Strokes cut where they turn by more than ``angle_deg`` over ``window_px``, pieces longer than
    ``max_px`` into equal parts; pieces shorter than ``min_length_px`` are dropped.

    Vectorising finds the corners of the drawn line itself (over a line width); a trace that
    runs round the neck, down the arm and back along the side still reads as one stroke, as no
    animator draws one. Over a longer window the rounded corners where an outline changes
    direction show, and the pieces are strokes an animator would have drawn.
    """
    out: list[Stroke] = []
    for stroke in strokes:
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(stroke.points, axis=0),
                                                              axis=1))])
        step = arc[-1] / max(len(arc) - 1, 1)
        k = max(2, int(round(window_px / max(step, 1e-9))))
        n = len(stroke.points)
        cuts = [0]
        if n > 2 * k + 1:
            idx = np.arange(n)
            p = stroke.points
            u = p - p[np.maximum(idx - k, 0)]
            v = p[np.minimum(idx + k, n - 1)] - p
            cos = np.einsum("ij,ij->i", u, v) / np.maximum(
                np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-9)
            turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
            turn[:k] = turn[-k:] = 0.0
            for i in np.flatnonzero(turn > angle_deg):
                if turn[i] >= turn[max(i - k, 0):i + k + 1].max() and i - cuts[-1] > k:
                    cuts.append(int(i))
        cuts.append(n - 1)
        cuts = [int(c) for a, b in itertools.pairwise(cuts)
                for c in np.linspace(a, b, int(np.ceil((arc[b] - arc[a]) / max_px)) + 1)[:-1]
                ] + [n - 1]
        for a, b in itertools.pairwise(cuts):
            if b > a and arc[b] - arc[a] >= min_length_px:
                out.append(Stroke(stroke.points[a:b + 1], stroke.pressure[a:b + 1],
                                  stroke.width, stroke.colour))
    return out


def _area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def bundled_style(name: str, contour: np.ndarray, *, seed: int = 0,
                  spacing: float = DEFAULT_SPACING_PX, scale: float | None = None,
                  ink: np.ndarray | None = None, image: np.ndarray | None = None) -> StrokeStyle:
    """A bundled style's strokes captured against ``contour`` (details split off).

    ``spacing`` is the synthesis rate (:func:`sheetanim.strokes.capture_strokes`); the
    line art is captured against :func:`line_centre_contour`, cut at corners and into pieces of
    at most :data:`LINE_ART_LONGEST_PX`. Styles in :data:`BREAK_PENALTIES` carry their b_p.
    """
    if scale is None:
        scale = max(float(np.ptp(np.asarray(contour, dtype=np.float64)[:, 1])) / 800.0, 0.05)
    strokes = style_strokes(name, contour, seed=seed, scale=scale, ink=ink, image=image)
    if name == "line_art":
        # Felt-pen lines are wide: their centres lie half a width inside the traced contour
        # and wander further off it than a pen's.
        width = _line_width(strokes)
        contour = line_centre_contour(strokes, contour,
                                      max_distance_px=max(MAX_DISTANCE_PX, width))
        # Inner lines that touch the outline (a collar, a sleeve) are details, not style:
        # outline strokes lie within a pixel or two of the centre-line contour, and a line
        # that runs on into the figure keeps only its stretch along the outline.
        # Specks shorter than one stroke part (junction crumbs of the vectorising) are no
        # stroke of the style.
        shortest = MIN_PART_SAMPLES * spacing
        near = max(LINE_ART_DISTANCE_PX, LINE_ART_DISTANCE_SHARE * width)
        style = capture_strokes(_outline_runs(_over_figure(strokes, contour, 2.0 * width),
                                              contour, shortest_px=shortest, near_px=near),
                                contour, spacing=spacing, max_distance_px=near)
    else:
        style = capture_strokes(strokes, contour, spacing=spacing)
    if name not in BREAK_PENALTIES:
        return style
    return dataclasses.replace(style, break_penalty=BREAK_PENALTIES[name] * scale ** 3)
