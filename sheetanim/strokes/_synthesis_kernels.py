"""Numba kernels of :mod:`sheetanim.strokes._synthesis`.

The contour windows' running sums, every part's best window (equation 3) with exact pruning, and the
chain recursion (4, 5, 9).

Hand-written (no library fits every window of one curve against every part of another). The
module docstring of :mod:`sheetanim.strokes._synthesis` explains what is computed and why the
pruning is exact; here is how it is made fast:

* For one start s, every window's dot and cross sums grow by one term per extra sample, so
  each (window, length) costs O(1): a handful of multiplies (and a square root where its
  residual is needed).
* Columns are in decreasing reach, so at each length the windows that still lie inside a
  segment are a prefix and the loops stop there (about a third less work than all m).
* On body contours with the bundled styles the chain bounds drop few windows early (a
  window must exceed the bound at its full reach; the long styles' break penalties are
  large), so the work is ~6 million (window, length) updates per 1024 px frame. They run in
  a dense loop over contiguous arrays that LLVM vectorises: no branches, no square roots.
  Whether a window's residual is at most a threshold T, ``spread + moment - 2 sqrt(q) <= T``,
  is decided by comparing ``q`` with a square (with a margin far above rounding); T is the
  chain bound or a reference window's exact residual (the previous length's best, or the
  previous start's best shifted by one contour sample). Only windows that pass get the
  exact residual, by the same formula as everywhere, so the least and its first placement
  are exact. Where many pass, one vectorised pass with square roots is cheaper than a
  mispredicted branch each.
* Survivors are counted every :data:`SURVIVOR_TEST_EVERY` lengths (also without square
  roots); once few survive, they are compacted into a list and the rest of the lengths run
  over the list only. Every phase computes a residual with the same operations in the same
  order, so the result does not depend on where the switch happens.
* The strokes of the chosen pieces (equations 6 to 8) are built in one kernel per curve.
"""

from __future__ import annotations

import numba
import numpy as np

DENSE_SURVIVOR_SHARE = 0.3
"""The dense loop gives way to the survivor list once fewer than this share of the windows
that reach the next length stay alive (a list entry costs several dense ones: gathers and
branches)."""

MARGIN = 1e-7
"""Relative margin of the square-root-free comparisons (rounding is ~1e-15 relative)."""

DENSE_CANDIDATE_SHARE_INVERSE = 16
"""Above one candidate in this many windows, a part's least comes from one vectorised pass
over all windows instead of a branch per candidate."""

SURVIVOR_TEST_EVERY = 8
"""The dense phase counts survivors every this many lengths: on body contours with the
bundled styles few windows drop out early, and each count is a pass with gathers."""


@numba.njit(cache=True, nogil=True)
def contour_windows(contour, m, starts, offsets, counts, window):
    """:class:`sheetanim.strokes._synthesis.ContourWindows` arrays (see there)."""
    rel = np.zeros((m + window, 2))
    for t in range(m + window):
        rel[t, 0] = contour[t % m, 0] - contour[0, 0]
        rel[t, 1] = contour[t % m, 1] - contour[0, 1]
    placement = np.full((window + 1, m), -1, np.int64)
    reach = np.zeros(m, np.int64)
    # Later strokes first, so the first placement in drawing order is written last.
    for i in range(offsets.shape[0] - 2, -1, -1):
        g0, g1 = offsets[i], offsets[i + 1]
        for g in range(g1 - 1, g0 - 1, -1):
            c = (starts[i] + g - g0) % m
            c0 = g + i
            reach[c] = max(reach[c], g1 - g)
            for length in range(2, min(window, g1 - g) + 1):
                if (counts[c0 + length] - counts[c0] >= 2 and counts[c0 + 1] > counts[c0]
                        and counts[c0 + length] > counts[c0 + length - 1]):
                    placement[length, c] = g
    sx = np.zeros((window + 1, m))
    sy = np.zeros((window + 1, m))
    moment = np.full((window + 1, m), np.inf)
    fit = np.full((window + 1, m), np.inf)
    for c in range(m):
        ax = ay = sq = 0.0
        for length in range(1, reach[c] + 1):
            cx = rel[c + length - 1, 0] - rel[c, 0]
            cy = rel[c + length - 1, 1] - rel[c, 1]
            ax += cx
            ay += cy
            sq += cx * cx + cy * cy
            sx[length, c] = ax
            sy[length, c] = ay
            fit[length, c] = sq - (ax * ax + ay * ay) / length
            if placement[length, c] >= 0:
                moment[length, c] = fit[length, c]
    return rel, sx, sy, moment, fit, placement, reach


