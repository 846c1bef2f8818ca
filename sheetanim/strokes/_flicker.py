"""Flicker: how much of the line drawing changes between frames beyond the body's own motion.

Issue 5 item 9: the share of stroke pixels that change between consecutive frames beyond what
the body's own motion moves. Frames ``t`` and ``t + 1`` are compared in three steps.

1. **The body's motion, point by point.** Every boundary-curve sample of frame ``t`` moves
   with the mesh surface around it: a weighted least-squares affine map
   (:func:`local_motion`) of the projected vertices of the curve's bone nearest to the sample
   (:data:`MOTION_NEIGHBOURS` of them, Gaussian weights), from ``t``'s projection to
   ``t + 1``'s. It follows bending joints and stretching skin, which one rigid motion per bone
   cannot; near a silhouette the vertices are those of the rim, so the outline moves with the
   rim (a rim sliding over a turning surface is off by a second-order amount).
2. **Where the body's outline is carried.** Frame ``t``'s curves moved this way should land on
   frame ``t + 1``'s curves. Where they do (within ``tolerance_px``), the motion explains the
   outline, and any change of the strokes there is the strokes' own. Where they do not (a
   contour opening or closing as an arm passes the torso, a silhouette changing shape as a
   limb swings out of the image plane), the outline itself changed: strokes drawn there had
   to change, and they are left out of the measure (both numerator and denominator). Stroke
   pixels belong to the nearest curve sample of their own frame.
3. **What changed.** Frame ``t``'s stroke coverage, each pixel moved with the affine map of its
   nearest curve sample (bilinear splatting), is compared with frame ``t + 1``'s coverage:

       flicker = (sum A [grow(W) < c] + sum W [grow(A) < c]) / (sum A + sum W)

   over the counted pixels, with ``W`` the carried coverage of ``t``, ``A`` that of ``t + 1``,
   ``grow`` a grey dilation by ``tolerance_px`` and ``c`` = :data:`EXPLAINED_COVERAGE`: coverage
   counts as changed where the other frame draws (almost) nothing within the tolerance.
   Weighing coverage against a low presence threshold keeps anti-aliased hairlines that move
   by a fraction of a pixel (and so spread or gather their coverage) from counting.

0 is a drawing that moves exactly with the body, 1 one that shares nothing with it. A plain
redraw of the boundary curves scores close to 0 (its lines are the outline); strokes
synthesized anew each frame score higher even when every frame lies right on its curves: the
strokes split, end and wobble differently. :attr:`FlickerComparison.counted_share` says how
much of the drawing the measure covered.

The local affine fit, the carried-outline test and the splatting are hand-written on numpy,
scipy (``cKDTree``) and OpenCV (dilation).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
from scipy.spatial import cKDTree

from sheetanim.errors import InputError
from sheetanim.render import FrameCurves
from sheetanim.strokes._temporal_smoothing import FramePose

EXPLAINED_COVERAGE = 0.1
"""Coverage within the tolerance from which the other frame counts as drawing there too."""

MOTION_NEIGHBOURS = 12
"""Projected vertices of a bone that the local motion at a point is fitted to."""


def stroke_alpha(layer: np.ndarray) -> np.ndarray:
    """(H, W) float32 in [0, 1]: the coverage of an RGBA (or alpha-only uint8) stroke layer."""
    layer = np.asarray(layer)
    if layer.ndim == 3 and layer.shape[2] == 4:
        alpha = layer[..., 3]
    elif layer.ndim == 2:
        alpha = layer
    else:
        raise InputError(f"expected an (H, W, 4) RGBA layer or an (H, W) alpha, got "
                         f"{layer.shape}", argument="layer")
    if alpha.dtype != np.uint8:
        raise InputError(f"expected uint8 alpha, got {alpha.dtype}", argument="layer")
    return alpha.astype(np.float32) / np.float32(255.0)


@dataclass(frozen=True, eq=False)
class FlickerFrame:
    """One frame as the flicker measure sees it.

    Parameters
    ----------
    lines : (H, W, 4) uint8 or (H, W) uint8
        The stroke layer (RGBA or alpha).
    curves : FrameCurves
        The frame's boundary curves, same pixels.
    pose : FramePose
        The frame's projected vertices (the body's motion comes from them).
    """

    lines: np.ndarray
    curves: FrameCurves
    pose: FramePose

    def __post_init__(self) -> None:
        if not isinstance(self.curves, FrameCurves):
            raise InputError(f"expected FrameCurves, got {type(self.curves).__name__}",
                             argument="curves")
        if not isinstance(self.pose, FramePose):
            raise InputError(f"expected a FramePose, got {type(self.pose).__name__}",
                             argument="pose")

    @cached_property
    def alpha(self) -> np.ndarray:
        """(H, W) float32 stroke coverage."""
        return stroke_alpha(self.lines)

    @cached_property
    def curve_points(self) -> np.ndarray:
        """(N, 2) float64 every curve sample."""
        return self.curves.all_points()

    @cached_property
    def curve_bones(self) -> np.ndarray:
        """(N,) int64 the bone of each curve sample."""
        return self.curves.all_bones()


def local_motion(before: FramePose, after: FramePose, points: np.ndarray,
                 bones: np.ndarray) -> np.ndarray:
    """(N, 2, 3) float64: the body's motion around each point, as an affine map.

    ``[A | b]`` takes a pixel near ``points[k]`` in ``before`` to where the surface of bone
    ``bones[k]`` there is in ``after``: the weighted least-squares affine fit of the bone's
    :data:`MOTION_NEIGHBOURS` nearest projected vertices (Gaussian weights with the
    neighbourhood's median distance as scale). Degenerate neighbourhoods (a bone with too few
    vertices, or vertices in a line) fall back to their weighted mean translation.
    """
    points = np.asarray(points, np.float64).reshape(-1, 2)
    bones = np.asarray(bones, np.int64).reshape(-1)
    out = np.zeros((len(points), 2, 3))
    out[:, 0, 0] = out[:, 1, 1] = 1.0
    if before.vertex_pixels.shape != after.vertex_pixels.shape:
        raise InputError("expected two poses of one mesh", argument="after")
    groups = before.bone_vertices
    every = np.arange(len(before.vertex_pixels))
    for bone in np.unique(bones):
        rows = np.flatnonzero(bones == bone)
        idx = groups.get(int(bone), every)
        if len(idx) < 3:
            idx = every
        source, target = before.vertex_pixels[idx], after.vertex_pixels[idx]
        k = min(MOTION_NEIGHBOURS, len(idx))
        dist, near = cKDTree(source).query(points[rows], k=k)
        dist, near = dist.reshape(len(rows), k), near.reshape(len(rows), k)
        scale = np.maximum(np.median(dist, axis=1, keepdims=True), 0.5)
        weight = np.exp(-0.5 * (dist / scale) ** 2)
        weight /= weight.sum(axis=1, keepdims=True)
        p, q = source[near], target[near]
        pm = np.einsum("nk,nkd->nd", weight, p)
        qm = np.einsum("nk,nkd->nd", weight, q)
        pc, qc = p - pm[:, None], q - qm[:, None]
        cov = np.einsum("nk,nka,nkb->nab", weight, pc, pc)
        cross = np.einsum("nk,nka,nkb->nab", weight, qc, pc)
        # Ridge towards the identity keeps thin neighbourhoods (a row of rim vertices) from
        # inventing a stretch across the row.
        ridge = 1e-3 * np.maximum(np.trace(cov, axis1=1, axis2=2), 1e-9)[:, None, None]
        linear = np.linalg.solve(cov + ridge * np.eye(2),
                                 np.swapaxes(cross + ridge * np.eye(2), 1, 2))
        linear = np.swapaxes(linear, 1, 2)
        out[rows, :, :2] = linear
        out[rows, :, 2] = qm - np.einsum("nab,nb->na", linear, pm)
    return out


def _apply(affine: np.ndarray, points: np.ndarray) -> np.ndarray:
    return np.einsum("nab,nb->na", affine[:, :, :2], points) + affine[:, :, 2]


def _grow(alpha: np.ndarray, radius: float) -> np.ndarray:
    """Grey dilation by a disc: each pixel takes the largest coverage within ``radius``."""
    r = int(np.ceil(radius))
    if r <= 0:
        return alpha
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    return cv2.dilate(alpha, disc)


def _splat(shape: tuple[int, int], points: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Values dropped at sub-pixel points (pixel centres at +0.5), shared bilinearly."""
    out = np.zeros(shape, np.float32)
    h, w = shape
    base = np.floor(points - 0.5).astype(np.int64)
    frac = points - 0.5 - base
    for dx in (0, 1):
        for dy in (0, 1):
            x, y = base[:, 0] + dx, base[:, 1] + dy
            share = (frac[:, 0] if dx else 1 - frac[:, 0]) * (frac[:, 1] if dy else 1 - frac[:, 1])
            keep = (x >= 0) & (x < w) & (y >= 0) & (y < h)
            np.add.at(out, (y[keep], x[keep]), (values[keep] * share[keep]).astype(np.float32))
    return np.minimum(out, 1.0)


