"""Redraw boundary curves with the animator's strokes (SheetAnim section 5.2, equations 3 to 9).

A boundary curve B (uniformly sampled at the style's spacing) is covered by a chain of parts
``B[a:b]`` (half-open: samples a .. b-1, ``b - a`` of them, as the paper's
``C_{i, j:(j+b-a)}`` and ``j* <= n_ik < j* + b - a`` imply). Each part is matched against
every window ``C_i[j : j + b - a]`` of every captured stroke's contour segment under the best
rigid motion (3); consecutive parts share ``O = round(O_avg)`` samples, each split costs the
break penalty ``b_p`` (4, 5); the chosen stroke is moved (6, 7) and optionally pushed toward the
boundary (8); the recursion (9) is solved by dynamic programming.

Interpretations of the paper (its plain text lost some formatting):

* (3) reads "arg min" but d is the minimum value (the residual) and (R, T) its arg min; the
  residual is the plain sum of squared point distances (not normalised by length), which keeps
  costs additive over the split in (5). Rotation only: reflections are not rigid motions.
* A window must lie inside one segment and hold at least two of the stroke's samples (else (7)
  yields no drawable stroke); parts have at least :data:`MIN_PART_SAMPLES` samples and more
  than O (so the chain moves forward: ``k - O > a`` in (4)); window lengths are bounded by the
  longest segment (or ``max_window``).
* Ties: (9) prefers the single stroke when ``d1 <= d2``; equal residuals go to the first
  stroke, then the first start j, in drawing order.
* (8) pushes each stroke sample by ``w_b (B[a + m] - C^ab[m])`` with ``m = n_ik - j*``, i.e.
  the displacement of the contour sample it was captured against (``w_c = 1 - w_b``).
* The recursion over intervals (a, b) is solved here as a 1-D dynamic programme over end
  points: ``D[e]`` is the least cost of covering ``B[0:e]`` by a chain,
  ``D[e] = min(d1(0, e), min_s D[s + O] + b_p + d1(s, e))``. Equivalent to (4), (5), (9) for
  ``d^{0n}``: unrolling the interval recursion, ``d^{ab}`` is the least cost over all chains
  of parts from a to b with consecutive overlaps O of (sum of d1) + (parts - 1) b_p, since
  joining a chain ending at k with one starting at ``k - O`` gives such a chain, and any such
  chain splits at its first part's end; every split point of any tree of splits of a chain
  lies strictly inside its interval. The minimum over chains is the same whether one splits
  first at the first part (this DP) or anywhere (the paper), so the costs agree; the
  reference module solves the interval recursion literally and the tests compare.
* Closed curves are cut at their sharpest turn and extended by O samples past the cut, so the
  closing seam overlaps like any other.

Speed (hand-written, no library does this): for one start s and one window the running sums
of coordinates, squared norms, dot and cross products grow by one term per extra sample, so
every window length of a placement costs O(1) (:mod:`sheetanim.rigid_fit` gives the closed
form). Placements are abandoned early, exactly: a window's residual is at least its first
L samples' residual plus a lower bound on the rest's, and a part costing more than some
cheaper cover of the same samples by a chain (found from windows already computed: starts
run from the end) is never in an optimal chain. See :func:`_window_costs`. On body
contours many placements stay competitive (straight-ish limbs match much of the contour), so
the pruning saves less than on random curves; the benchmark reports the time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from sheetanim.bone_curves import FrameCurves
from sheetanim.errors import InputError, SheetanimError
from sheetanim.rigid_fit import fit_rigid
from sheetanim.strokes import Stroke, StrokeStyle

MIN_PART_SAMPLES = 3
"""Fewest boundary samples one stroke may replace (two points always fit rigidly, ~0 cost)."""

DEFAULT_BREAK_PENALTY = 60.0
"""b_p in px^2 (the unit of the summed squared residual)."""

DEFAULT_PUSH_WEIGHT_BOUNDARY = 0.5
"""w_b of equation (8)."""

_PRUNE_MARGIN = 1e-9  # relative: never discard a placement over a rounding-level difference
_FIRST_PART_SPAN = 8  # first-part lengths tried when bounding a two-part cover


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Strokes replacing one boundary curve.

    Parameters
    ----------
    strokes : tuple of Stroke
        Output strokes in order along the boundary.
    pieces : list of (int, int, int, int)
        ``(a, b, i*, j*)`` per stroke: boundary samples ``a .. b-1`` (indices modulo the
        curve's length for a closed curve), the captured stroke index and the start of its
        contour window.
    cost : float
        ``d^{0n}``: summed residuals (px^2) plus ``b_p`` per split.
    """

    strokes: tuple[Stroke, ...]
    pieces: list[tuple[int, int, int, int]]
    cost: float


