"""Colour regions of a frame as polygons, for vector output.

:func:`colour_regions` traces a rendered colour layer, one palette colour at a time.
"""

from __future__ import annotations

import cv2
import numpy as np

from sheetanim.errors import InputError


def colour_regions(colour: np.ndarray, *, levels: int = 16, min_share: float = 0.002,
                   simplify_px: float = 0.7) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """A colour layer as flat-coloured regions, for vector output.

    The layer's opaque pixels are quantised (``levels`` steps a channel); colours covering at
    least ``min_share`` of them form the palette and every opaque pixel joins its nearest
    palette colour, so the smoothing's soft part boundaries do not make slivers. Each
    colour's pixels are traced with ``cv2.findContours`` (outer outlines and holes) and
    simplified by ``cv2.approxPolyDP``.

    Parameters
    ----------
    colour : (H, W, 4) uint8
        Straight RGBA; alpha below 128 is outside.
    levels : int
    min_share : float
    simplify_px : float

    Returns
    -------
    list of ((4,) float64 RGBA, list of (n, 2) float64 polygons)
        Largest region first; polygons in pixel corners' frame (x right, y down), outlines
        and holes together (fill them with the even-odd rule).
    """
    layer = np.asarray(colour)
    if layer.dtype != np.uint8 or layer.ndim != 3 or layer.shape[2] != 4:
        raise InputError(f"expected an (H, W, 4) uint8 layer, got {layer.dtype} {layer.shape}",
                         argument="colour")
    inside = layer[..., 3] >= 128
    if not inside.any():
        return []
    step = 256 // max(2, int(levels))
    rgb = layer[..., :3][inside].astype(np.int32)
    quantised = (rgb // step) * step + step // 2
    keys, counts = np.unique(quantised, axis=0, return_counts=True)
    palette = keys[counts >= max(1, min_share * len(rgb))]
    if not len(palette):
        palette = keys[[int(np.argmax(counts))]]
    nearest = np.argmin(((rgb[:, None, :] - palette[None, :, :]) ** 2).sum(axis=2), axis=1)
    labels = np.full(inside.shape, -1, np.int32)
    labels[inside] = nearest
    out = []
    for k in np.argsort(-np.bincount(nearest, minlength=len(palette))):
        mask = (labels == k).astype(np.uint8)
        if not mask.any():
            continue
        contours, _ = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
        polygons = []
        for contour in contours:
            simple = cv2.approxPolyDP(contour, simplify_px, True).reshape(-1, 2)
            if len(simple) >= 3:
                polygons.append(simple.astype(np.float64) + 0.5)  # pixel centres
        if polygons:
            mean = layer[..., :3][labels == k].mean(axis=0) / 255.0
            out.append((np.concatenate([mean, [1.0]]), polygons))
    return out
