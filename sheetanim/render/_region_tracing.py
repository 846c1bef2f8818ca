"""A label image traced once into the chains of its planar arrangement (numba kernels).

Every border between two labels runs along the cracks between pixels. Cut at the corners
where three or more labels meet (or two meet diagonally), the borders fall into *chains*:
runs of cracks with one label on their left and one on their right all along. Each chain is
traced once, so the two regions either side of it are bounded by the very same points; a
region's outline is its chains joined end to end (:mod:`sheetanim.render._region_outlines`).

Corners are numbered in the frame of the label image padded by one pixel of background:
corner ``(y, x)`` is the top-left corner of padded pixel ``(y, x)``, i.e. point
``(x - 1, y - 1)`` of the unpadded image's pixel-corner frame.
"""

from __future__ import annotations

import numba
import numpy as np

#: Walking directions: +x, +y, -x, -y (image frame, y down).
_DX = (1, 0, -1, 0)
_DY = (0, 1, 0, -1)


@numba.njit(cache=True, nogil=True)
def _label(labels, y, x):
    if y < 0 or x < 0 or y >= labels.shape[0] or x >= labels.shape[1]:
        return -1
    return labels[y, x]


@numba.njit(cache=True, nogil=True)
def _sides(labels, y, x, d):
    """(left, right) labels of the crack leaving corner ``(y, x)`` in direction ``d``."""
    if d == 0:
        return _label(labels, y - 1, x), _label(labels, y, x)
    if d == 1:
        return _label(labels, y, x), _label(labels, y, x - 1)
    if d == 2:
        return _label(labels, y, x - 1), _label(labels, y - 1, x - 1)
    return _label(labels, y - 1, x - 1), _label(labels, y - 1, x)


@numba.njit(cache=True, nogil=True)
def _has_crack(labels, y, x, d):
    left, right = _sides(labels, y, x, d)
    return left != right


@numba.njit(cache=True, nogil=True)
def _visited(horizontal, vertical, y, x, d):
    """The visited flag's array and index of the crack leaving ``(y, x)`` along ``d``."""
    if d == 0:
        return horizontal, y, x
    if d == 2:
        return horizontal, y, x - 1
    if d == 1:
        return vertical, y, x
    return vertical, y - 1, x


@numba.njit(cache=True, nogil=True)
def _walk(labels, horizontal, vertical, junction, y0, x0, d, points, n):
    """Trace one chain from corner ``(y0, x0)`` leaving along ``d``; returns the point count."""
    points[n, 0] = x0
    points[n, 1] = y0
    n += 1
    y, x = y0, x0
    while True:
        flags, fy, fx = _visited(horizontal, vertical, y, x, d)
        flags[fy, fx] = True
        y += _DY[d]
        x += _DX[d]
        points[n, 0] = x
        points[n, 1] = y
        n += 1
        if junction[y, x] or (y == y0 and x == x0):
            return n
        back = (d + 2) % 4
        for turn in range(4):
            if turn != back and _has_crack(labels, y, x, turn):
                d = turn
                break


@numba.njit(cache=True, nogil=True)
def trace_chains(labels):
    """The chains of a label image's arrangement.

    Parameters
    ----------
    labels : (H, W) int32
        Labels ``>= 0``, ``-1`` for the background (also all round the image).

    Returns
    -------
    points : (N, 2) int32
        Every chain's corners, concatenated (padded frame, see the module's docstring).
    offsets : (C + 1,) int64
        Chain ``c`` is ``points[offsets[c]:offsets[c + 1]]``; a closed chain repeats its
        first corner at its end.
    left, right : (C,) int32
        The label on each side of the chain (left and right walking along it, y down).
    closed : (C,) bool
        Loops through no junction (they may start anywhere).
    """
    height, width = labels.shape[0] + 2, labels.shape[1] + 2
    padded = np.full((height, width), -1, np.int32)
    padded[1:-1, 1:-1] = labels
    horizontal = np.zeros((height + 1, width + 1), np.bool_)
    vertical = np.zeros((height + 1, width + 1), np.bool_)
    junction = np.zeros((height + 1, width + 1), np.bool_)
    cracks = 0
    # Corners on the padded image's rim touch background only: degree 0.
    for y in range(1, height):
        for x in range(1, width):
            nw, ne = padded[y - 1, x - 1], padded[y - 1, x]
            sw, se = padded[y, x - 1], padded[y, x]
            degree = (nw != ne) + (sw != se) + (nw != sw) + (ne != se)
            junction[y, x] = degree > 2
            cracks += degree
    cracks //= 2
    points = np.empty((2 * cracks + 2, 2), np.int32)
    offsets = [0]
    left = []
    right = []
    closed = []
    n = 0
    for y in range(height + 1):
        for x in range(width + 1):
            if not junction[y, x]:
                continue
            for d in range(4):
                flags, fy, fx = _visited(horizontal, vertical, y, x, d)
                if _has_crack(padded, y, x, d) and not flags[fy, fx]:
                    a, b = _sides(padded, y, x, d)
                    n = _walk(padded, horizontal, vertical, junction, y, x, d, points, n)
                    offsets.append(n)
                    left.append(a)
                    right.append(b)
                    closed.append(False)
    # Borders meeting no third label are closed loops: start them anywhere.
    for y in range(height + 1):
        for x in range(width):
            if _has_crack(padded, y, x, 0) and not horizontal[y, x]:
                a, b = _sides(padded, y, x, 0)
                n = _walk(padded, horizontal, vertical, junction, y, x, 0, points, n)
                offsets.append(n)
                left.append(a)
                right.append(b)
                closed.append(True)
    return (points[:n], np.array(offsets, np.int64), np.array(left, np.int32),
            np.array(right, np.int32), np.array(closed, np.bool_))