@dataclass(frozen=True, eq=False)
class SynthesisTables:
    """A style's captured segments flattened for the kernels (build once per style).

    Parameters
    ----------
    segment_points : (P, 2) float64
        Every stroke's contour segment C_i, concatenated in drawing order.
    segment_offsets : (S + 1,) int64
        C_i is ``segment_points[segment_offsets[i]:segment_offsets[i + 1]]``.
    sample_counts : (P + S,) int64
        Per stroke, ``L_i + 1`` prefix counts: how many of its samples have n_ij < t.
    overlap : int
        O = round(O_avg), samples.
    longest : int
        Longest segment, samples.
    """

    segment_points: np.ndarray
    segment_offsets: np.ndarray
    sample_counts: np.ndarray
    overlap: int
    longest: int

    @classmethod
    def from_style(cls, style: StrokeStyle) -> SynthesisTables:
        if not isinstance(style, StrokeStyle):
            raise InputError(f"expected a StrokeStyle, got {type(style).__name__}",
                             argument="style")
        if not style.strokes:
            raise InputError("the style has no captured strokes to synthesize with",
                             argument="style")
        segments = [style.segment(s) for s in style.strokes]
        lengths = np.array([len(s) for s in segments], dtype=np.int64)
        counts = [np.concatenate([[0], np.cumsum(np.bincount(s.sample_indices,
                                                             minlength=s.segment_length))])
                  for s in style.strokes]
        overlap = int(round(style.average_overlap))
        if not (np.isfinite(style.average_overlap) and overlap >= 0):
            raise InputError(f"expected a non-negative average overlap, got "
                             f"{style.average_overlap}", argument="style")
        return cls(np.ascontiguousarray(np.concatenate(segments)),
                   np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
                   np.concatenate(counts).astype(np.int64), overlap, int(lengths.max()))


def min_part_samples(overlap: int) -> int:
    """Fewest samples of one part: at least :data:`MIN_PART_SAMPLES`, and more than O."""
    return max(MIN_PART_SAMPLES, overlap + 1)


def check_options(boundary, style: StrokeStyle, break_penalty: float,
                  push_weight_boundary: float, max_window: int | None,
                  tables: SynthesisTables | None = None) -> tuple[np.ndarray, SynthesisTables,
                                                                 int]:
    """Validate the arguments shared by the fast and reference synthesis.

    Returns the boundary as (n, 2) float64, the style tables and the window bound W.
    """
    b = np.asarray(boundary, dtype=np.float64)
    if b.ndim != 2 or b.shape[1:] != (2,):
        raise InputError(f"expected (n, 2) boundary samples, got {b.shape}",
                         argument="boundary")
    if not np.all(np.isfinite(b)):
        raise InputError("expected finite boundary samples, found NaN or infinity",
                         argument="boundary")
    tables = tables if tables is not None else SynthesisTables.from_style(style)
    if not (np.isfinite(break_penalty) and break_penalty >= 0):
        raise InputError(f"expected a non-negative break penalty, got {break_penalty}",
                         argument="break_penalty")
    if not (0.0 <= push_weight_boundary <= 1.0):
        raise InputError(f"expected w_b in [0, 1], got {push_weight_boundary}",
                         argument="push_weight_boundary")
    lmin = min_part_samples(tables.overlap)
    window = tables.longest if max_window is None else min(int(max_window), tables.longest)
    if window < lmin:
        raise InputError(f"expected windows of at least {lmin} samples, got {window}",
                         argument="max_window")
    if len(b) < lmin:
        raise InputError(f"expected a boundary of at least {lmin} samples (one stroke part "
                         f"with overlap {tables.overlap}), got {len(b)}", argument="boundary")
    return np.ascontiguousarray(b), tables, window


def open_at_sharpest_turn(boundary: np.ndarray, overlap: int) -> tuple[np.ndarray, int]:
    """A closed curve cut at its sharpest turn, with ``overlap`` samples repeated at the end.

    Returns the open samples and the cut index (output sample t is input ``(t + cut) % n``).
    """
    n = len(boundary)
    before = boundary - np.roll(boundary, 1, axis=0)
    after = np.roll(boundary, -1, axis=0) - boundary
    turn = np.abs(np.arctan2(before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0],
                             np.sum(before * after, axis=1)))
    cut = int(np.argmax(turn))
    order = (cut + np.arange(n + min(overlap, n - 1))) % n
    return boundary[order], cut


