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

from dataclasses import dataclass
from functools import cached_property

import cv2
import igl
import numpy as np
from scipy import ndimage

from sheetanim.errors import InputError
from sheetanim.render import FrameBuffers

SILHOUETTE = "silhouette"
OCCLUDING = "occluding"
CURVE_KINDS = (SILHOUETTE, OCCLUDING)

_KIND_CODES = {1: SILHOUETTE, 2: OCCLUDING}
# 8-neighbourhood as (dy, dx); the first four are the 4-neighbours.
_RIM_RATIO = 3.0
_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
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
        p = np.asarray(self.points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or not np.all(np.isfinite(p)):
            raise InputError(f"expected finite (n >= 2, 2) points, got {p.shape}",
                             argument="points")
        if self.kind not in CURVE_KINDS:
            raise InputError(f"expected one of {CURVE_KINDS}, got {self.kind!r}",
                             argument="kind")
        if not self.bezier_error_px > 0:
            raise InputError(f"expected a positive tolerance, got {self.bezier_error_px}",
                             argument="bezier_error_px")
        p.setflags(write=False)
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
        segments = igl.fit_cubic_bezier(np.ascontiguousarray(p), self.bezier_error_px ** 2)
        out = np.array(segments, dtype=np.float64).reshape(-1, 4, 2)
        out.setflags(write=False)
        return out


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


def _gather(depth: np.ndarray, ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Depth at integer pixel coordinates, ``inf`` outside the image."""
    h, w = depth.shape
    inside = (ys >= 0) & (ys < h) & (xs >= 0) & (xs < w)
    values = depth[np.clip(ys, 0, h - 1), np.clip(xs, 0, w - 1)]
    return np.where(inside, values, np.inf)


def _jump_excess(far: np.ndarray, near: np.ndarray, near_beyond: np.ndarray) -> np.ndarray:
    """How far ``far`` lies behind the near surface extrapolated one pixel past its edge.

    Hand-written: a plain depth difference mistakes the steep but continuous depth at a
    surface's rim for an occlusion (a sphere of radius r seen at pixel size s steps about
    sqrt(2 r s) between its outermost pixels). Subtracting the near surface's own step toward
    its edge (from ``near_beyond`` to ``near``, when it recedes) leaves only the
    discontinuity. Where the jump is under ``_RIM_RATIO`` times that
    step it is taken for the rim itself, whatever the scale: the depth of a smooth convex rim
    sampled at pixel centres grows like sqrt(distance to the rim), and its outermost step is
    at most 1 / (sqrt(2) - 1) ~ 2.4 times the step before it.
    """
    with np.errstate(invalid="ignore"):  # inf - inf where both pixels are background
        step = near - near_beyond
        slope = np.where(step > 0, step, 0.0)  # nan (both background) compares False
        gap = far - near
        return np.where(gap > _RIM_RATIO * slope, gap - slope, 0.0)


def occluded_edge_pixels(buffers: FrameBuffers, depth_jump: float) -> np.ndarray:
    """(H, W) bool: covered pixels just behind a depth jump (a 4-neighbour is in front).

    A bone folding over itself (an arm bent toward the camera, a foot seen from the front)
    shows one bone id on both sides of an occluding edge. Taking the farther pixel of every
    jump out of its bone's region turns that edge into an ordinary region boundary, which the
    tracer then classifies like any other. Removing the farther pixel of a jump between two
    bones changes nothing: the hidden side of such an edge is never drawn.
    """
    return _occluded_edges(np.ascontiguousarray(buffers.depth), buffers.mask, depth_jump)


def _occluded_edges(depth: np.ndarray, mask: np.ndarray, depth_jump: float) -> np.ndarray:
    # Cheap superset first (a 4-neighbour nearer by more than the jump), exact test after.
    nearest = cv2.erode(depth, _CROSS, borderType=cv2.BORDER_REPLICATE)
    with np.errstate(invalid="ignore"):  # inf - inf on the background
        candidates = (depth - nearest > depth_jump) & mask
    ys, xs = np.nonzero(candidates)
    far = depth[ys, xs]
    back = np.zeros(len(ys), dtype=bool)
    for dy, dx in _NEIGHBOURS[:4]:
        near = _gather(depth, ys + dy, xs + dx)
        beyond = _gather(depth, ys + 2 * dy, xs + 2 * dx)
        back |= _jump_excess(far, near, beyond) > depth_jump
    out = np.zeros_like(mask)
    out[ys[back], xs[back]] = True
    return out


def _classify(ys: np.ndarray, xs: np.ndarray, bones: np.ndarray, ids: np.ndarray,
              depth: np.ndarray, removed: np.ndarray | None,
              depth_jump: float) -> tuple[np.ndarray, np.ndarray]:
    """Kind code (0 none, 1 silhouette, 2 occluding) and edge position of boundary pixels."""
    h, w = ids.shape
    ny = ys[:, None] + _NEIGHBOURS[:, 0]
    nx = xs[:, None] + _NEIGHBOURS[:, 1]
    inside_image = (ny >= 0) & (ny < h) & (nx >= 0) & (nx < w)
    cy, cx = np.clip(ny, 0, h - 1), np.clip(nx, 0, w - 1)
    n_ids = np.where(inside_image, ids[cy, cx], -1)
    outside = n_ids != bones[:, None]
    if removed is not None:
        outside |= removed[cy, cx] & inside_image
    background = n_ids < 0
    near = depth[ys, xs][:, None]
    beyond = _gather(depth, ys[:, None] - _NEIGHBOURS[:, 0], xs[:, None] - _NEIGHBOURS[:, 1])
    farther = _jump_excess(depth[cy, cx], near, beyond) > depth_jump
    occluding = outside & ~background & farther
    silhouette = outside & background
    kind = np.where(silhouette.any(axis=1), 1, np.where(occluding.any(axis=1), 2, 0))
    # Put each point on the pixel edge it borders: half a pixel toward the neighbours that
    # decided its kind, from the pixel centre.
    chosen = np.where((kind == 1)[:, None], silhouette, occluding).astype(np.float64)
    weight = np.maximum(chosen.sum(axis=1, keepdims=True), 1.0)
    shift = (chosen @ _NEIGHBOURS[:, ::-1]) / weight
    norm = np.linalg.norm(shift, axis=1, keepdims=True)
    shift = np.where(norm > 0, 0.5 * shift / np.maximum(norm, 1e-12), 0.0)
    positions = np.column_stack([xs + 0.5, ys + 0.5]) + shift
    return kind, positions


def _runs(kind: np.ndarray) -> list[tuple[int, int, int, bool]]:
    """Maximal runs of equal non-zero kind around a closed loop.

    Returns ``(start, stop, kind, closed)`` with indices into the loop rolled so that no run
    wraps around (``start``/``stop`` refer to the rolled order, see the caller).
    """
    if np.all(kind == kind[0]):
        return [(0, len(kind), int(kind[0]), True)] if kind[0] else []
    cuts = np.flatnonzero(kind != np.roll(kind, 1))
    bounds = np.append(cuts, cuts[0] + len(kind))
    return [(int(a), int(b), int(kind[a]), False)
            for a, b in zip(bounds[:-1], bounds[1:], strict=True) if kind[a]]


def _resample(points: np.ndarray, closed: bool, spacing: float) -> np.ndarray | None:
    """Uniform arc-length samples, as close to ``spacing`` apart as a whole count allows."""
    path = np.vstack([points, points[:1]]) if closed else points
    step = np.diff(path, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(step[:, 0], step[:, 1]))])
    total = s[-1]
    if total <= 0:
        return None
    if closed:
        n = max(3, int(round(total / spacing)))
        t = np.arange(n) * (total / n)
    else:
        n = max(2, int(round(total / spacing)) + 1)
        t = np.linspace(0.0, total, n)
    return np.column_stack([np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])])


def extract_bone_curves(
    buffers: FrameBuffers,
    *,
    depth_jump: float = 0.05,
    spacing_px: float = 2.0,
    bezier_error_px: float = 1.0,
    min_length_px: float = 4.0,
    smoothing_px: float = 1.0,
    self_occlusion: bool = True,
) -> FrameCurves:
    """Trace the silhouette and interior occluding contours of every bone.

    Parameters
    ----------
    buffers : FrameBuffers
        Depth and bone ids of one rendered frame.
    depth_jump : float
        Smallest view-depth step, metres, between neighbouring pixels that counts as one
        surface occluding another. Must exceed the depth change between neighbouring pixels
        of one continuous surface (steepest near the silhouette).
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
    curves: list[BoneCurve] = []
    bx, by, bw, bh = cv2.boundingRect(buffers.mask.view(np.uint8))
    if bw == 0:
        return FrameCurves((), w, h)
    # Work inside the figure's bounding box plus one pixel, so that everything outside the
    # crop is background and whole-image passes cost only the figure's area.
    top, left = max(by - 1, 0), max(bx - 1, 0)
    window = np.s_[top:min(by + bh + 1, h), left:min(bx + bw + 1, w)]
    ids, depth = buffers.bone_ids[window], np.ascontiguousarray(buffers.depth[window])
    removed = _occluded_edges(depth, ids >= 0, depth_jump) if self_occlusion else None
    regions = ids.astype(np.int32) + 1
    if removed is not None:
        regions[removed] = 0
    origin = np.array([left, top], dtype=np.float64)
    ch, cw = ids.shape
    loops: list[np.ndarray] = []
    loop_bones: list[int] = []
    for label, box in enumerate(ndimage.find_objects(regions), start=1):
        if box is None:
            continue
        y0, x0 = max(box[0].start - 1, 0), max(box[1].start - 1, 0)
        y1, x1 = min(box[0].stop + 1, ch), min(box[1].stop + 1, cw)
        crop = (regions[y0:y1, x0:x1] == label).astype(np.uint8)
        contours, _ = cv2.findContours(crop, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE,
                                       offset=(int(x0), int(y0)))
        for contour in contours:
            if len(contour) >= 3:
                loops.append(contour[:, 0, :])
                loop_bones.append(label - 1)
    if not loops:
        return FrameCurves((), w, h)
    # Classify the boundary pixels of every loop in one vectorised pass.
    lengths = np.array([len(loop) for loop in loops])
    xy = np.concatenate(loops)
    kinds, positions = _classify(xy[:, 1], xy[:, 0], np.repeat(loop_bones, lengths), ids,
                                 depth, removed, depth_jump)
    positions += origin
    ends = np.cumsum(lengths)
    for bone, stop_all, n in zip(loop_bones, ends, lengths, strict=True):
        kind = kinds[stop_all - n:stop_all]
        runs = _runs(kind)
        if not runs:
            continue
        shift = runs[0][0]
        loop_positions = np.roll(positions[stop_all - n:stop_all], -shift, axis=0)
        for start, stop, code, closed in runs:
            raw = loop_positions[start - shift:stop - shift]
            if smoothing_px > 0 and len(raw) > 2:
                raw = ndimage.gaussian_filter1d(raw, smoothing_px, axis=0,
                                                mode="wrap" if closed else "nearest")
            points = _resample(raw, closed, spacing_px)
            if points is None:
                continue
            curve = BoneCurve(bone, _KIND_CODES[code], points, closed, bezier_error_px)
            if curve.length >= min_length_px:
                curves.append(curve)
    return FrameCurves(tuple(curves), w, h)
