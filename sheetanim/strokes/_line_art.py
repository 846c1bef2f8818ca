"""The sheet's own line art vectorised into strokes, so a scanned sheet needs no overdrawing.

Pipeline:

1. **Clean.** Specks smaller than a stroke's footprint are dropped and pinholes inside lines
   filled, so thinning sees only lines.
2. **Thin.** ``cv2.ximgproc.thinning`` (Guo-Hall) gives the one-pixel centre lines; the ink's
   distance transform (``cv2.distanceTransform``) gives the line width along them.
3. **Trace.** Junction pixels (three or more separate runs of neighbours around a pixel) cut the
   centre lines into branches; each branch's pixels are walked in order. Short spurs that
   thinning leaves at line ends and corners are pruned.
4. **Join.** At a junction the two branches that continue each other most straightly (less
   than ``corner_angle_deg`` apart) are joined, as a person would draw them in one stroke; the
   others end there.
5. **Split, smooth, resample.** Each chain is smoothed (Gaussian along the curve), split at
   sharp corners, resampled at ``spacing``; pressure is the local width over the stroke's
   width.

Steps 3 to 5 are hand-written (OpenCV thins but does not trace skeleton graphs).
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np
from scipy.ndimage import convolve, gaussian_filter1d

from sheetanim.errors import InputError
from sheetanim.strokes._sampling import arc_lengths, resample_polyline
from sheetanim.strokes._stroke import Stroke

#: Pen colour when no image is given to take colours from.
DEFAULT_COLOUR = (0.1, 0.1, 0.12, 1.0)

# Ring of the 8 neighbours in circular order (row, column offsets).
_RING = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1))
_FOUR = ((-1, 0), (0, 1), (1, 0), (0, -1))
_DIAGONAL = ((-1, 1), (1, 1), (1, -1), (-1, -1))


def line_art_strokes(ink: np.ndarray, *, image: np.ndarray | None = None,
                     spacing: float = 2.0, corner_angle_deg: float = 55.0,
                     smoothing_px: float = 1.5, min_length_px: float | None = None,
                     spur_length_px: float | None = None) -> tuple[Stroke, ...]:
    """Vectorise drawn lines into strokes.

    Parameters
    ----------
    ink : (H, W) bool
        The drawn pixels (e.g. :func:`sheetanim.sheet._tracing.ink_mask` of the sheet).
    image : (H, W, 3) or (H, W, 4) uint8, optional
        The sheet; each stroke takes the median colour of the ink under it. Near black when
        omitted.
    spacing : float
        Sample spacing of the strokes, pixels.
    corner_angle_deg : float
        Turns sharper than this (over about a line width) split a stroke; branches meeting
        at a junction are joined when they continue within this angle.
    smoothing_px : float
        Gaussian sigma along the traced centre line, pixels.
    min_length_px : float, optional
        Shorter strokes are dropped; default half the typical line width (at least 2 px).
    spur_length_px : float, optional
        Branches with a free end shorter than this are spurs; default 1.5 line widths
        (at least 3 px).

    Returns
    -------
    tuple of Stroke
        Longest first. ``width`` is the line's full width (90th percentile along it),
        ``pressure`` the local width relative to it.
    """
    ink = np.asarray(ink)
    if ink.ndim != 2 or ink.size == 0:
        raise InputError(f"expected an (H, W) mask, got shape {ink.shape}", argument="ink")
    ink = ink.astype(bool)
    if image is not None:
        image = np.asarray(image)
        if image.dtype != np.uint8 or image.shape[:2] != ink.shape or image.ndim != 3 or \
                image.shape[2] not in (3, 4):
            raise InputError(f"expected an {ink.shape} RGB or RGBA uint8 image, got "
                             f"{image.dtype} {image.shape}", argument="image")
    for name, value in (("spacing", spacing), ("corner_angle_deg", corner_angle_deg)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"expected a positive number, got {value!r}", argument=name)
    if not (np.isfinite(smoothing_px) and smoothing_px >= 0):
        raise InputError(f"expected a sigma >= 0, got {smoothing_px!r}",
                         argument="smoothing_px")
    if not ink.any():
        return ()
    dist = cv2.distanceTransform(ink.astype(np.uint8), cv2.DIST_L2, 5)
    line_width = _typical_width(ink, dist)
    ink = _clean(ink, line_width)
    dist = cv2.distanceTransform(ink.astype(np.uint8), cv2.DIST_L2, 5)
    min_length = max(0.5 * line_width, 2.0) if min_length_px is None else float(min_length_px)
    spur = max(1.5 * line_width, 3.0) if spur_length_px is None else float(spur_length_px)
    skeleton = cv2.ximgproc.thinning(ink.astype(np.uint8) * 255,
                                     thinningType=cv2.ximgproc.THINNING_GUOHALL) > 0
    branches, node_points = _trace_branches(skeleton)
    branches = _prune_spurs(branches, spur)
    chains = _join_at_junctions(branches, node_points, corner_angle_deg,
                                reach=max(3.0, line_width))
    strokes = []
    for points, closed in chains:
        for piece in _smooth_and_split(points, closed, smoothing_px, corner_angle_deg,
                                       window=max(3.0, line_width)):
            if arc_lengths(piece)[-1] < min_length:
                continue
            samples = resample_polyline(piece, spacing)
            strokes.append(_stroke(samples, dist, image))
    strokes.sort(key=lambda s: -s.length)
    return tuple(strokes)


def line_ink_mask(image: np.ndarray, *, line_width_px: float | None = None) -> np.ndarray:
    """Drawn lines only: pixels darker than everything around them within a few line widths.

    A morphological black-hat (``cv2.morphologyEx``) of the luminance keeps thin dark lines and
    drops flat colour fills wider than the kernel, so a coloured sheet gives its outlines, not
    its colour areas.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8
        RGB or RGBA sheet (alpha < 128 counts as white paper).
    line_width_px : float, optional
        The widest line, pixels (default 5); fills narrower than about three times this
        count as lines.

    Returns
    -------
    (H, W) bool
    """
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise InputError(f"expected an RGB or RGBA uint8 image, got {image.dtype} "
                         f"{image.shape}", argument="image")
    rgb = image[..., :3].astype(np.float32)
    if image.shape[2] == 4:
        alpha = (image[..., 3:4] >= 128).astype(np.float32)
        rgb = rgb * alpha + 255.0 * (1.0 - alpha)
    grey = cv2.cvtColor(np.rint(rgb).astype(np.uint8), cv2.COLOR_RGB2GRAY)
    width = 5.0 if line_width_px is None else float(line_width_px)
    size = int(2 * round(1.5 * width) + 1)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    response = cv2.morphologyEx(grey, cv2.MORPH_BLACKHAT, kernel)
    # Lines over a dark fill stand out less than over paper: a low share of the strongest
    # response keeps them (Otsu's level would drop lines on colour).
    strongest = float(np.percentile(response, 99.5))
    return response > max(0.15 * strongest, 12.0)


def _typical_width(ink: np.ndarray, dist: np.ndarray) -> float:
    ridge = ink & (dist >= cv2.dilate(dist, np.ones((3, 3), np.uint8)))
    return float(max(1.0, 2.0 * np.median(dist[ridge]) - 1.0)) if ridge.any() else 1.0


def _clean(ink: np.ndarray, line_width: float) -> np.ndarray:
    area = max(4, int(round(line_width * line_width)))
    _, labels, stats, _ = cv2.connectedComponentsWithStats(ink.astype(np.uint8), 8)
    small = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] < area)
    cleaned = ink & ~np.isin(labels, small[small > 0])
    # Pinholes (paper specks inside a line) would thin into tiny loops.
    _, labels, stats, _ = cv2.connectedComponentsWithStats((~cleaned).astype(np.uint8), 4)
    holes = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] < max(2, area // 2))
    return cleaned | np.isin(labels, holes)


def _junctions(skeleton: np.ndarray) -> np.ndarray:
    """Skeleton pixels with three or more separate runs of neighbours around them."""
    padded = np.pad(skeleton, 1)
    h, w = skeleton.shape
    ring = [padded[1 + dr:1 + dr + h, 1 + dc:1 + dc + w] for dr, dc in _RING]
    runs = sum((~ring[k] & ring[(k + 1) % 8]).astype(np.int32) for k in range(8))
    neighbours = convolve(skeleton.astype(np.int32), np.ones((3, 3), np.int32),
                          mode="constant") - skeleton
    return skeleton & ((runs >= 3) | (neighbours >= 4))


def _trace_branches(skeleton: np.ndarray) -> tuple[list[dict], np.ndarray]:
    """Branches between junctions: ordered pixel paths with the junction node at each end."""
    junction = _junctions(skeleton)
    n_nodes, node_labels = cv2.connectedComponents(junction.astype(np.uint8), connectivity=8)
    node_points = np.zeros((n_nodes, 2))
    rows, cols = np.nonzero(junction)
    if len(rows):
        ids = node_labels[rows, cols]
        for axis, values in ((0, cols), (1, rows)):
            node_points[:, axis] = np.bincount(ids, weights=values, minlength=n_nodes) / \
                np.maximum(np.bincount(ids, minlength=n_nodes), 1)
    free = skeleton & ~junction
    h, w = skeleton.shape
    visited = np.zeros_like(free)
    padded_nodes = np.pad(node_labels, 1)

    def neighbours(r: int, c: int, offsets) -> list[tuple[int, int]]:
        return [(r + dr, c + dc) for dr, dc in offsets
                if 0 <= r + dr < h and 0 <= c + dc < w and free[r + dr, c + dc]
                and not visited[r + dr, c + dc]]

    def node_at(r: int, c: int) -> int:
        window = padded_nodes[r:r + 3, c:c + 3]
        found = window[window > 0]
        return int(found[0]) if len(found) else 0

    counts = convolve(free.astype(np.int32), np.ones((3, 3), np.int32), mode="constant") - free
    branches = []
    # Walk from branch ends first (one neighbour, or touching a junction), then loops.
    starts = list(zip(*np.nonzero(free & ((counts <= 1) | (convolve(
        junction.astype(np.int32), np.ones((3, 3), np.int32), mode="constant") > 0))),
        strict=True))
    loops = list(zip(*np.nonzero(free), strict=True))
    for is_loop, seeds in ((False, starts), (True, loops)):
        for r0, c0 in seeds:
            if visited[r0, c0]:
                continue
            path = [(r0, c0)]
            visited[r0, c0] = True
            r, c = r0, c0
            while True:
                # 4-neighbours first, so staircase corners are walked, not cut.
                step = neighbours(r, c, _FOUR) or neighbours(r, c, _DIAGONAL)
                if not step:
                    break
                r, c = step[0]
                visited[r, c] = True
                path.append((r, c))
            pts = np.array(path, dtype=np.float64)[:, ::-1]
            closed = is_loop and len(path) > 3 and max(abs(path[-1][0] - r0),
                                                       abs(path[-1][1] - c0)) <= 1
            ends = [node_at(*path[0]), node_at(*path[-1])]
            if closed:
                ends = [0, 0]
            branches.append({"points": pts, "ends": ends, "closed": closed})
    return branches, node_points


def _prune_spurs(branches: list[dict], spur: float) -> list[dict]:
    kept = []
    for branch in branches:
        ends = branch["ends"]
        length = arc_lengths(branch["points"])[-1]
        one_free = (ends[0] == 0) != (ends[1] == 0)
        if one_free and length < spur:
            continue
        kept.append(branch)
    return kept


def _end_direction(points: np.ndarray, at_start: bool, reach: float) -> np.ndarray:
    """Unit vector from a branch end into the branch, over ``reach`` pixels."""
    pts = points if at_start else points[::-1]
    s = arc_lengths(pts)
    k = min(int(np.searchsorted(s, reach)), len(pts) - 1)
    v = pts[k] - pts[0]
    norm = np.linalg.norm(v)
    return v / norm if norm > 0 else np.zeros(2)


def _join_at_junctions(branches: list[dict], node_points: np.ndarray, corner_angle_deg: float,
                       reach: float) -> list[tuple[np.ndarray, bool]]:
    """Chains of branches joined where they continue through a junction."""
    # Attach every branch end at a junction to the junction's centre, so strokes meet.
    for branch in branches:
        pts = branch["points"]
        if branch["ends"][0]:
            pts = np.vstack([node_points[branch["ends"][0]], pts])
        if branch["ends"][1]:
            pts = np.vstack([pts, node_points[branch["ends"][1]]])
        branch["points"] = pts
    at_node: dict[int, list[tuple[int, int]]] = {}
    for b, branch in enumerate(branches):
        for e in (0, 1):
            if branch["ends"][e]:
                at_node.setdefault(branch["ends"][e], []).append((b, e))
    link: dict[tuple[int, int], tuple[int, int]] = {}
    cos_limit = -np.cos(np.radians(corner_angle_deg))
    for ends in at_node.values():
        dirs = {end: _end_direction(branches[end[0]]["points"], end[1] == 0, reach)
                for end in ends}
        pairs = sorted(((float(dirs[p] @ dirs[q]), p, q) for i, p in enumerate(ends)
                        for q in ends[i + 1:] if p[0] != q[0] or len(ends) == 2))
        used = set()
        for cos, p, q in pairs:
            # Opposite directions into the two branches: a straight continuation.
            if p in used or q in used or (cos > cos_limit and len(ends) > 2):
                continue
            link[p], link[q] = q, p
            used |= {p, q}
    chains = []
    done = set()
    order = [(b, e) for b in range(len(branches)) for e in (0, 1) if (b, e) not in link]
    order += [(b, 0) for b in range(len(branches))]
    for b0, e0 in order:
        if b0 in done:
            continue
        parts = []
        b, e = b0, e0
        closed = branches[b0]["closed"]
        while b not in done:
            done.add(b)
            pts = branches[b]["points"]
            parts.append(pts if e == 0 else pts[::-1])
            nxt = link.get((b, 1 - e))
            if nxt is None:
                break
            if nxt[0] == b0:
                closed = True
                break
            b, e = nxt
        chains.append((np.vstack([parts[0]] + [p[1:] for p in parts[1:]]), closed))
    return chains


def _smooth_and_split(points: np.ndarray, closed: bool, sigma: float, corner_angle_deg: float,
                      window: float) -> list[np.ndarray]:
    if len(points) < 2:
        return []
    if closed and np.allclose(points[0], points[-1]):
        points = points[:-1]
    if closed and len(points) < 4:
        closed = False
    if arc_lengths(points, closed)[-1] < 1.0:
        return []
    dense = resample_polyline(points, 1.0, closed=closed)
    if sigma > 0 and len(dense) > 3:
        smoothed = gaussian_filter1d(dense, sigma, axis=0, mode="wrap" if closed else "nearest")
        if not closed:
            smoothed[[0, -1]] = dense[[0, -1]]
        dense = smoothed
    k = max(2, int(round(window)))
    n = len(dense)
    if n <= 2 * k + 1:
        return [np.vstack([dense, dense[:1]])] if closed else [dense]
    idx = np.arange(n)
    if closed:
        before, after = dense[(idx - k) % n], dense[(idx + k) % n]
    else:
        before, after = dense[np.maximum(idx - k, 0)], dense[np.minimum(idx + k, n - 1)]
    u, v = dense - before, after - dense
    cos = np.einsum("ij,ij->i", u, v) / np.maximum(
        np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-9)
    turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    if not closed:
        turn[:k] = turn[-k:] = 0.0
    # Corners: the sharpest turn within each run of turns beyond the limit.
    sharp = turn > corner_angle_deg
    corners = [i for i in np.flatnonzero(sharp)
               if turn[i] >= turn[max(i - k, 0):i + k + 1].max()]
    if closed:
        if not corners:
            return [np.vstack([dense, dense[:1]])]
        rolled = np.roll(dense, -corners[0], axis=0)
        cuts = [c - corners[0] for c in corners] + [n]
        loop = np.vstack([rolled, rolled[:1]])
        return [loop[a:b + 1] for a, b in itertools.pairwise(cuts)]
    cuts = [0] + corners + [n - 1]
    return [dense[a:b + 1] for a, b in itertools.pairwise(cuts) if b > a]


def _stroke(samples: np.ndarray, dist: np.ndarray, image: np.ndarray | None) -> Stroke:
    h, w = dist.shape
    cols = np.clip(np.rint(samples[:, 0]).astype(np.int64), 0, w - 1)
    rows = np.clip(np.rint(samples[:, 1]).astype(np.int64), 0, h - 1)
    local = np.maximum(2.0 * dist[rows, cols] - 1.0, 1.0)
    width = float(np.percentile(local, 90))
    pressure = np.clip(local / width, 0.05, 1.0)
    colour = DEFAULT_COLOUR
    if image is not None:
        rgb = np.median(image[rows, cols, :3].astype(np.float64), axis=0) / 255.0
        colour = (*rgb, 1.0)
    return Stroke(samples, pressure, width, colour)