@numba.njit(cache=True, nogil=True)
def covered_box(alpha):
    """``(x0, y0, x1, y1)`` of the pixels with ``alpha >= 128``; all 0 where none are."""
    height, width = alpha.shape
    x0, y0, x1, y1 = width, height, 0, 0
    for y in range(height):
        for x in range(width):
            if alpha[y, x] >= 128:
                x0 = min(x0, x)
                x1 = max(x1, x + 1)
                y0 = min(y0, y)
                y1 = y + 1
    if x1 == 0:
        return 0, 0, 0, 0
    return x0, y0, x1, y1


@numba.njit(cache=True, nogil=True)
def palette_labels(colour, lookup, box):
    """(h, w) int32 labels of ``colour[y0:y1, x0:x1]``: ``lookup`` of each 4-bit RGB.

    ``-1`` where alpha is below 128; ``box`` is ``(x0, y0, x1, y1)``.
    """
    x0, y0, x1, y1 = box
    out = np.full((y1 - y0, x1 - x0), -1, np.int32)
    for y in range(y0, y1):
        for x in range(x0, x1):
            if colour[y, x, 3] >= 128:
                key = ((colour[y, x, 0] >> 4) << 8) | ((colour[y, x, 1] >> 4) << 4) | (
                    colour[y, x, 2] >> 4)
                out[y - y0, x - x0] = lookup[key]
    return out


@numba.njit(cache=True, nogil=True)
def take_filtered(labels, filtered):
    """``labels`` (in place) replaced by ``filtered - 1`` inside, where that is a label.

    The median's result, shifted by one for uint8; the silhouette stays the render's.
    """
    for y in range(labels.shape[0]):
        for x in range(labels.shape[1]):
            if labels[y, x] >= 0 and filtered[y, x] > 0:
                labels[y, x] = filtered[y, x] - 1