@numba.njit(cache=True, nogil=True)
def _tighten(s, length, lmax, low, penalty, overlap, chain, upper):
    """Chains whose first part is ``b[s:s+length]`` (cost ``low``) bound ``chain[s, L']``."""
    if low < np.inf:
        upper[length] = min(upper[length], low)
        after = chain[s + length - overlap]
        for l2 in range(length + 1, lmax + 1):
            upper[l2] = min(upper[l2], low + penalty + after[l2 - length + overlap])


@numba.njit(cache=True, nogil=True)
def _bound(length, lmax, upper, bound):
    """The largest of ``upper`` over each range of lengths.

    ``bound[L']``: the largest of ``upper`` over ``(length, L']`` (what a window reaching L' must
    stay under).
    """
    top = 0.0
    bound[length] = 0.0
    for l2 in range(length + 1, lmax + 1):
        top = max(top, upper[l2])
        bound[l2] = top


@numba.njit(cache=True, nogil=True)
def _residual(spread, moment, dt, cr, wx, wy, sbx, sby, inv):
    """Equation (3)'s residual from a window's running sums.

    (one formula for every phase, so every phase computes the same floats).
    """
    d = dt - (wx * sbx + wy * sby) * inv
    x = cr - (wx * sby - wy * sbx) * inv
    root = 2.0 * np.sqrt(d * d + x * x)
    return max(spread + moment - root, 0.0), root


@numba.njit(cache=True, nogil=True)
def _least(values, m):
    """Least of ``values[:m]``.

    (eight running minima, so the loop vectorises; min is exact in any order).
    """
    l0 = l1 = l2 = l3 = l4 = l5 = l6 = l7 = np.inf
    c = 0
    while c + 8 <= m:
        l0 = min(l0, values[c])
        l1 = min(l1, values[c + 1])
        l2 = min(l2, values[c + 2])
        l3 = min(l3, values[c + 3])
        l4 = min(l4, values[c + 4])
        l5 = min(l5, values[c + 5])
        l6 = min(l6, values[c + 6])
        l7 = min(l7, values[c + 7])
        c += 8
    while c < m:
        l0 = min(l0, values[c])
        c += 1
    return min(min(min(l0, l1), min(l2, l3)), min(min(l4, l5), min(l6, l7)))


@numba.njit(cache=True, nogil=True)
def _survivor_margin(fit_term, limit):
    """Half of ``spread + fit - limit`` less a margin.

    A window whose root of (3) is at least twice this (``d^2 + x^2 >= margin^2``) may stay under
    ``limit`` at a longer length.
    """
    return 0.5 * (fit_term - limit - MARGIN * (1.0 + limit + fit_term))


@numba.njit(cache=True, nogil=True)
def _reference(spread, wm, full_dot, full_cross, step_x, step_y, wx, wy, bx, by, sbx, sby, inv,
               c):
    """Residual of window c at this length before the dense pass updates its sums.

    Inf where no placement may use it.
    """
    if wm[c] == np.inf:
        return np.inf
    r, _ = _residual(spread, wm[c], full_dot[c] + (step_x[c] * bx + step_y[c] * by),
                     full_cross[c] + (step_x[c] * by - step_y[c] * bx), wx[c], wy[c], sbx, sby,
                     inv)
    return r