@dataclass(frozen=True, eq=False)
class FlickerComparison:
    """What changed from one frame to the next (see the module docstring).

    Parameters
    ----------
    carried : (H, W) float32
        The earlier frame's coverage moved with the body (``W``).
    drawn : (H, W) float32
        The later frame's coverage (``A``).
    new, gone : (H, W) float32
        Coverage of ``A`` (resp. ``W``) that the other frame does not draw, on counted pixels.
    excused_drawn, excused_carried : (H, W) bool
        Drawn (resp. carried) pixels left out because the outline there changed shape.
    """

    carried: np.ndarray
    drawn: np.ndarray
    new: np.ndarray
    gone: np.ndarray
    excused_drawn: np.ndarray
    excused_carried: np.ndarray

    @cached_property
    def counted(self) -> float:
        """Coverage the measure counts, both frames together."""
        return float(self.drawn[~self.excused_drawn].sum(dtype=np.float64)
                     + self.carried[~self.excused_carried].sum(dtype=np.float64))

    @cached_property
    def value(self) -> float:
        """The flicker in [0, 1]; 0 when nothing is counted."""
        if self.counted <= 0:
            return 0.0
        return float((self.new.sum(dtype=np.float64) + self.gone.sum(dtype=np.float64))
                     / self.counted)

    @cached_property
    def counted_share(self) -> float:
        """Share of both frames' coverage on pixels the measure counts (1 when none drawn)."""
        total = float(self.drawn.sum(dtype=np.float64) + self.carried.sum(dtype=np.float64))
        return self.counted / total if total > 0 else 1.0