@numba.njit(cache=True, nogil=True)
def _keep_far(points, first, last, tolerance, keep):
    """Douglas-Peucker between ``first`` and ``last``: marks the points kept."""
    stack = [(first, last)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        ax, ay = points[a, 0], points[a, 1]
        dx, dy = points[b, 0] - ax, points[b, 1] - ay
        length = np.hypot(dx, dy)
        far, worst = -1.0, a
        for i in range(a + 1, b):
            px, py = points[i, 0] - ax, points[i, 1] - ay
            dist = abs(dx * py - dy * px) / length if length > 0 else np.hypot(px, py)
            if dist > far:
                far, worst = dist, i
        if far > tolerance:
            keep[worst] = True
            stack.append((a, worst))
            stack.append((worst, b))


@numba.njit(cache=True, nogil=True)
def simplify_chains(corners, offsets, closed, tolerance):
    """Each chain's staircase as a polyline within ``tolerance`` of its cracks' midpoints.

    A chain's corners become the midpoints of its cracks (a staircase is a slope), its ends
    stay where they are (junctions, shared with the chains that meet there), then
    Douglas-Peucker keeps what ``tolerance`` (pixels) needs. A closed chain is cut at its
    first midpoint and the midpoint farthest from it.

    Returns
    -------
    points : (M, 2) float64
    new_offsets : (C + 1,) int64
        Closed chains repeat their first point at the end.
    """
    count = len(offsets) - 1
    mids = np.empty((len(corners) + count, 2), np.float64)
    out = np.empty_like(mids)
    new_offsets = np.zeros(count + 1, np.int64)
    m = 0
    for c in range(count):
        a, b = offsets[c], offsets[c + 1]
        n = 0
        if not closed[c]:
            mids[n] = corners[a]
            n += 1
        for i in range(a + 1, b):
            mids[n, 0] = 0.5 * (corners[i - 1, 0] + corners[i, 0])
            mids[n, 1] = 0.5 * (corners[i - 1, 1] + corners[i, 1])
            n += 1
        if closed[c]:
            mids[n] = mids[0]
        else:
            mids[n] = corners[b - 1]
        n += 1
        keep = np.zeros(n, np.bool_)
        keep[0] = keep[n - 1] = True
        if closed[c]:
            far, split = -1.0, 1
            for i in range(1, n - 1):
                dist = np.hypot(mids[i, 0] - mids[0, 0], mids[i, 1] - mids[0, 1])
                if dist > far:
                    far, split = dist, i
            keep[split] = True
            _keep_far(mids, 0, split, tolerance, keep)
            _keep_far(mids, split, n - 1, tolerance, keep)
        else:
            _keep_far(mids, 0, n - 1, tolerance, keep)
        for i in range(n):
            if keep[i]:
                out[m] = mids[i]
                m += 1
        new_offsets[c + 1] = m
    return out[:m], new_offsets


@numba.njit(cache=True, nogil=True)
def bezier_handles(points, offsets, closed, corner_cos):
    """Cubic Bézier handles through each chain's points.

    A smooth curve through every point, tangents along the chord between its neighbours
    (handles a third of each side's length), except at corners: where the polyline turns by more
    than ``arccos(corner_cos)`` and at an open chain's ends the handles follow each
    segment.

    Returns
    -------
    (M, 4) float64
        Row ``i``: the handle leaving point ``i`` and the one arriving at point ``i + 1``
        (the last point of a chain has none; its row is unused).
    """
    handles = np.zeros((len(points), 4), np.float64)
    for c in range(len(offsets) - 1):
        a, b = offsets[c], offsets[c + 1]
        n = b - a
        for i in range(n - 1):
            p, q = points[a + i], points[a + i + 1]
            length = np.hypot(q[0] - p[0], q[1] - p[1]) / 3.0
            tp = _tangent(points, a, n, i, closed[c], corner_cos, True)
            tq = _tangent(points, a, n, i + 1, closed[c], corner_cos, False)
            handles[a + i, 0] = p[0] + tp[0] * length
            handles[a + i, 1] = p[1] + tp[1] * length
            handles[a + i, 2] = q[0] - tq[0] * length
            handles[a + i, 3] = q[1] - tq[1] * length
    return handles


@numba.njit(cache=True, nogil=True)
def _unit(dx, dy):
    length = np.hypot(dx, dy)
    if length == 0:
        return np.zeros(2)
    return np.array((dx / length, dy / length))


@numba.njit(cache=True, nogil=True)
def _tangent(points, a, n, i, closed, corner_cos, leaving):
    """Unit tangent at point ``i`` of the chain at ``a`` (``n`` points), for one side."""
    last = n - 1
    if closed and (i == 0 or i == last):
        before, after = points[a + last - 1], points[a + 1]
    elif i == 0 or i == last:
        other = points[a + 1] if i == 0 else points[a + last - 1]
        here = points[a + i]
        t = _unit(other[0] - here[0], other[1] - here[1])
        return t if i == 0 else -t
    else:
        before, after = points[a + i - 1], points[a + i + 1]
    here = points[a + i]
    t_in = _unit(here[0] - before[0], here[1] - before[1])
    t_out = _unit(after[0] - here[0], after[1] - here[1])
    if t_in[0] * t_out[0] + t_in[1] * t_out[1] < corner_cos:
        return t_out if leaving else t_in
    # Along the neighbours' chord: the longer side leads, so a short step before a long
    # straight run does not swing the run's handle out.
    return _unit(after[0] - before[0], after[1] - before[1])


@numba.njit(cache=True, nogil=True)
def link_loops(corners, offsets, left, right, order):
    """Each region's chains joined end to end into loops, the region on their right.

    Parameters
    ----------
    corners, offsets, left, right
        As :func:`trace_chains` gives them.
    order : (R,) int32
        The labels whose loops are wanted, in output order (``-1``: the background's, the
        silhouette's outlines and holes).

    Returns
    -------
    loops : (K,) int64
        Signed chains: ``c`` walks chain ``c`` forwards, ``~c`` backwards.
    loop_offsets : (L + 1,) int64
    region_offsets : (R + 1,) int64
        Region ``order[r]``'s loops are ``region_offsets[r]:region_offsets[r + 1]``.
    """
    count = len(offsets) - 1
    stride = np.int64(corners[:, 0].max() + 2) if len(corners) else np.int64(1)
    top = np.int64(corners[:, 1].max() + 2) * stride if len(corners) else np.int64(1)
    rank = np.full(int(max(order.max(), right.max() if count else 0, left.max() if count
                           else 0)) + 2, -1, np.int64)
    for r in range(len(order)):
        rank[order[r] + 1] = r
    keys = np.empty(2 * count, np.int64)
    ends = np.empty(2 * count, np.int64)
    refs = np.empty(2 * count, np.int64)
    for c in range(count):
        first, last = corners[offsets[c]], corners[offsets[c + 1] - 1]
        start = first[1] * stride + first[0]
        end = last[1] * stride + last[0]
        for side in range(2):
            label = right[c] if side == 0 else left[c]
            r = rank[label + 1]
            i = 2 * c + side
            refs[i] = c if side == 0 else ~c
            # Chains of regions not asked for sort last.
            keys[i] = (r if r >= 0 else len(order)) * top + (start if side == 0 else end)
            ends[i] = (end if side == 0 else start)
    sort = np.argsort(keys, kind="mergesort")
    keys = keys[sort]
    used = np.zeros(2 * count, np.bool_)
    loops = []
    loop_offsets = [0]
    region_offsets = [0]
    i = 0
    for r in range(len(order)):
        while i < 2 * count and keys[i] // top == r:
            if not used[i]:
                first = keys[i]
                j = i
                while True:
                    used[j] = True
                    loops.append(refs[sort[j]])
                    target = r * top + ends[sort[j]]
                    if target == first:
                        break
                    j = np.searchsorted(keys, target)
                    while j < 2 * count and keys[j] == target and used[j]:
                        j += 1
                    if j == 2 * count or keys[j] != target:
                        break
                loop_offsets.append(len(loops))
            i += 1
        region_offsets.append(len(loop_offsets) - 1)
    return (np.array(loops, np.int64), np.array(loop_offsets, np.int64),
            np.array(region_offsets, np.int64))


@numba.njit(cache=True, nogil=True)
def colour_histogram(rgb):
    """Pixels and mean colour of each 4-bit RGB bin of (n, 3) uint8 ``rgb``.

    Returns ``(4096,) int64`` counts and ``(4096, 3) float64`` means (0 where empty); bin
    ``(r >> 4) << 8 | (g >> 4) << 4 | b >> 4``.
    """
    counts = np.zeros(4096, np.int64)
    sums = np.zeros((4096, 3), np.float64)
    for i in range(len(rgb)):
        key = ((rgb[i, 0] >> 4) << 8) | ((rgb[i, 1] >> 4) << 4) | (rgb[i, 2] >> 4)
        counts[key] += 1
        for k in range(3):
            sums[key, k] += rgb[i, k]
    for key in range(4096):
        if counts[key]:
            for k in range(3):
                sums[key, k] /= counts[key]
    return counts, sums


@numba.njit(cache=True, nogil=True)
def absorb_specks(labels, min_area):
    """Pieces of a label smaller than ``min_area`` pixels take their neighbours' label.

    In place. Pieces are 4-connected; a small piece takes the label most of the pixels
    round it have (the background never: a piece touching nothing else stays).
    """
    height, width = labels.shape
    piece = np.full((height, width), -1, np.int32)
    order = np.empty(height * width, np.int64)
    counts = np.zeros(256, np.int64)
    pieces = 0
    for start in range(height * width):
        sy, sx = start // width, start % width
        label = labels[sy, sx]
        if label < 0 or piece[sy, sx] >= 0:
            continue
        # Flood the piece; ``order`` holds its pixels (it is a stack and the list at once).
        piece[sy, sx] = pieces
        order[0] = start
        size, head = 1, 0
        while head < size:
            y, x = order[head] // width, order[head] % width
            head += 1
            for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                ny, nx = y + dy, x + dx
                if (0 <= ny < height and 0 <= nx < width and piece[ny, nx] < 0
                        and labels[ny, nx] == label):
                    piece[ny, nx] = pieces
                    order[size] = ny * width + nx
                    size += 1
        pieces += 1
        if size >= min_area:
            continue
        best, best_count = -1, 0
        for i in range(size):
            y, x = order[i] // width, order[i] % width
            for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                ny, nx = y + dy, x + dx
                if 0 <= ny < height and 0 <= nx < width:
                    other = labels[ny, nx]
                    if other >= 0 and other != label:
                        counts[other] += 1
                        if counts[other] > best_count:
                            best, best_count = other, counts[other]
        counts[:] = 0
        if best >= 0:
            for i in range(size):
                labels[order[i] // width, order[i] % width] = best
