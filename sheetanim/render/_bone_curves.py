"""Boundary curves of a rendered frame, grouped by bone (paper section 5.1).

Given the depth and bone-id buffers of a posed mesh, every bone's visible region is traced
and each boundary pixel is classified by what lies just outside it:

* background: the outer silhouette (kind ``"silhouette"``);
* a surface farther away by more than ``depth_jump``, of another bone or of the same bone
  across a fold: an interior occluding contour of this bone (kind ``"occluding"``);
* anything else (the surface continues across a joint seam, or this bone is the hidden side
  of an occlusion): not drawn.

Runs of drawn points become ordered polylines, smoothed a little to remove the pixel
staircase, resampled at uniform arc length and fitted with cubic Bezier splines. Pure
numpy / OpenCV / scipy: no GL here.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import shortest_path

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.render._renderer import FrameBuffers

SILHOUETTE = "silhouette"
OCCLUDING = "occluding"
CURVE_KINDS = (SILHOUETTE, OCCLUDING)

_KIND_CODES = {1: SILHOUETTE, 2: OCCLUDING}
#: Depth step (metres) between two parts that never join along the surface which makes the
#: nearer one's edge an occluding contour (:func:`extract_bone_curves`'s ``crossing_jump``).
CROSSING_JUMP_M = 0.01
_PAD = 2  # background border around the working window: neighbour lookups reach 2 pixels
_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
_SQUARE = np.ones((3, 3), np.uint8)
# 8-neighbourhood as (dy, dx); the first four are the 4-neighbours.
_NEIGHBOURS = np.array([(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)])


@dataclass(frozen=True, eq=False)
class BoneCurve:
    """One ordered boundary curve of one bone.

    Parameters
    ----------
    bone : int
        Joint index of the bone whose region the curve bounds.
    kind : str
        ``"silhouette"`` (against the background) or ``"occluding"`` (in front of a farther
        surface).
    points : (n, 2) float64
        Samples in pixel coordinates (x right, y down, origin at the image's top-left
        corner), uniformly spaced along the curve. A closed curve does not repeat its first
        point.
    closed : bool
        Whether the last point joins back to the first.
    bezier_error_px : float
        Largest distance, pixels, the Bezier fit may stray from ``points``.
    """

    bone: int
    kind: str
    points: np.ndarray
    closed: bool
    bezier_error_px: float = 1.0

    def __post_init__(self) -> None:
        # Traced anew for every curve of every frame: made read-only, not copied.
        p = array_of_shape(frozen_array(self.points, copy=False), ("n", 2), "points", finite=True,
                           min_len=2, what="points")
        if self.kind not in CURVE_KINDS:
            raise InputError(f"expected one of {CURVE_KINDS}, got {self.kind!r}",
                             argument="kind")
        if not self.bezier_error_px > 0:
            raise InputError(f"expected a positive tolerance, got {self.bezier_error_px}",
                             argument="bezier_error_px")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "bone", int(self.bone))
        object.__setattr__(self, "closed", bool(self.closed))

    @cached_property
    def length(self) -> float:
        """Arc length in pixels (including the closing segment of a closed curve)."""
        p = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

    @cached_property
    def beziers(self) -> np.ndarray:
        """(k, 4, 2) float64: G1-continuous cubic Bezier segments, control points in order.

        Fitted with libigl's ``fit_cubic_bezier`` (Schneider 1990), which takes a squared
        error bound and treats a point list whose ends coincide as closed.
        """
        p = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        if not self.closed and np.array_equal(p[0], p[-1]):
            p = p[:-1]  # an open curve ending where it began would be fitted as closed
        if len(p) < 2 or np.array_equal(p[0], p[-1]):
            return np.repeat(self.points[:1], 4, axis=0)[None]
        import igl  # only for vector output; export workers start faster without it

        segments = igl.fit_cubic_bezier(np.ascontiguousarray(p), self.bezier_error_px ** 2)
        return frozen_array(segments, copy=False).reshape(-1, 4, 2)


@dataclass(frozen=True, eq=False)
class FrameCurves:
    """Every boundary curve of one frame.

    Parameters
    ----------
    curves : tuple of BoneCurve
        In order of bone, then of tracing.
    width, height : int
        Size of the image the curves were traced in, pixels.
    """

    curves: tuple[BoneCurve, ...]
    width: int
    height: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "curves", tuple(self.curves))

    def __len__(self) -> int:
        return len(self.curves)

    def __iter__(self):
        return iter(self.curves)

    def by_bone(self) -> dict[int, tuple[BoneCurve, ...]]:
        """Curves grouped by bone index (bones without curves are absent)."""
        groups: dict[int, list[BoneCurve]] = {}
        for curve in self.curves:
            groups.setdefault(curve.bone, []).append(curve)
        return {bone: tuple(cs) for bone, cs in groups.items()}

    def of_kind(self, kind: str) -> tuple[BoneCurve, ...]:
        """The curves of one kind, ``"silhouette"`` or ``"occluding"``."""
        if kind not in CURVE_KINDS:
            raise InputError(f"expected one of {CURVE_KINDS}, got {kind!r}", argument="kind")
        return tuple(c for c in self.curves if c.kind == kind)

    def all_points(self) -> np.ndarray:
        """(N, 2) float64: the samples of every curve, concatenated."""
        if not self.curves:
            return np.zeros((0, 2))
        return np.concatenate([c.points for c in self.curves])

    def all_bones(self) -> np.ndarray:
        """(N,) int64: the bone of each row of :meth:`all_points`."""
        if not self.curves:
            return np.zeros(0, dtype=np.int64)
        return np.concatenate([np.full(len(c.points), c.bone) for c in self.curves])


def _jump_excess(far: np.ndarray, near: np.ndarray, far_beyond: np.ndarray) -> np.ndarray:
    """How far the far surface, extended under the near pixel, lies behind it.

    Hand-written: a plain depth difference between neighbours mistakes steep but continuous
    depth for an occlusion (the rim of a sphere of radius r seen at pixel size s steps about
    sqrt(2 r s) between its outermost pixels; a plane seen nearly edge-on steps evenly).
    Extrapolating the far surface one pixel toward the near one, from its own step
    ``far_beyond -> far`` (when it recedes), leaves only the discontinuity: on a steep plane
    the steps cancel, along a convex rim each step outward is larger than the last, and a
    far pixel with background beyond it is the rim itself, never a surface behind.
    """
    with np.errstate(invalid="ignore"):  # inf - inf where pixels are background
        step = far_beyond - far
        slope = np.where(step > 0, step, 0.0)  # nan (both background) compares False
        return (far - near) - slope


@dataclass(frozen=True)
class _Window:
    """The figure's bounding box, padded with ``_PAD`` background pixels on every side.

    Padding lets every neighbour lookup of a covered pixel (up to two steps away) index the
    flattened arrays directly, without bounds checks.
    """

    ids: np.ndarray
    depth: np.ndarray
    origin: np.ndarray  # (2,) image (x, y) of the padded window's top-left pixel

    @classmethod
    def around(cls, buffers: FrameBuffers) -> _Window | None:
        bx, by, bw, bh = cv2.boundingRect(buffers.mask.view(np.uint8))
        if bw == 0:
            return None
        ids = np.full((bh + 2 * _PAD, bw + 2 * _PAD), -1, dtype=np.int16)
        depth = np.full(ids.shape, np.inf, dtype=np.float32)
        ids[_PAD:-_PAD, _PAD:-_PAD] = buffers.bone_ids[by:by + bh, bx:bx + bw]
        depth[_PAD:-_PAD, _PAD:-_PAD] = buffers.depth[by:by + bh, bx:bx + bw]
        return cls(ids, depth, np.array([bx - _PAD, by - _PAD], dtype=np.float64))

    def offsets(self, neighbours: np.ndarray) -> np.ndarray:
        """Flat-index offsets of (dy, dx) steps."""
        return neighbours[:, 0] * self.ids.shape[1] + neighbours[:, 1]


def occluded_edge_pixels(buffers: FrameBuffers, depth_jump: float) -> np.ndarray:
    """(H, W) bool: covered pixels just behind a depth jump (an 8-neighbour is in front).

    A bone folding over itself (an arm bent toward the camera, a foot seen from the front)
    shows one bone id on both sides of an occluding edge. Taking the farther pixel of every
    jump out of its bone's region turns that edge into an ordinary region boundary, which the
    tracer then classifies like any other. Removing the farther pixel of a jump between two
    bones changes nothing: the hidden side of such an edge is never drawn.
    """
    out = np.zeros(buffers.bone_ids.shape, dtype=bool)
    window = _Window.around(buffers)
    if window is None:
        return out
    flat = _occluded_edges(window, depth_jump)
    ys, xs = np.divmod(flat, window.ids.shape[1])
    out[ys + int(window.origin[1]), xs + int(window.origin[0])] = True
    return out


def _occluded_edges(window: _Window, depth_jump: float) -> np.ndarray:
    """Flat indices into the window of the pixels :func:`occluded_edge_pixels` finds."""
    depth = window.depth
    # Cheap superset first (a neighbour nearer by more than the jump), exact test after.
    nearest = cv2.erode(depth, _SQUARE, borderType=cv2.BORDER_REPLICATE)
    with np.errstate(invalid="ignore"):  # inf - inf on the background
        candidates = np.flatnonzero((depth - nearest > depth_jump) & (window.ids >= 0))
    flat = depth.ravel()
    far = flat[candidates]
    back = np.zeros(len(candidates), dtype=bool)
    # All 8 directions: the removed pixels along a diagonal edge must be a 4-connected strip,
    # or the 8-connected tracer would join the two surfaces through the gaps.
    for step in window.offsets(_NEIGHBOURS):
        excess = _jump_excess(far, flat[candidates + step], flat[candidates - step])
        back |= excess > depth_jump
    return candidates[back]


def _region_boxes(regions: np.ndarray) -> list[tuple[int, int, int, int, int]]:
    """``(label, y0, y1, x0, x1)`` bounding box of every non-zero label, from its edges."""
    edge = cv2.dilate(regions, _CROSS) != cv2.erode(regions, _CROSS)
    flat = np.flatnonzero(edge & (regions > 0))
    labels = regions.ravel()[flat]
    order = np.argsort(labels, kind="stable")
    labels, flat = labels[order], flat[order]
    ys, xs = np.divmod(flat, regions.shape[1])
    starts = np.flatnonzero(np.r_[True, labels[1:] != labels[:-1]])
    boxes = zip(labels[starts], np.minimum.reduceat(ys, starts), np.maximum.reduceat(ys, starts),
                np.minimum.reduceat(xs, starts), np.maximum.reduceat(xs, starts), strict=True)
    return [(int(lab), int(y0), int(y1) + 1, int(x0), int(x1) + 1)
            for lab, y0, y1, x0, x1 in boxes]


def parts_apart(parents: np.ndarray) -> np.ndarray:
    """(J, J) bool: bone pairs more than two steps apart in the skeleton.

    Such parts never join along the surface (a forearm and the chest, one shin and the
    other), so any depth step between them is one in front of the other; nearer pairs (a
    joint's seam, the armpit, the two thighs at the crotch) meet continuously.
    """
    return _parts_apart(tuple(int(p) for p in np.asarray(parents).ravel())).copy()


@functools.lru_cache(maxsize=8)
def _parts_apart(parents: tuple[int, ...]) -> np.ndarray:
    """:func:`parts_apart` of one skeleton, worked out once (every frame asks for it)."""
    parents = np.asarray(parents, np.int64)
    children = np.flatnonzero(parents >= 0)
    graph = coo_matrix((np.ones(len(children)), (children, parents[children])),
                       shape=(len(parents), len(parents)))
    steps = shortest_path(graph, directed=False, unweighted=True)
    return steps > 2


def _classify(flat_index: np.ndarray, bones: np.ndarray, window: _Window,
              removed: np.ndarray, depth_jump: float, apart: np.ndarray | None = None,
              crossing_jump: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Kind code (0 none, 1 silhouette, 2 occluding) and edge position of boundary pixels.

    Positions are in window pixel coordinates (pixel centres at +0.5), moved half a pixel
    from the pixel centre toward the neighbours that decided the kind, i.e. onto the edge.
    Between bones ``apart`` (J, J) bool marks, a step of ``crossing_jump`` is occluding.
    """
    steps = window.offsets(_NEIGHBOURS)
    neighbour = flat_index[:, None] + steps
    ids, depth = window.ids.ravel(), window.depth.ravel()
    n_ids = ids[neighbour]
    outside = (n_ids != bones[:, None]) | removed[neighbour]
    background = n_ids < 0
    limit = depth_jump
    if apart is not None:
        # Row and column 0 stand for the background (id -1) and bones the skeleton lacks.
        size = len(apart) + 1
        table = np.zeros((size, size), dtype=bool)
        table[1:, 1:] = apart
        row = np.where(bones < len(apart), bones + 1, 0)
        col = np.where(n_ids < len(apart), n_ids + 1, 0)
        limit = np.where(table[row[:, None], col], crossing_jump, depth_jump)
    farther = _jump_excess(depth[neighbour], depth[flat_index][:, None],
                           depth[neighbour + steps]) > limit
    occluding = outside & ~background & farther
    silhouette = outside & background
    is_silhouette = silhouette.any(axis=1)
    is_occluding = occluding.any(axis=1)
    kind = np.where(is_silhouette, 1, np.where(is_occluding, 2, 0))
    chosen = np.where(is_silhouette[:, None], silhouette,
                      np.where(is_occluding[:, None], occluding, outside)).astype(np.float64)
    shift = chosen @ _NEIGHBOURS[:, ::-1]
    norm = np.hypot(shift[:, 0], shift[:, 1])[:, None]
    shift = np.where(norm > 0, 0.5 * shift / np.maximum(norm, 1e-12), 0.0)
    ys, xs = np.divmod(flat_index, window.ids.shape[1])
    return kind, np.column_stack([xs + 0.5, ys + 0.5]) + shift


def _smooth_loops(points: np.ndarray, starts: np.ndarray, lengths: np.ndarray,
                  sigma: float) -> np.ndarray:
    """Gaussian-smooth every closed loop of a concatenation of loops, wrapping within each.

    Hand-written so that all loops are filtered in one vectorised pass instead of one scipy
    call per loop.
    """
    radius = int(np.ceil(3 * sigma))
    taps = np.arange(-radius, radius + 1)
    weights = np.exp(-0.5 * (taps / sigma) ** 2)
    weights /= weights.sum()
    loop_start = np.repeat(starts, lengths)
    loop_length = np.repeat(lengths, lengths)
    local = np.arange(len(points)) - loop_start
    out = np.zeros_like(points)
    for tap, weight in zip(taps, weights, strict=True):
        out += weight * points[loop_start + (local + tap) % loop_length]
    return out


def _runs(kind: np.ndarray) -> list[tuple[int, int, int, bool]]:
    """Maximal runs of equal non-zero kind around a closed loop, ``(start, stop, kind, closed)``.

    ``stop`` may exceed the loop length for a run that wraps past the loop's first point.
    """
    if np.all(kind == kind[0]):
        return [(0, len(kind), int(kind[0]), True)] if kind[0] else []
    cuts = np.flatnonzero(kind != np.roll(kind, 1))
    bounds = np.append(cuts, cuts[0] + len(kind))
    return [(int(a), int(b), int(kind[a]), False)
            for a, b in itertools.pairwise(bounds) if kind[a]]


def _resample_runs(points: np.ndarray, runs: list[np.ndarray], closed: list[bool],
                   spacing: float, min_length: float):
    """Uniform arc-length samples of many polylines at once.

    Each run is given by indices into ``points``; a closed run repeats its first index at
    the end. Samples are as close to ``spacing`` apart as a whole count allows. Runs are laid
    end to end on one arc-length axis, each shifted past the previous one, so that two
    ``np.interp`` calls resample them all. Yields ``(run number, samples)`` for the runs at
    least ``min_length`` long.
    """
    index = np.concatenate(runs)
    sizes = np.array([len(r) for r in runs])
    first = np.cumsum(sizes) - sizes
    path = points[index]
    step = np.hypot(*np.diff(path, axis=0).T)
    step[first[1:] - 1] = 0.0  # no length between the end of a run and the next start
    arc = np.r_[0.0, np.cumsum(step)]
    totals = arc[first + sizes - 1] - arc[first]
    is_closed = np.array(closed)
    counts = np.where(is_closed, np.maximum(3, np.round(totals / spacing)),
                      np.maximum(2, np.round(totals / spacing) + 1)).astype(np.int64)
    keep = totals >= max(min_length, 1e-9)
    # Lay run k on [offset_k, offset_k + total_k], with a gap of 1 before the next run.
    offsets = np.cumsum(np.r_[0.0, totals[:-1] + 1.0]) - arc[first]
    axis = arc + np.repeat(offsets, sizes)
    intervals = np.where(is_closed, totals / counts, totals / np.maximum(counts - 1, 1))
    kept = np.flatnonzero(keep)
    n = counts[kept]
    local = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    t = np.repeat(offsets[kept] + arc[first[kept]], n) + local * np.repeat(intervals[kept], n)
    x = np.interp(t, axis, path[:, 0])
    y = np.interp(t, axis, path[:, 1])
    samples = np.column_stack([x, y])
    bounds = np.cumsum(n) - n
    for k, start, count in zip(kept, bounds, n, strict=True):
        yield int(k), samples[start:start + count]


def extract_bone_curves(
    buffers: FrameBuffers,
    *,
    depth_jump: float = 0.05,
    spacing_px: float = 2.0,
    bezier_error_px: float = 1.0,
    min_length_px: float = 4.0,
    smoothing_px: float = 1.0,
    self_occlusion: bool = True,
    parents: np.ndarray | None = None,
    crossing_jump: float = CROSSING_JUMP_M,
) -> FrameCurves:
    """Trace the silhouette and interior occluding contours of every bone.

    Parameters
    ----------
    buffers : FrameBuffers
        Depth and bone ids of one rendered frame.
    depth_jump : float
        Smallest depth gap, metres of view depth, between a pixel and the surface beyond its
        edge (extrapolated one pixel from that surface's own slope) that counts as the pixel
        occluding it. Continuous surfaces, even steep ones near their rims, stay under it;
        the default suits human-sized figures (a forearm resting on the chest is ~0.1 m in
        front of it).
    spacing_px : float
        Distance between consecutive output samples along each curve, pixels.
    bezier_error_px : float
        Tolerance of the Bezier fit (see :attr:`BoneCurve.beziers`), pixels.
    min_length_px : float
        Curves shorter than this, pixels, are dropped.
    smoothing_px : float
        Standard deviation, in raw boundary samples (about a pixel each), of the Gaussian
        that smooths the pixel staircase before resampling; 0 keeps the raw edge points.
    self_occlusion : bool
        Also find occluding contours within one bone's region (folds), from depth jumps.
    parents : (J,) int, optional
        The skeleton's parent indices (-1 at the root). Given, a border between two bones
        more than two steps apart (:func:`parts_apart`: an arm held in front of the body, a
        leg crossing the other) is an occluding contour from a step of ``crossing_jump``:
        such parts never join along the surface, so however close in front the arm is, its
        line is drawn.
    crossing_jump : float
        That step, metres of view depth.

    Returns
    -------
    FrameCurves
    """
    if not isinstance(buffers, FrameBuffers):
        raise InputError(f"expected FrameBuffers, got {type(buffers).__name__}",
                         argument="buffers")
    for name, value in (("depth_jump", depth_jump), ("spacing_px", spacing_px),
                        ("bezier_error_px", bezier_error_px)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"expected a positive number, got {value!r}", argument=name)
    for name, value in (("min_length_px", min_length_px), ("smoothing_px", smoothing_px)):
        if not (np.isfinite(value) and value >= 0):
            raise InputError(f"expected a non-negative number, got {value!r}", argument=name)
    h, w = buffers.bone_ids.shape
    window = _Window.around(buffers)
    if window is None:
        return FrameCurves((), w, h)
    removed = np.zeros(window.ids.size, dtype=bool)
    if self_occlusion:
        removed[_occluded_edges(window, depth_jump)] = True
    regions = window.ids + np.int16(1)
    regions.ravel()[removed] = 0
    width = window.ids.shape[1]
    loops: list[np.ndarray] = []
    loop_bones: list[int] = []
    for label, y0, y1, x0, x1 in _region_boxes(regions):
        crop = (regions[y0 - 1:y1 + 1, x0 - 1:x1 + 1] == label).view(np.uint8)
        contours, _ = cv2.findContours(crop, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE,
                                       offset=(x0 - 1, y0 - 1))
        for contour in contours:
            if len(contour) >= 3:
                loops.append(contour[:, 0, 1] * width + contour[:, 0, 0])
                loop_bones.append(label - 1)
    if not loops:
        return FrameCurves((), w, h)
    # Classify and smooth the boundary pixels of every loop in one vectorised pass.
    lengths = np.array([len(loop) for loop in loops])
    starts = np.cumsum(lengths) - lengths
    apart = None if parents is None else _parts_apart(
        tuple(int(p) for p in np.asarray(parents).ravel()))
    kinds, positions = _classify(np.concatenate(loops), np.repeat(loop_bones, lengths),
                                 window, removed, depth_jump, apart, crossing_jump)
    positions += window.origin
    if smoothing_px > 0:
        positions = _smooth_loops(positions, starts, lengths, smoothing_px)
    runs, run_bones, run_kinds, run_closed = [], [], [], []
    for bone, start, n in zip(loop_bones, starts, lengths, strict=True):
        for a, b, code, closed in _runs(kinds[start:start + n]):
            local = np.arange(a, b + 1 if closed else b) % n
            runs.append(start + local)
            run_bones.append(bone)
            run_kinds.append(_KIND_CODES[code])
            run_closed.append(closed)
    if not runs:
        return FrameCurves((), w, h)
    curves = [BoneCurve(run_bones[k], run_kinds[k], points, run_closed[k], bezier_error_px)
              for k, points in _resample_runs(positions, runs, run_closed, spacing_px,
                                              min_length_px)]
    return FrameCurves(tuple(curves), w, h)
