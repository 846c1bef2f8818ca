"""Flicker: how much of the line drawing changes between frames beyond the body's own motion.

Frame t's stroke coverage (the layer's alpha) is carried to frame t+1 by the rigid 2D motion
of the bone it draws (:func:`sheetanim.temporal_smoothing.bone_rigid_motion`, fitted to the
bone's projected vertices); a stroke pixel belongs to the bone of the nearest boundary curve
when the frame's curves are given (strokes are drawn along them), else of the nearest rendered
pixel. Coverage the motion
explains matches up within ``tolerance_px``; the rest flickered:

    flicker = (sum A [grow(W) < c] + sum W [grow(A) < c]) / (sum A + sum W)

with ``W`` the carried coverage of frame t, ``A`` frame t+1's, ``grow`` a grey dilation by
``tolerance_px`` and ``c`` = :data:`EXPLAINED_COVERAGE`: coverage counts as flicker where the
other frame draws (almost) nothing within the tolerance. 0 is a drawing that moves exactly
with the body, 1 one that shares nothing with it. Strokes drawn anew each frame score higher
even when each frame lies right on its curves: the strokes split, end and wobble differently.
Weighing coverage against a low presence threshold keeps anti-aliased hairlines that move by
a fraction of a pixel (and so spread or gather their coverage) from counting.
The measure is hand-written on numpy, OpenCV and scipy.
"""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import numpy as np
from scipy.ndimage import distance_transform_edt
from scipy.spatial import cKDTree

from sheetanim.bone_curves import FrameCurves
from sheetanim.errors import InputError
from sheetanim.temporal_smoothing import FramePose, bone_rigid_motion

EXPLAINED_COVERAGE = 0.1
"""Coverage within the tolerance from which the other frame counts as drawing there too."""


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


def _grow(alpha: np.ndarray, radius: float) -> np.ndarray:
    """Grey dilation by a disc: each pixel takes the largest coverage within ``radius``."""
    r = int(np.ceil(radius))
    if r <= 0:
        return alpha
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    return cv2.dilate(alpha, disc)


def stroke_owners(drawn: np.ndarray, curves: FrameCurves | None,
                  bone_ids: np.ndarray) -> np.ndarray:
    """(H, W) int64: the bone each drawn pixel draws, -1 elsewhere.

    The bone of the nearest boundary curve when the frame's curves are given (strokes are
    drawn along them, and where two bones' regions meet the curve still knows its bone), else
    of the nearest rendered pixel.
    """
    owner = np.full(drawn.shape, -1, np.int64)
    ys, xs = np.nonzero(drawn)
    if not len(ys):
        return owner
    if curves is not None and len(curves):
        points = np.vstack([c.points for c in curves])
        bones = np.concatenate([np.full(len(c.points), c.bone) for c in curves])
        _, nearest = cKDTree(points).query(np.column_stack([xs + 0.5, ys + 0.5]))
        owner[ys, xs] = bones[nearest]
    elif np.any(bone_ids >= 0):
        _, (near_y, near_x) = distance_transform_edt(bone_ids < 0, return_indices=True)
        owner[ys, xs] = bone_ids[near_y[ys, xs], near_x[ys, xs]]
    return owner