def piece_stroke(boundary: np.ndarray, style: StrokeStyle, a: int, b: int, i: int, j: int,
                 push_weight_boundary: float, smoothing: bool) -> Stroke:
    """Equations (6) to (8): stroke i moved onto ``boundary[a:b]`` via its window at j."""
    captured = style.strokes[i]
    window = style.segment(captured)[j:j + b - a]
    target = boundary[a:b]
    fit = fit_rigid(window, target)
    keep = (captured.sample_indices >= j) & (captured.sample_indices < j + b - a)
    points = fit.apply(captured.stroke.points[keep])
    if smoothing and push_weight_boundary > 0:
        m = captured.sample_indices[keep] - j
        points = points + push_weight_boundary * (target[m] - fit.apply(window[m]))
    source = captured.stroke
    return Stroke(points, source.pressure[keep], source.width, source.colour)


def build_result(boundary: np.ndarray, style: StrokeStyle, pieces, cost: float,
                 push_weight_boundary: float, smoothing: bool, cut: int | None) -> SynthesisResult:
    """Strokes for chosen pieces (indices into ``boundary``), re-indexed past a cut."""
    strokes = tuple(piece_stroke(boundary, style, a, b, i, j, push_weight_boundary, smoothing)
                    for a, b, i, j in pieces)
    if cut is not None:
        pieces = [(a + cut, b + cut, i, j) for a, b, i, j in pieces]
    return SynthesisResult(strokes, [tuple(int(v) for v in p) for p in pieces], float(cost))


@numba.njit(cache=True, nogil=True, inline="always")
def _grow(b, s, seg, g0, g1, counts, c0, lmax, lmin, best, arg, reached, dropped, need):
    """Residuals of one placement (its window starts at segment sample g0; the segment ends
    before g1; its sample counts start at c0) for every length from boundary start s.

    Keeps the best valid window per length in ``best``/``arg`` and the least residual of any
    window per length in ``reached``. Stops once the residual exceeds ``need[length]`` (no
    longer window of this placement can be useful), noting the residual in ``dropped``.
    """
    sbx = sby = scx = scy = sq = dot = cross = 0.0
    top = min(lmax, g1 - g0)
    # Coordinates relative to each window's first point: the residual is translation
    # invariant, and small numbers keep the raw-sum formula's cancellation harmless.
    obx, oby, ocx, ocy = b[s, 0], b[s, 1], seg[g0, 0], seg[g0, 1]
    for length in range(1, top + 1):
        bx, by = b[s + length - 1, 0] - obx, b[s + length - 1, 1] - oby
        cx, cy = seg[g0 + length - 1, 0] - ocx, seg[g0 + length - 1, 1] - ocy
        sbx += bx
        sby += by
        scx += cx
        scy += cy
        sq += bx * bx + by * by + cx * cx + cy * cy
        dot += cx * bx + cy * by
        cross += cx * by - cy * bx
        if length < lmin:
            continue
        inv = 1.0 / length
        d = dot - (scx * sbx + scy * sby) * inv
        x = cross - (scx * sby - scy * sbx) * inv
        r = (sq - (sbx * sbx + sby * sby + scx * scx + scy * scy) * inv
             - 2.0 * np.sqrt(d * d + x * x))
        if r < 0.0:
            r = 0.0
        if r < reached[length]:
            reached[length] = r
        if counts[c0 + length] - counts[c0] >= 2:
            old = best[s, length]
            if r < old or (r == old and g0 < arg[s, length]):
                best[s, length] = r
                arg[s, length] = g0
        if r > need[length]:
            if r < dropped[length]:
                dropped[length] = r
            return


