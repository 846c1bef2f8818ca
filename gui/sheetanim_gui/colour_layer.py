"""Painting on a colour layer: an (H, W, 4) uint8 RGBA array the size of a sheet image.

Changes are described as patches (a box and its pixels before and after), so every paint
operation can be undone by writing the old patch back.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sheetanim.errors import InputError


@dataclass(frozen=True, eq=False)
class Patch:
    """Pixels of a layer's box ``(x0, y0, x1, y1)`` (exclusive ends) before and after a change.

    Parameters
    ----------
    box : (4,) int
    before, after : (y1 - y0, x1 - x0, 4) uint8
    """

    box: tuple[int, int, int, int]
    before: np.ndarray
    after: np.ndarray


def blank_layer(width: int, height: int) -> np.ndarray:
    """(height, width, 4) uint8, fully transparent."""
    return np.zeros((height, width, 4), np.uint8)


def _patch(layer: np.ndarray, changed: np.ndarray, paint: np.ndarray) -> Patch | None:
    """The patch that writes ``paint`` where ``changed`` (H, W) is set."""
    ys, xs = np.nonzero(changed)
    if not len(xs):
        return None
    x0, y0, x1, y1 = int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1
    before = layer[y0:y1, x0:x1].copy()
    after = before.copy()
    inside = changed[y0:y1, x0:x1]
    after[inside] = paint[y0:y1, x0:x1][inside] if paint.ndim == 3 else paint
    if np.array_equal(before, after):
        return None
    return Patch((x0, y0, x1, y1), before, after)


def brush_patch(layer: np.ndarray, points: np.ndarray, radius: float,
                colour: tuple[int, int, int, int]) -> Patch | None:
    """Paint a round brush along ``points`` ((n, 2) pixels); ``colour`` alpha 0 erases."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(points) or not radius > 0:
        raise InputError("expected at least one point and a positive radius", argument="points")
    changed = np.zeros(layer.shape[:2], np.uint8)
    # OpenCV draws at integer pixel centres; sheet pixels have their centres at +0.5.
    pts = np.round(points - 0.5).astype(np.int32)
    thickness = max(1, int(round(2 * radius)))
    if len(pts) == 1:
        cv2.circle(changed, tuple(int(v) for v in pts[0]), max(1, int(round(radius))), 1, -1)
    else:
        cv2.polylines(changed, [pts], False, 1, thickness, cv2.LINE_8)
        for p in (pts[0], pts[-1]):
            cv2.circle(changed, tuple(int(v) for v in p), max(1, thickness // 2), 1, -1)
    return _patch(layer, changed.astype(bool), np.array(colour, np.uint8))


def fill_patch(sheet: np.ndarray, layer: np.ndarray, point: tuple[float, float],
               colour: tuple[int, int, int, int], tolerance: int = 40) -> Patch | None:
    """Fill the region of the drawing around ``point`` that the lines enclose.

    The region is the sheet pixels connected to ``point`` whose colour stays within
    ``tolerance`` of the colour there (OpenCV flood fill with a fixed range, so it cannot
    creep across a line's soft edge step by step), grown by a pixel so the fill meets the
    anti-aliased line edges.
    """
    x, y = int(point[0]), int(point[1])
    h, w = sheet.shape[:2]
    if not (0 <= x < w and 0 <= y < h):
        return None
    rgb = np.ascontiguousarray(sheet[..., :3])
    mask = np.zeros((h + 2, w + 2), np.uint8)
    flags = 4 | cv2.FLOODFILL_MASK_ONLY | cv2.FLOODFILL_FIXED_RANGE | (1 << 8)
    diff = (tolerance,) * 3
    cv2.floodFill(rgb, mask, (x, y), (0, 0, 0), diff, diff, flags)
    region = cv2.dilate(mask[1:-1, 1:-1], np.ones((3, 3), np.uint8)).astype(bool)
    return _patch(layer, region, np.array(colour, np.uint8))


def apply_patch(layer: np.ndarray, patch: Patch, undo: bool = False) -> None:
    """Write the patch's after (or, undoing, before) pixels into ``layer`` in place."""
    x0, y0, x1, y1 = patch.box
    layer[y0:y1, x0:x1] = patch.before if undo else patch.after


def composite(sheet: np.ndarray, layer: np.ndarray) -> np.ndarray:
    """The colour layer laid over the sheet with normal alpha blending.

    (H, W, 3) uint8: the colour layer laid over the sheet ("normal" alpha blending), so a painted
    area reads as the colour picked, not that colour multiplied by the sheet's own fill. Fills stop
    at the lines (:func:`fill_patch`), so the lines stay visible around them.
    """
    alpha = layer[..., 3:4].astype(np.float32) / 255.0
    out = layer[..., :3].astype(np.float32) * alpha + sheet[..., :3].astype(np.float32) \
        * (1.0 - alpha)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def painted_sheet(sheet: np.ndarray, layer: np.ndarray) -> np.ndarray:
    """The sheet over white with the colour layer over it, as the canvas shows it.

    (H, W, 3) uint8: the sheet over white with the colour layer laid over it, exactly as the canvas
    shows it (what an export takes its colours from).
    """
    if sheet.shape[-1] == 4:
        alpha = sheet[..., 3:4].astype(np.float32) / 255.0
        rgb = sheet[..., :3].astype(np.float32) * alpha + 255.0 * (1.0 - alpha)
        sheet = np.clip(rgb + 0.5, 0, 255).astype(np.uint8)
    return composite(sheet, layer)