def carried_strokes(alpha: np.ndarray, bone_ids: np.ndarray, before: FramePose,
                    after: FramePose, curves: FrameCurves | None = None) -> np.ndarray:
    """(H, W) float32: frame ``before``'s stroke coverage moved with its bones to ``after``.

    Each bone's share of the layer (the pixels whose nearest rendered bone it is) is warped
    by the bone's rigid 2D motion with bilinear resampling (``cv2.warpAffine``), so sub-pixel
    motion carries coverage instead of flipping pixels.

    Parameters
    ----------
    alpha : (H, W) float32
        Stroke coverage of the earlier frame (:func:`stroke_alpha`).
    bone_ids : (H, W) int
        The earlier frame's bone-id buffer (-1 background).
    before, after : FramePose
        The two frames' poses (projected vertices in the same image size).
    curves : FrameCurves, optional
        The earlier frame's boundary curves: strokes belong to the bone of the nearest curve
        (else of the nearest rendered pixel).
    """
    alpha = np.asarray(alpha, np.float32)
    bone_ids = np.asarray(bone_ids)
    if alpha.shape != bone_ids.shape:
        raise InputError(f"expected a bone-id buffer the size of the layer {alpha.shape}, "
                         f"got {bone_ids.shape}", argument="bone_ids")
    out = np.zeros_like(alpha)
    drawn = alpha > 0
    owner = stroke_owners(drawn, curves, bone_ids)
    h, w = alpha.shape
    for bone in np.unique(owner[owner >= 0]):
        ys, xs = np.nonzero(owner == bone)
        rotation, translation = bone_rigid_motion(before, after, int(bone))
        # Project's frame has pixel centres at +0.5; OpenCV's at integers.
        shift = rotation @ [0.5, 0.5] + translation - 0.5
        matrix = np.column_stack([rotation, shift])
        # Warp only the bone's box (moved) to keep the cost down on large frames.
        corners = np.array([[xs.min(), ys.min()], [xs.max() + 1, ys.max() + 1],
                            [xs.min(), ys.max() + 1], [xs.max() + 1, ys.min()]], np.float64)
        moved = corners @ rotation.T + shift
        x0, y0 = np.maximum(np.floor(moved.min(axis=0)).astype(int) - 2, 0)
        x1, y1 = np.minimum(np.ceil(moved.max(axis=0)).astype(int) + 3, [w, h])
        if x1 <= x0 or y1 <= y0:
            continue
        part = np.where(owner == bone, alpha, np.float32(0))
        local = matrix.copy()
        local[:, 2] -= [x0, y0]
        warped = cv2.warpAffine(part, local, (int(x1 - x0), int(y1 - y0)),
                                flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        np.maximum(out[y0:y1, x0:x1], warped, out=out[y0:y1, x0:x1])
    return out


def flicker_between(layer_before: np.ndarray, layer_after: np.ndarray, bone_ids: np.ndarray,
                    before: FramePose, after: FramePose, *,
                    curves: FrameCurves | None = None, tolerance_px: float = 1.0) -> float:
    """Flicker from one frame to the next (see the module docstring), in [0, 1].

    Parameters
    ----------
    layer_before, layer_after : (H, W, 4) uint8 or (H, W) uint8
        Stroke layers (RGBA or alpha) of the two frames.
    bone_ids : (H, W) int
        Bone ids of the earlier frame.
    before, after : FramePose
    curves : FrameCurves, optional
        The earlier frame's boundary curves (see :func:`carried_strokes`).
    tolerance_px : float
        Distance within which a carried pixel and a drawn one match.

    Returns
    -------
    float
        0 when neither frame draws anything.
    """
    if not (np.isfinite(tolerance_px) and tolerance_px >= 0):
        raise InputError(f"expected a tolerance >= 0, got {tolerance_px!r}",
                         argument="tolerance_px")
    drawn_before = stroke_alpha(layer_before)
    drawn_after = stroke_alpha(layer_after)
    if drawn_before.shape != drawn_after.shape:
        raise InputError(f"expected layers of one size, got {drawn_before.shape} and "
                         f"{drawn_after.shape}", argument="layer_after")
    carried = carried_strokes(drawn_before, bone_ids, before, after, curves)
    total = float(drawn_after.sum(dtype=np.float64) + carried.sum(dtype=np.float64))
    if total <= 0:
        return 0.0
    new = drawn_after[_grow(carried, tolerance_px) < EXPLAINED_COVERAGE].sum(dtype=np.float64)
    gone = carried[_grow(drawn_after, tolerance_px) < EXPLAINED_COVERAGE].sum(dtype=np.float64)
    return float((new + gone) / total)


def mean_flicker(frames: Iterable[tuple], **options) -> float:
    """Mean flicker over consecutive pairs of a stream of ``(layer, bone_ids, pose)`` or
    ``(layer, bone_ids, pose, curves)``.

    Streams: only the previous frame is kept. ``options`` go to :func:`flicker_between`.
    Returns 0 for fewer than two frames.
    """
    previous = None
    total, pairs = 0.0, 0
    for item in frames:
        layer, bone_ids, pose = item[:3]
        if previous is not None:
            curves = previous[3] if len(previous) > 3 else None
            total += flicker_between(previous[0], layer, previous[1], previous[2], pose,
                                     curves=curves, **options)
            pairs += 1
        previous = item
    return total / pairs if pairs else 0.0
