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
* A window must lie inside one segment, hold at least two of the stroke's samples (else (7)
  yields no drawable stroke) and have stroke samples at its first and last contour sample
  (else the stroke (7) is shorter than the part it replaces and leaves a gap); parts have at
  least :data:`MIN_PART_SAMPLES` samples and more than O (so the chain moves forward:
  ``k - O > a`` in (4)); window lengths are bounded by the longest segment (or
  ``max_window``).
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

Speed (hand-written, no library does this): a segment is a run of contour samples, so every
window is fitted once per contour start (:class:`ContourWindows`; strokes drawn in several
passes share most windows), and ties between identical windows go to the first placement in
drawing order, as in the reference. For one start s and one window the running sums of
coordinates, squared norms, dot and cross products grow by one term per extra sample, so
every window length of a placement costs O(1) (:mod:`sheetanim.strokes._rigid_fit` gives the closed
form). Windows are dropped early, exactly: a longer part's residual is at least its first
samples' residual, and a part costing more than a chain of parts over the same samples is
never in an optimal chain (starts run from the end, so those chains are known). See
:func:`sheetanim.strokes._synthesis_kernels.window_costs`. On body contours many windows stay
competitive for 10 to 20 samples (straight-ish limbs match much of the contour), so pruning
saves little; the kernel instead makes each (window, length) update cheap (a vectorised loop
with no square roots, exact residuals only for windows that may be the least; see
:mod:`sheetanim.strokes._synthesis_kernels`). The benchmark reports the time. Curves of a frame
run on threads (the kernels release the GIL); one curve's starts depend on each other and run
on one thread.
"""

from __future__ import annotations

import os
import weakref
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim.errors import InputError, SheetanimError
from sheetanim.render import FrameCurves
from sheetanim.strokes._stroke import Stroke, StrokeStyle
from sheetanim.strokes._synthesis_kernels import (
    chain_costs,
    contour_windows,
    place_strokes,
    window_costs,
)

MIN_PART_SAMPLES = 3
"""Fewest boundary samples one stroke may replace (two points always fit rigidly, ~0 cost)."""

DEFAULT_BREAK_PENALTY = 120.0
"""b_p as a squared distance integrated along the curve, px^3 (see :func:`sample_penalty`)."""

DEFAULT_PUSH_WEIGHT_BOUNDARY = 0.75
"""w_b of equation (8): strokes keep a quarter of their misfit to the boundary (at 0.5 the long
styles' strokes, long rigid copies, leave the posed outline by more than 2 px)."""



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
        ``d^{0n}`` times the spacing: summed residuals (px^2) times the spacing, plus ``b_p``
        per split (px^3, see :func:`sample_penalty`).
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
    contour_points : (m, 2) float64
        The style's contour.
    segment_starts : (S,) int64
        Contour sample each segment starts at.
    stroke_points : (N, 2) float64
        Every captured stroke's samples s_ij, concatenated in drawing order.
    stroke_pressure, stroke_positions : (N,) float64
        Their pressures and fractional contour positions
        (:attr:`sheetanim.strokes._stroke.CapturedStroke.sample_positions`).
    stroke_indices : (N,) int64
        Their contour indices n_ij.
    stroke_offsets : (S + 1,) int64
        Stroke i's samples are ``stroke_offsets[i]:stroke_offsets[i + 1]``.
    """

    segment_points: np.ndarray
    segment_offsets: np.ndarray
    sample_counts: np.ndarray
    overlap: int
    longest: int
    contour_points: np.ndarray
    segment_starts: np.ndarray
    stroke_points: np.ndarray
    stroke_pressure: np.ndarray
    stroke_positions: np.ndarray
    stroke_indices: np.ndarray
    stroke_offsets: np.ndarray

    @property
    def contour_samples(self) -> int:
        """m, samples on the style's contour."""
        return len(self.contour_points)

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
        strokes = style.strokes
        return cls(
            segment_points=np.ascontiguousarray(np.concatenate(segments)),
            segment_offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
            sample_counts=np.concatenate(counts).astype(np.int64),
            overlap=overlap,
            longest=int(lengths.max()),
            contour_points=np.ascontiguousarray(style.contour, dtype=np.float64),
            segment_starts=np.array([s.segment_start for s in strokes], dtype=np.int64),
            stroke_points=np.concatenate([s.stroke.points for s in strokes]),
            stroke_pressure=np.concatenate([s.stroke.pressure for s in strokes]),
            stroke_positions=np.concatenate([s.sample_positions for s in strokes]),
            stroke_indices=np.concatenate([s.sample_indices for s in strokes]).astype(np.int64),
            stroke_offsets=np.concatenate(
                [[0], np.cumsum([len(s.sample_indices) for s in strokes])]).astype(np.int64),
        )

    @cached_property
    def stroke_of(self) -> np.ndarray:
        """(P,) int64: the captured stroke each segment sample belongs to."""
        return np.repeat(np.arange(len(self.segment_offsets) - 1),
                         np.diff(self.segment_offsets))

    @cached_property
    def contour_windows(self) -> ContourWindows:
        """The windows of every segment, listed once per contour start (built once)."""
        return ContourWindows.from_tables(self)


# Each style's tables, built on first use and dropped with the style.
_TABLES: weakref.WeakKeyDictionary[StrokeStyle, SynthesisTables] = weakref.WeakKeyDictionary()


def synthesis_tables(style: StrokeStyle) -> SynthesisTables:
    """The :class:`SynthesisTables` of ``style``, built once per style.

    Parameters
    ----------
    style : StrokeStyle
        A style with captured strokes.

    Returns
    -------
    SynthesisTables
        The same object on every call while ``style`` lives.
    """
    tables = _TABLES.get(style)
    if tables is None:
        tables = _TABLES[style] = SynthesisTables.from_style(style)
    return tables


@dataclass(frozen=True, eq=False)
class ContourWindows:
    """Every usable window, keyed by where it starts on the contour and its length.

    A segment C_i is a run of the style's contour samples, so windows of different strokes
    that start at the same contour sample are the same points and fit every part equally
    well (strokes drawn in several passes share most of them); the kernel fits each contour
    window once. Of the placements ``(i, j)`` a window stands for, the first in drawing
    order that may replace a part (:func:`window_usable`) is the one (3) chooses.

    Columns are contour starts in decreasing reach (``order``), so the windows that reach a
    length are a prefix of the columns and the kernel's loops skip the rest.

    Parameters
    ----------
    order : (m,) int64
        Contour start of each column.
    steps_x, steps_y : (longest + 1, m) float64
        Per length L, the window's L-th sample relative to its first.
    sum_x, sum_y : (longest + 1, m) float64
        Per length L, the window's coordinate sums, relative to its first sample (small
        numbers: the raw-sum formulas' cancellation stays harmless).
    moment : (longest + 1, m) float64
        Its centred second moment where some placement may use it, else ``inf``.
    fit_moment : (longest + 1, m) float64
        The same wherever the window lies inside some segment, usable or not (a lower bound
        on longer usable windows' residuals comes from it), else ``inf``.
    placement : (longest + 1, m) int64
        First usable placement: global segment sample ``g`` (``segment_offsets[i] + j``),
        -1 where none.
    reach : (m,) int64
        Longest window from the column's start inside some segment (non-increasing).
    alive : (longest + 2,) int64
        Per length L, how many columns reach it (``reach >= L``).
    column : (m,) int64
        Column of each contour start (the inverse of ``order``).
    """

    order: np.ndarray
    steps_x: np.ndarray
    steps_y: np.ndarray
    sum_x: np.ndarray
    sum_y: np.ndarray
    moment: np.ndarray
    fit_moment: np.ndarray
    placement: np.ndarray
    reach: np.ndarray
    alive: np.ndarray
    column: np.ndarray

    @classmethod
    def from_tables(cls, tables: SynthesisTables) -> ContourWindows:
        m = int(tables.contour_samples)
        window = int(tables.longest)
        starts = np.asarray(tables.segment_starts, dtype=np.int64)
        relative, sx, sy, moment, fit, placement, reach = contour_windows(
            tables.contour_points, m, starts, tables.segment_offsets, tables.sample_counts,
            window)
        order = np.argsort(-reach, kind="stable")
        lengths = np.arange(window + 1)[:, None]
        ends = np.maximum(order[None, :] + lengths - 1, 0)
        steps_x = relative[ends, 0] - relative[order, 0][None, :]
        steps_y = relative[ends, 1] - relative[order, 1][None, :]
        steps_x[0] = steps_y[0] = 0.0
        alive = np.array([np.count_nonzero(reach >= length) for length in range(window + 2)],
                         dtype=np.int64)
        columns = [np.ascontiguousarray(a[:, order]) for a in (sx, sy, moment, fit, placement)]
        return cls(order, np.ascontiguousarray(steps_x), np.ascontiguousarray(steps_y),
                   *columns, np.ascontiguousarray(reach[order]), alive, np.argsort(order))


def sample_penalty(break_penalty: float, spacing: float) -> float:
    """b_p in the unit of (3)'s residual, a sum of squared distances over samples (px^2).

    The residual times the spacing approximates the squared distance integrated along the
    curve, so b_p is given in px^3 and divided by the spacing here: a split then costs the same
    misfit at every sampling rate, and the chosen strokes do not depend on the rate.
    """
    return float(break_penalty) / float(spacing)


def window_usable(sample_indices: np.ndarray, j: int, length: int) -> bool:
    """Whether window ``C_i[j : j + length]`` may replace a part.

    It holds at least two of the stroke's samples, some of them at its first and at its last contour
    sample.
    """
    inside = (sample_indices >= j) & (sample_indices < j + length)
    return bool(np.count_nonzero(inside) >= 2 and np.any(sample_indices == j)
                and np.any(sample_indices == j + length - 1))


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
    if tables is None:
        if not isinstance(style, StrokeStyle):
            raise InputError(f"expected a StrokeStyle, got {type(style).__name__}",
                             argument="style")
        tables = synthesis_tables(style)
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


def build_result(boundary: np.ndarray, style: StrokeStyle, pieces, cost: float,
                 push_weight_boundary: float, smoothing: bool, cut: int | None) -> SynthesisResult:
    """Strokes for chosen pieces (indices into ``boundary``), re-indexed past a cut.

    ``cost`` in the residual's unit (px^2), reported times the spacing.

    Equations (6) to (8) run in :func:`sheetanim.strokes._synthesis_kernels.place_strokes`
    (the rigid fit is :func:`sheetanim.strokes._rigid_fit.fit_rigid`'s closed form, inlined: it runs
    once per output stroke and its validation would cost more than the fit).
    """
    tables = synthesis_tables(style)
    chosen = np.array(pieces, dtype=np.int64).reshape(-1, 4)
    points, kept, ends = place_strokes(
        boundary, chosen, tables.segment_points, tables.segment_offsets, tables.stroke_points,
        tables.stroke_indices, tables.stroke_positions, tables.stroke_offsets,
        float(push_weight_boundary), bool(smoothing))
    pressure = tables.stroke_pressure[kept]
    starts = [0, *ends[:-1].tolist()]
    # Rigid motions and the push of checked samples: finite, so the checks are skipped.
    strokes = tuple(style.strokes[i].stroke.with_samples(points[s:e], pressure[s:e])
                    for (_, _, i, _), s, e in zip(pieces, starts, ends.tolist(), strict=True))
    if cut is not None:
        pieces = [(a + cut, b + cut, i, j) for a, b, i, j in pieces]
    return SynthesisResult(strokes, [tuple(int(v) for v in p) for p in pieces],
                           float(cost) * style.spacing)


def best_pieces(boundary: np.ndarray, tables: SynthesisTables, window: int,
                break_penalty: float) -> tuple[list[tuple[int, int, int, int]], float]:
    """The optimal chain of parts of an open ``boundary`` and its cost.

    (equations 3 to 5, 9); ``break_penalty`` in the residual's unit (:func:`sample_penalty`).

    Parts left out by the kernel's pruning
    (:func:`sheetanim.strokes._synthesis_kernels.window_costs`) cost more than a chain over the
    same samples, so every chain through one is beaten by a chain without it: the
    least cost and the chosen pieces are those of the full tables. One curve's starts depend
    on each other and run on one thread (:func:`synthesize_curves` spreads curves over
    threads).

    Raises SheetanimError when no chain covers the boundary (no window holds two samples).
    """
    lmin = min_part_samples(tables.overlap)
    w = tables.contour_windows
    n = len(boundary)
    best = np.full((n, window + 1), np.inf)
    arg = np.full((n, window + 1), -1, np.int64)
    window_costs(boundary, w.steps_x, w.steps_y, w.sum_x, w.sum_y, w.moment, w.fit_moment,
                 w.placement, w.reach, w.alive, w.column, w.order, window, lmin, tables.overlap,
                 float(break_penalty), best, arg)
    cost, start = chain_costs(best, window, lmin, tables.overlap, float(break_penalty))
    if not np.isfinite(cost[n]):
        raise SheetanimError(f"no chain of captured strokes covers this {n}-sample boundary")
    pieces = []
    e = n
    while True:
        s = int(start[e])
        g = int(arg[s, e - s])
        i = int(tables.stroke_of[g])
        pieces.append((s, e, i, g - int(tables.segment_offsets[i])))
        if s == 0:
            break
        e = s + tables.overlap
    return pieces[::-1], float(cost[n])


def style_break_penalty(style: StrokeStyle, break_penalty: float | None) -> float:
    """b_p to synthesize with (px^3).

    The given one, else the style's own, else :data:`DEFAULT_BREAK_PENALTY`.
    """
    if break_penalty is not None:
        return break_penalty
    own = getattr(style, "break_penalty", None)
    return DEFAULT_BREAK_PENALTY if own is None else own


def synthesize_curve(boundary: np.ndarray, style: StrokeStyle, *,
                     break_penalty: float | None = None,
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
    break_penalty : float, optional
        b_p of equation (5), px^3 (:func:`sample_penalty`); default the style's own
        (:attr:`StrokeStyle.break_penalty`), else :data:`DEFAULT_BREAK_PENALTY`.
    push_weight_boundary : float
        w_b of equation (8) in [0, 1]; w_c = 1 - w_b.
    smoothing : bool
        Apply equation (8); off, strokes are only moved rigidly (7).
    closed : bool
        The last sample joins the first.
    max_window : int, optional
        Longest part, samples; default and upper bound the longest captured segment.
    tables : SynthesisTables, optional
        Default ``synthesis_tables(style)`` (built once per style).

    Returns
    -------
    SynthesisResult
    """
    break_penalty = style_break_penalty(style, break_penalty)
    b, tables, window = check_options(boundary, style, break_penalty, push_weight_boundary,
                                      max_window, tables)
    cut = None
    if closed:
        b, cut = open_at_sharpest_turn(b, tables.overlap)
    pieces, cost = best_pieces(b, tables, window, sample_penalty(break_penalty, style.spacing))
    return build_result(b, style, pieces, cost, push_weight_boundary, smoothing, cut)


def resample_curve(points: np.ndarray, spacing: float, closed: bool) -> np.ndarray:
    """Samples at uniform arc length ``spacing``.

    (k, 2) float64 samples at uniform arc length ``spacing`` (a closed curve's closing segment
    included, its first point not repeated).
    """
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


def sampled_boundaries(curves, style: StrokeStyle) -> list[tuple[np.ndarray, bool]]:
    """The curves one part can cover, ready for :func:`synthesize_curve`.

    ``(boundary, closed)`` per curve that one part can cover, ready for :func:`synthesize_curve`:
    resampled at ``style.spacing`` and oriented like the contour.

    Parameters
    ----------
    curves : iterable of BoneCurve or of ``(points (n, 2), closed)``
        Traced like :func:`~sheetanim.render.extract_bone_curves` does, with each bone's
        region on the curve's left as seen on screen (counter-clockwise); curves are
        reversed when the style's contour runs the other way.
    style : StrokeStyle
    """
    if not isinstance(style, StrokeStyle):
        raise InputError(f"expected a StrokeStyle, got {type(style).__name__}",
                         argument="style")
    reverse = not _counter_clockwise_on_screen(style.contour)
    lmin = min_part_samples(synthesis_tables(style).overlap)
    out = []
    for n, curve in enumerate(curves):
        points, closed = (curve.points, curve.closed) if hasattr(curve, "points") else curve
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1:] != (2,) or not np.all(np.isfinite(points)):
            raise InputError(f"curve {n}: expected finite (n, 2) points", argument="curves")
        if len(points) < 2:
            continue
        b = resample_curve(points, style.spacing, bool(closed))
        if len(b) >= lmin:
            out.append((np.ascontiguousarray(b[::-1]) if reverse else b, bool(closed)))
    return out


def frame_boundaries(curves: FrameCurves, style: StrokeStyle) -> list[tuple[np.ndarray, bool]]:
    """:func:`sampled_boundaries` of every curve of a frame."""
    if not isinstance(curves, FrameCurves):
        raise InputError(f"expected FrameCurves, got {type(curves).__name__}",
                         argument="curves")
    return sampled_boundaries(curves, style)


def synthesize_curves(boundaries, style: StrokeStyle, *, workers: int | None = None,
                      **options) -> tuple[Stroke, ...]:
    """Strokes for many boundaries (from :func:`sampled_boundaries`), in their order.

    The kernels release the GIL, so the curves are synthesized on ``workers`` threads
    (default the CPU count; 1 runs everything in this thread), longest first. ``options`` go
    to :func:`synthesize_curve`.
    """
    boundaries = list(boundaries)
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise InputError(f"expected at least one worker, got {workers}", argument="workers")
    if isinstance(style, StrokeStyle) and style.strokes:
        options.setdefault("tables", synthesis_tables(style))

    def one(item: tuple[np.ndarray, bool]) -> SynthesisResult:
        return synthesize_curve(item[0], style, closed=item[1], **options)

    if workers == 1 or len(boundaries) < 2:
        results = [one(item) for item in boundaries]
    else:
        order = sorted(range(len(boundaries)), key=lambda k: -len(boundaries[k][0]))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            done = dict(zip(order, pool.map(one, [boundaries[k] for k in order]), strict=True))
        results = [done[k] for k in range(len(boundaries))]
    return tuple(s for r in results for s in r.strokes)


def synthesize_frame(curves: FrameCurves, style: StrokeStyle, **options) -> tuple[Stroke, ...]:
    """Strokes for every boundary curve of a frame.

    (see :func:`frame_boundaries`), in curve order; curves too short for one part are skipped.
    ``options`` go to :func:`synthesize_curves`.
    """
    return synthesize_curves(frame_boundaries(curves, style), style, **options)