@numba.njit(cache=True, nogil=True)
def _window_costs(b, seg, offsets, counts, window, lmin, overlap, penalty, prune):
    """d1 of equation (3) for every part ``b[s:s+length]``: ``best[s, length]`` and the
    segment sample ``arg[s, length]`` its best window starts at.

    Exact pruning (hand-written; see the module docstring). Starts run from the end. For a
    placement grown to length L with residual r, any longer window L' has residual at least
    ``r + low[s + L, L' - L]`` (one motion for the whole window is no better than the best
    motion of each half), where ``low`` bounds every window's residual from below. A part
    is useless when it costs more than ``split[L']``: a first part (from a few seed
    placements), b_p and the cheapest known chain ``chain`` over the rest of its samples. So
    the placement stops when ``r > max_{L'} split[L'] - low[s + L, L' - L]``. Entries of
    ``best`` then may keep a larger value only for useless parts, which the chain never
    picks (the cheaper cover is available to it), so the chain and its cost are exact.
    """
    n = b.shape[0]
    strokes = offsets.shape[0] - 1
    best = np.full((n, window + 1), np.inf)
    arg = np.full((n, window + 1), -1, np.int64)
    low = np.zeros((n + 1, window + 1))
    chain = np.full((n + 1, window + 1), np.inf)
    stroke_of = np.empty(seg.shape[0], np.int64)
    for i in range(strokes):
        stroke_of[offsets[i]:offsets[i + 1]] = i
    unlimited = np.full(window + 1, np.inf)
    need = np.empty(window + 1)
    split = np.empty(window + 1)
    reached = np.empty(window + 1)
    dropped = np.empty(window + 1)
    for s in range(n - 1, -1, -1):
        lmax = min(window, n - s)
        if lmax < lmin:
            continue
        reached[:] = np.inf
        dropped[:] = np.inf
        limit = unlimited
        if prune and s + 1 < n:
            last = -1
            for length in range(lmin, window + 1):
                g = arg[s + 1, length] - 1
                if g < 0 or g == last or stroke_of[g] != stroke_of[g + 1]:
                    continue
                last = g
                i = stroke_of[g]
                _grow(b, s, seg, g, offsets[i + 1], counts, g + i, lmax, lmin, best, arg,
                      reached, dropped, unlimited)
            split[:] = np.inf
            for first in range(lmin, min(lmax - 1, lmin + _FIRST_PART_SPAN) + 1):
                c1 = best[s, first]
                if c1 == np.inf:
                    continue
                s2 = s + first - overlap
                for length in range(first + 1, lmax + 1):
                    second = length - first + overlap
                    if second < lmin:
                        continue
                    c = c1 + chain[s2, second] + penalty
                    if c < split[length]:
                        split[length] = c
            for length in range(lmin, lmax):
                m = -np.inf
                for longer in range(length + 1, lmax + 1):
                    v = split[longer] - low[s + length, longer - length]
                    if v > m:
                        m = v
                need[length] = m + _PRUNE_MARGIN * (1.0 + abs(m))
            need[lmax] = np.inf
            limit = need
        for i in range(strokes):
            g1 = offsets[i + 1]
            for g0 in range(offsets[i], g1 - lmin + 1):
                _grow(b, s, seg, g0, g1, counts, g0 + i, lmax, lmin, best, arg, reached,
                      dropped, limit)
        # A placement dropped at L0 with residual r0 reaches at least r0 + low[s + L0, .].
        for length in range(lmin, lmax + 1):
            v = reached[length]
            for at in range(lmin, length):
                if dropped[at] < np.inf:
                    v = min(v, dropped[at] + low[s + at, length - at])
            low[s, length] = v
        # chain[s, length]: an upper bound on the cheapest chain covering b[s:s+length].
        for length in range(lmin, lmax + 1):
            v = best[s, length]
            for first in range(lmin, length):
                if best[s, first] < np.inf:
                    v = min(v, best[s, first] + penalty
                            + chain[s + first - overlap, length - first + overlap])
            chain[s, length] = v
        for length in range(lmax + 1, window + 1):
            low[s, length] = np.inf  # no such window starts here
    return best, arg, stroke_of


@numba.njit(cache=True, nogil=True)
def _chain(best, window, lmin, overlap, penalty):
    """``D[e]``: least cost of a chain covering ``b[0:e]``; ``start[e]``: its last part's
    start (see the module docstring for why this equals the paper's interval recursion)."""
    n = best.shape[0]
    cost = np.full(n + 1, np.inf)
    start = np.full(n + 1, -1, np.int64)
    for e in range(lmin, n + 1):
        if e <= window and best[0, e] < np.inf:
            cost[e] = best[0, e]
            start[e] = 0
        for s in range(max(1, e - window), e - lmin + 1):
            prev = cost[s + overlap]
            if prev == np.inf:
                continue
            c = prev + penalty + best[s, e - s]
            if c < cost[e]:
                cost[e] = c
                start[e] = s
    return cost, start


def best_pieces(boundary: np.ndarray, tables: SynthesisTables, window: int,
                break_penalty: float, *, prune: bool = True
                ) -> tuple[list[tuple[int, int, int, int]], float]:
    """The optimal chain of parts of an open ``boundary`` and its cost (equations 3 to 5, 9).

    Raises SheetanimError when no chain covers the boundary (no window holds two samples).
    """
    lmin = min_part_samples(tables.overlap)
    best, arg, stroke_of = _window_costs(boundary, tables.segment_points,
                                         tables.segment_offsets, tables.sample_counts, window,
                                         lmin, tables.overlap, float(break_penalty), prune)
    cost, start = _chain(best, window, lmin, tables.overlap, float(break_penalty))
    n = len(boundary)
    if not np.isfinite(cost[n]):
        raise SheetanimError(f"no chain of captured strokes covers this {n}-sample boundary")
    pieces = []
    e = n
    while True:
        s = int(start[e])
        g = int(arg[s, e - s])
        i = int(stroke_of[g])
        pieces.append((s, e, i, g - int(tables.segment_offsets[i])))
        if s == 0:
            break
        e = s + tables.overlap
    return pieces[::-1], float(cost[n])


