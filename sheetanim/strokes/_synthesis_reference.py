"""Plain reference for :mod:`sheetanim.strokes._synthesis`: the paper's recursion, literally.

Equation (3) is evaluated for every part ``B[a:b]`` against every window of every captured
segment by centring and fitting each window afresh
(:func:`sheetanim.strokes._rigid_fit.fit_rigid_many`);
equations (4), (5) and (9) are solved as the interval recursion they are written as,
``d^{ab} = min(d1^{ab}, min_{a<k<b} d^{ak} + d^{(k-O)b} + b_p)``, bottom-up over interval
length. Only for tests and the benchmark: it is thousands of times slower. Interpretations,
validation and the stroke construction (6 to 8) are shared with the fast module, so the two
differ only in how the cost tables and the chain are found.
"""

from __future__ import annotations

import numpy as np

from sheetanim.errors import SheetanimError
from sheetanim.strokes._rigid_fit import fit_rigid_many
from sheetanim.strokes._stroke import StrokeStyle
from sheetanim.strokes._synthesis import (
    DEFAULT_PUSH_WEIGHT_BOUNDARY,
    SynthesisResult,
    build_result,
    check_options,
    min_part_samples,
    open_at_sharpest_turn,
    sample_penalty,
    style_break_penalty,
    window_usable,
)


def part_costs_reference(boundary: np.ndarray, style: StrokeStyle, window: int,
                         lmin: int) -> dict[tuple[int, int], tuple[float, int, int]]:
    """Every part some usable window can replace, with its best window.

    ``{(a, b): (d1, i*, j*)}`` for every part of ``lmin .. window`` samples that some usable window
    (inside one segment, :func:`window_usable`) can replace.
    """
    segments = [style.segment(s) for s in style.strokes]
    out: dict[tuple[int, int], tuple[float, int, int]] = {}
    n = len(boundary)
    for length in range(lmin, min(window, n) + 1):
        placements = [(i, j) for i, s in enumerate(style.strokes)
                      for j in range(len(segments[i]) - length + 1)
                      if window_usable(s.sample_indices, j, length)]
        if not placements:
            continue
        windows = np.stack([segments[i][j:j + length] for i, j in placements])
        for a in range(n - length + 1):
            _, residuals = fit_rigid_many(windows, boundary[a:a + length])
            k = int(np.argmin(residuals))  # first minimum: earliest stroke, then start
            out[(a, a + length)] = (float(residuals[k]), *placements[k])
    return out


def best_pieces_reference(boundary: np.ndarray, style: StrokeStyle, window: int,
                          break_penalty: float, overlap: int
                          ) -> tuple[list[tuple[int, int, int, int]], float]:
    """The interval recursion (4), (5), (9) over ``boundary``; returns pieces and d^{0n}."""
    n = len(boundary)
    lmin = min_part_samples(overlap)
    d1 = part_costs_reference(boundary, style, window, lmin)
    d = np.full((n + 1, n + 1), np.inf)
    split_at: dict[tuple[int, int], int] = {}
    for length in range(1, n + 1):
        for a in range(n - length + 1):
            b = a + length
            single = d1.get((a, b), (np.inf,))[0]
            best_split, best_k = np.inf, -1
            for k in range(a + 1, b):
                if k - overlap <= a:  # the second part must start after a
                    continue
                cost = d[a, k] + d[k - overlap, b]
                if cost < best_split:
                    best_split, best_k = cost, k
            best_split += break_penalty
            if single <= best_split:
                d[a, b] = single
            else:
                d[a, b] = best_split
                split_at[(a, b)] = best_k
    pieces: list[tuple[int, int, int, int]] = []

    def expand(a: int, b: int) -> None:
        if (a, b) in split_at:
            k = split_at[(a, b)]
            expand(a, k)
            expand(k - overlap, b)
        else:
            _, i, j = d1[(a, b)]
            pieces.append((a, b, i, j))

    if np.isfinite(d[0, n]):
        expand(0, n)
    return pieces, float(d[0, n])


def synthesize_curve_reference(boundary: np.ndarray, style: StrokeStyle, *,
                               break_penalty: float | None = None,
                               push_weight_boundary: float = DEFAULT_PUSH_WEIGHT_BOUNDARY,
                               smoothing: bool = True, closed: bool = False,
                               max_window: int | None = None) -> SynthesisResult:
    """Same arguments and result as :func:`sheetanim.strokes.synthesize_curve`."""
    break_penalty = style_break_penalty(style, break_penalty)
    b, tables, window = check_options(boundary, style, break_penalty, push_weight_boundary,
                                      max_window)
    cut = None
    if closed:
        b, cut = open_at_sharpest_turn(b, tables.overlap)
    pieces, cost = best_pieces_reference(b, style, window,
                                         sample_penalty(break_penalty, style.spacing),
                                         tables.overlap)
    if not pieces:
        raise SheetanimError(f"no chain of captured strokes covers this {len(b)}-sample "
                             f"boundary")
    return build_result(b, style, pieces, cost, push_weight_boundary, smoothing, cut)