def _nearest(points: np.ndarray, ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
    return cKDTree(points).query(np.column_stack([xs + 0.5, ys + 0.5]))[1]


def compare_frames(before: FlickerFrame, after: FlickerFrame, *,
                   tolerance_px: float = 1.0) -> FlickerComparison:
    """Frame ``before``'s drawing carried to ``after`` and compared (module docstring).

    Parameters
    ----------
    before, after : FlickerFrame
        Consecutive frames (one image size, one mesh).
    tolerance_px : float
        Distance within which a carried pixel and a drawn one match, and within which a
        carried outline lands on the later one.
    """
    if not (np.isfinite(tolerance_px) and tolerance_px >= 0):
        raise InputError(f"expected a tolerance >= 0, got {tolerance_px!r}",
                         argument="tolerance_px")
    if before.alpha.shape != after.alpha.shape:
        raise InputError(f"expected layers of one size, got {before.alpha.shape} and "
                         f"{after.alpha.shape}", argument="after")
    shape = after.alpha.shape
    drawn = after.alpha
    carried = np.zeros(shape, np.float32)
    excused_carried = np.zeros(shape, bool)
    excused_drawn = np.zeros(shape, bool)
    ys, xs = np.nonzero(before.alpha)
    if len(ys) and len(before.curve_points):
        affine = local_motion(before.pose, after.pose, before.curve_points,
                              before.curve_bones)
        moved_curve = _apply(affine, before.curve_points)
        # A carried curve sample is explained where it lands on the later outline.
        if len(after.curve_points):
            gap, _ = cKDTree(after.curve_points).query(
                moved_curve, distance_upper_bound=tolerance_px + 1.0)
            explained = gap <= tolerance_px
        else:
            explained = np.zeros(len(moved_curve), bool)
        owner = _nearest(before.curve_points, ys, xs)
        pixels = np.column_stack([xs + 0.5, ys + 0.5])
        moved = _apply(affine[owner], pixels)
        values = before.alpha[ys, xs]
        carried = _splat(shape, moved, values)
        off = ~explained[owner]
        excused_carried = _splat(shape, moved[off], values[off]) > 0.5 * carried
        if len(after.curve_points):
            ay, ax = np.nonzero(drawn)
            if len(ay):
                back, _ = cKDTree(moved_curve).query(after.curve_points,
                                                     distance_upper_bound=tolerance_px + 1.0)
                explained_after = back <= tolerance_px
                nearest = _nearest(after.curve_points, ay, ax)
                excused_drawn[ay, ax] = ~explained_after[nearest]
    new = np.where((_grow(carried, tolerance_px) < EXPLAINED_COVERAGE) & ~excused_drawn,
                   drawn, np.float32(0))
    gone = np.where((_grow(drawn, tolerance_px) < EXPLAINED_COVERAGE) & ~excused_carried,
                    carried, np.float32(0))
    return FlickerComparison(carried, drawn, new, gone, excused_drawn, excused_carried)


def flicker_between(before: FlickerFrame, after: FlickerFrame, *,
                    tolerance_px: float = 1.0) -> float:
    """Flicker from one frame to the next, in [0, 1] (:func:`compare_frames`)."""
    return compare_frames(before, after, tolerance_px=tolerance_px).value


@dataclass(frozen=True)
class FlickerSummary:
    """Flicker over a run of frames.

    Parameters
    ----------
    mean : float
        Mean of :attr:`FlickerComparison.value` over consecutive pairs.
    counted_share : float
        Mean share of the drawing the measure counted.
    pairs : int
    """

    mean: float
    counted_share: float
    pairs: int


def summarize_flicker(frames: Iterable[FlickerFrame], *,
                      tolerance_px: float = 1.0) -> FlickerSummary:
    """Flicker over consecutive pairs of a stream of frames (only the previous one is kept)."""
    previous = None
    values, shares = [], []
    for frame in frames:
        if not isinstance(frame, FlickerFrame):
            raise InputError(f"expected FlickerFrame items, got {type(frame).__name__}",
                             argument="frames")
        if previous is not None:
            result = compare_frames(previous, frame, tolerance_px=tolerance_px)
            values.append(result.value)
            shares.append(result.counted_share)
        previous = frame
    if not values:
        return FlickerSummary(0.0, 1.0, 0)
    return FlickerSummary(float(np.mean(values)), float(np.mean(shares)), len(values))


def mean_flicker(frames: Iterable[FlickerFrame], *, tolerance_px: float = 1.0) -> float:
    """Mean flicker over consecutive pairs (0 for fewer than two frames)."""
    return summarize_flicker(frames, tolerance_px=tolerance_px).mean