def synthesize_curve(boundary: np.ndarray, style: StrokeStyle, *,
                     break_penalty: float = DEFAULT_BREAK_PENALTY,
                     push_weight_boundary: float = DEFAULT_PUSH_WEIGHT_BOUNDARY,
                     smoothing: bool = True, closed: bool = False,
                     max_window: int | None = None,
                     tables: SynthesisTables | None = None) -> SynthesisResult:
    """Redraw one boundary curve with the style's strokes (equations 3 to 9).

    Parameters
    ----------
    boundary : (n, 2) float64
        Boundary samples, uniformly spaced at ``style.spacing``, oriented like the style's
        contour (the body on the same side).
    style : StrokeStyle
    break_penalty : float
        b_p of equation (5), px^2.
    push_weight_boundary : float
        w_b of equation (8) in [0, 1]; w_c = 1 - w_b.
    smoothing : bool
        Apply equation (8); off, strokes are only moved rigidly (7).
    closed : bool
        The last sample joins the first.
    max_window : int, optional
        Longest part, samples; default and upper bound the longest captured segment.
    tables : SynthesisTables, optional
        ``SynthesisTables.from_style(style)``, to reuse across curves.

    Returns
    -------
    SynthesisResult
    """
    b, tables, window = check_options(boundary, style, break_penalty, push_weight_boundary,
                                      max_window, tables)
    cut = None
    if closed:
        b, cut = open_at_sharpest_turn(b, tables.overlap)
    pieces, cost = best_pieces(b, tables, window, break_penalty)
    return build_result(b, style, pieces, cost, push_weight_boundary, smoothing, cut)


def resample_curve(points: np.ndarray, spacing: float, closed: bool) -> np.ndarray:
    """(k, 2) float64 samples at uniform arc length ``spacing`` (a closed curve's closing
    segment included, its first point not repeated)."""
    p = np.asarray(points, dtype=np.float64)
    if closed:
        p = np.vstack([p, p[:1]])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    count = max(int(round(arc[-1] / spacing)), 1)
    if closed:
        at = np.arange(count) * (arc[-1] / count)
    else:
        at = np.linspace(0.0, arc[-1], count + 1)
    return np.stack([np.interp(at, arc, p[:, 0]), np.interp(at, arc, p[:, 1])], axis=1)


def _counter_clockwise_on_screen(points: np.ndarray) -> bool:
    x, y = points[:, 0], points[:, 1]
    return float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) < 0  # y-down shoelace


def frame_boundaries(curves: FrameCurves, style: StrokeStyle) -> list[tuple[np.ndarray, bool]]:
    """``(boundary, closed)`` per curve of the frame that one part can cover, ready for
    :func:`synthesize_curve`: resampled at ``style.spacing`` and oriented like the contour.

    :func:`~sheetanim.bone_curves.extract_bone_curves` traces each bone's region on the
    curve's left as seen on screen (counter-clockwise), so curves are reversed when the
    style's contour runs the other way.
    """
    if not isinstance(curves, FrameCurves):
        raise InputError(f"expected FrameCurves, got {type(curves).__name__}",
                         argument="curves")
    reverse = not _counter_clockwise_on_screen(style.contour)
    lmin = min_part_samples(int(round(style.average_overlap)))
    out = []
    for curve in curves:
        b = resample_curve(curve.points, style.spacing, curve.closed)
        if len(b) >= lmin:
            out.append((np.ascontiguousarray(b[::-1]) if reverse else b, curve.closed))
    return out


def synthesize_frame(curves: FrameCurves, style: StrokeStyle, **options) -> tuple[Stroke, ...]:
    """Strokes for every boundary curve of a frame (see :func:`frame_boundaries`), in curve
    order; curves too short for one part are skipped. ``options`` go to
    :func:`synthesize_curve`."""
    tables = options.pop("tables", None) or SynthesisTables.from_style(style)
    out: list[Stroke] = []
    for boundary, closed in frame_boundaries(curves, style):
        out.extend(synthesize_curve(boundary, style, closed=closed, tables=tables,
                                    **options).strokes)
    return tuple(out)