@numba.njit(cache=True, nogil=True)
def window_costs(b, steps_x, steps_y, sx, sy, moment, fit, placement, reach, alive, column,
                 order, window, lmin, overlap, penalty, best, arg,
                 survivor_share=DENSE_SURVIVOR_SHARE, survivor_every=SURVIVOR_TEST_EVERY):
    """d1 of equation (3) and its best window for every part that may be optimal.

    d1 of equation (3) for every part ``b[s:s+length]``, written to ``best[s, length]``, and the
    placement ``arg[s, length]`` of its best window (the first in drawing order on ties), wherever
    that part may be in an optimal chain; elsewhere ``best`` holds a value above the part's least
    chain cost (or inf).

    The window arrays are :class:`sheetanim.strokes._synthesis.ContourWindows`' (columns in
    decreasing reach, ``alive[L]`` of them reach L).

    Starts run from the end of the curve. Windows are dropped, exactly, once they cannot be
    in an optimal chain: the best rigid fit of a longer part is at least that of its first
    samples (a minimum over more squared distances), and a part costing more than some chain
    of parts over the same samples is never in an optimal chain (the chain replaces it).
    ``chain[s, L]``, the least cost of a chain covering ``b[s:s+L]`` from s, is known for
    later starts, so once a first part from s is known every longer ``chain[s, L']`` has an
    upper bound, and a window whose residual exceeds all of them up to its reach is dropped.
    The same bound ``upper[L]`` limits which windows may give the least of a part at all:
    only those at most ``min(upper[L], r)`` are evaluated exactly, r the residual of the
    previous length's best window or of the window one contour sample before the previous
    start's best (the same match, shifted); the rest are told apart by comparing squares,
    without a square root.
    """
    n = b.shape[0]
    m = sx.shape[1]
    chain = np.full((n + 1, window + 1), np.inf)
    active = np.empty(m, np.int64)
    dot = np.empty(m)
    cross = np.empty(m)
    full_dot = np.zeros(m)
    full_cross = np.zeros(m)
    squared = np.empty(m)  # d^2 + x^2 per window: (3)'s root is twice its square root
    candidate = np.zeros(m, np.bool_)
    residual = np.empty(m)
    reach_at = np.empty(m, np.int64)
    upper = np.empty(window + 1)
    bound = np.empty(window + 1)  # bound[L']: max of upper over (length, L']
    no_placement = np.iinfo(np.int64).max
    shifted = np.full(window + 1, -1, np.int64)  # per length, the previous start's best
    for s in range(n - 1, -1, -1):
        lmax = min(window, n - s)
        if lmax < lmin:
            continue
        for c in range(alive[1]):
            full_dot[c] = 0.0
            full_cross[c] = 0.0
            reach_at[c] = min(lmax, reach[c])
        upper[:] = np.inf
        bound[:] = np.inf
        dense = True
        count = 0
        at = -1
        sbx = sby = sq = 0.0
        for length in range(1, lmax + 1):
            bx = b[s + length - 1, 0] - b[s, 0]
            by = b[s + length - 1, 1] - b[s, 1]
            sbx += bx
            sby += by
            sq += bx * bx + by * by
            inv = 1.0 / length
            spread = sq - (sbx * sbx + sby * sby) * inv
            wx = sx[length]
            wy = sy[length]
            wm = moment[length]
            wf = fit[length]
            wp = placement[length]
            step_x = steps_x[length]
            step_y = steps_y[length]
            low, first = np.inf, no_placement
            p = alive[length]
            if dense:
                if length < lmin:  # no residual needed yet
                    for c in range(p):
                        full_dot[c] += step_x[c] * bx + step_y[c] * by
                        full_cross[c] += step_x[c] * by - step_y[c] * bx
                    continue
                threshold = upper[length]
                if shifted[length] >= 0:
                    previous = column[(order[shifted[length]] - 1) % m]
                    shifted[length] = -1
                    if previous < p:
                        threshold = min(threshold, _reference(
                            spread, wm, full_dot, full_cross, step_x, step_y, wx, wy, bx, by,
                            sbx, sby, inv, previous))
                if 0 <= at < p:
                    threshold = min(threshold, _reference(
                        spread, wm, full_dot, full_cross, step_x, step_y, wx, wy, bx, by, sbx,
                        sby, inv, at))
                # r <= threshold means root >= spread + moment - threshold: compared in
                # squares, halved, with a margin far above rounding (the centroid terms
                # rounded differently), so the loop needs no square root and vectorises.
                mbx, mby = sbx * inv, sby * inv
                scale = 0.5 * (1.0 - MARGIN)
                offset = 0.5 * ((1.0 - MARGIN) * spread - threshold - MARGIN)
                candidates = 0
                for c in range(p):
                    dt = full_dot[c] + (step_x[c] * bx + step_y[c] * by)
                    cr = full_cross[c] + (step_x[c] * by - step_y[c] * bx)
                    full_dot[c] = dt
                    full_cross[c] = cr
                    d = dt - (wx[c] * mbx + wy[c] * mby)
                    x = cr - (wx[c] * mby - wy[c] * mbx)
                    q = d * d + x * x
                    squared[c] = q
                    e = wm[c] * scale + offset
                    flag = (e <= 0.0) | (q >= e * e)
                    candidate[c] = flag
                    candidates += flag
                at = -1
                if candidates * DENSE_CANDIDATE_SHARE_INVERSE > p:
                    # Many candidates: one vectorised pass with square roots costs less than
                    # a mispredicted branch per candidate.
                    for c in range(p):
                        residual[c], _ = _residual(spread, wm[c], full_dot[c], full_cross[c],
                                                   wx[c], wy[c], sbx, sby, inv)
                    low = _least(residual, p)
                    if low < np.inf:
                        for c in range(p):
                            first = min(first, wp[c] if residual[c] == low else no_placement)
                        for c in range(p):
                            if residual[c] == low and wp[c] == first:
                                at = c
                                break
                else:
                    for c in range(p):
                        if candidate[c]:
                            r, _ = _residual(spread, wm[c], full_dot[c], full_cross[c], wx[c],
                                             wy[c], sbx, sby, inv)
                            if r < low or (r == low and wp[c] < first):
                                low, first, at = r, wp[c], c
                if at >= 0 and low < np.inf:
                    best[s, length] = low
                    arg[s, length] = first
                    shifted[length] = at
                else:
                    low = np.inf
                _tighten(s, length, lmax, low, penalty, overlap, chain, upper)
                if length == lmax:
                    break
                if (length - lmin) % survivor_every != survivor_every - 1:
                    continue
                _bound(length, lmax, upper, bound)
                following = alive[length + 1]  # windows reaching past this length
                survivors = 0
                for c in range(following):
                    e = _survivor_margin(spread + wf[c], bound[reach_at[c]])
                    survivors += (e <= 0.0) | (squared[c] >= e * e)
                if survivors == 0:
                    break
                if survivors <= survivor_share * following:
                    dense = False
                    for c in range(following):
                        e = _survivor_margin(spread + wf[c], bound[reach_at[c]])
                        if e <= 0.0 or squared[c] >= e * e:
                            active[count] = c
                            dot[count] = full_dot[c]
                            cross[count] = full_cross[c]
                            count += 1
                continue
            kept = 0
            at = -1
            for k in range(count):
                c = active[k]
                if length > reach[c]:
                    continue
                dt = dot[k] + (step_x[c] * bx + step_y[c] * by)
                cr = cross[k] + (step_x[c] * by - step_y[c] * bx)
                r, root = _residual(spread, wm[c], dt, cr, wx[c], wy[c], sbx, sby, inv)
                if r < low or (r == low and r < np.inf and wp[c] < first):
                    low, first, at = r, wp[c], c
                limit = bound[reach_at[c]]
                if spread + wf[c] - root > limit + 1e-9 * (1.0 + limit):
                    continue
                active[kept] = c
                dot[kept] = dt
                cross[kept] = cr
                kept += 1
            count = kept
            if at >= 0 and low < np.inf:
                best[s, length] = low
                arg[s, length] = first
                shifted[length] = at
            else:
                low = np.inf
            _tighten(s, length, lmax, low, penalty, overlap, chain, upper)
            _bound(length, lmax, upper, bound)
            if count == 0:
                break
        chain[s, :lmax + 1] = upper[:lmax + 1]


@numba.njit(cache=True, nogil=True)
def chain_costs(best, window, lmin, overlap, penalty):
    """Least chain costs of the boundary's prefixes and their last parts' starts.

    ``D[e]``: least cost of a chain covering ``b[0:e]``; ``start[e]``: its last part's start (see
    :mod:`sheetanim.strokes._synthesis` for why this equals the paper's interval recursion).
    """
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


@numba.njit(cache=True, nogil=True)
def place_strokes(boundary, pieces, segment_points, segment_offsets, stroke_points,
                  stroke_indices, stroke_positions, stroke_offsets, push, smoothing):
    """Equations (6) to (8) for every piece ``(a, b, i, j)`` of one curve.

    Stroke i's samples in window ``C_i[j : j + b - a]``, moved by the best rigid motion onto
    ``boundary[a:b]`` and, with ``smoothing``, pushed by ``push`` (w_b) times the displacement of
    the contour sample each was captured against (interpolated at its fractional position).

    The stroke arrays are every captured stroke's samples concatenated
    (:attr:`sheetanim.strokes._synthesis.SynthesisTables.stroke_offsets`). Returns the moved
    points (K, 2), the kept samples' indices into the concatenated arrays (K,) and each
    piece's end in them (P,).
    """
    total = 0
    for k in range(pieces.shape[0]):
        i = pieces[k, 2]
        total += stroke_offsets[i + 1] - stroke_offsets[i]
    points = np.empty((total, 2))
    kept = np.empty(total, np.int64)
    ends = np.empty(pieces.shape[0], np.int64)
    shift = np.empty((segment_points.shape[0], 2))
    out = 0
    for k in range(pieces.shape[0]):
        a, b, i, j = pieces[k, 0], pieces[k, 1], pieces[k, 2], pieces[k, 3]
        length = b - a
        g = segment_offsets[i] + j
        px = py = qx = qy = 0.0
        for t in range(length):
            px += segment_points[g + t, 0]
            py += segment_points[g + t, 1]
            qx += boundary[a + t, 0]
            qy += boundary[a + t, 1]
        px /= length
        py /= length
        qx /= length
        qy /= length
        dot = cross = 0.0
        for t in range(length):
            ux, uy = segment_points[g + t, 0] - px, segment_points[g + t, 1] - py
            vx, vy = boundary[a + t, 0] - qx, boundary[a + t, 1] - qy
            dot += ux * vx + uy * vy
            cross += ux * vy - uy * vx
        angle = np.arctan2(cross, dot)
        cos, sin = np.cos(angle), np.sin(angle)
        tx = qx - (cos * px - sin * py)
        ty = qy - (sin * px + cos * py)
        if smoothing and push > 0:
            for t in range(length):
                wx, wy = segment_points[g + t, 0], segment_points[g + t, 1]
                shift[t, 0] = boundary[a + t, 0] - (cos * wx - sin * wy + tx)
                shift[t, 1] = boundary[a + t, 1] - (sin * wx + cos * wy + ty)
        for e in range(stroke_offsets[i], stroke_offsets[i + 1]):
            if stroke_indices[e] < j or stroke_indices[e] >= j + length:
                continue
            sx, sy = stroke_points[e, 0], stroke_points[e, 1]
            x = cos * sx - sin * sy + tx
            y = sin * sx + cos * sy + ty
            if smoothing and push > 0:
                m = min(max(stroke_positions[e] - j, 0.0), length - 1.0)
                m0 = min(int(m), length - 2)
                f = m - m0
                x += push * ((1.0 - f) * shift[m0, 0] + f * shift[m0 + 1, 0])
                y += push * ((1.0 - f) * shift[m0, 1] + f * shift[m0 + 1, 1])
            points[out, 0] = x
            points[out, 1] = y
            kept[out] = e
            out += 1
        ends[k] = out
    return points[:out], kept[:out], ends
