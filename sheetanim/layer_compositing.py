"""Straight-alpha RGBA layers composited "over" each other (colour, details, lines).

Hand-written as a numba kernel: OpenCV and numpy have no alpha-compositing operator, and
numpy's temporaries cost ~20 ms for a 1024 px frame where one fused pass over the figure's
box takes ~1 ms. Only the box the layers draw in is visited; pixels outside stay transparent.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numba
import numpy as np

from sheetanim.errors import InputError

_INV_255 = np.float32(1.0 / 255.0)


@numba.njit(cache=True, nogil=True)
def _over(premultiplied: np.ndarray, layer: np.ndarray) -> None:
    """Blend a uint8 straight-alpha layer over a float32 premultiplied accumulator, in place."""
    height, width = layer.shape[:2]
    one = np.float32(1.0)
    for y in range(height):
        for x in range(width):
            a8 = layer[y, x, 3]
            if a8 == 0:
                continue
            a = np.float32(a8) * _INV_255
            keep = one - a
            for c in range(3):
                premultiplied[y, x, c] = premultiplied[y, x, c] * keep + np.float32(
                    layer[y, x, c]) * a
            premultiplied[y, x, 3] = premultiplied[y, x, 3] * keep + a


@numba.njit(cache=True, nogil=True)
def premultiplied_to_straight(premultiplied: np.ndarray, out: np.ndarray) -> None:
    """Write ``premultiplied`` (h, w, 4) float32 (colour 0..255 times alpha, alpha 0..1) into
    ``out`` (h, w, 4) uint8 as straight RGBA, rounded; pixels with no alpha are left as
    they are."""
    height, width = premultiplied.shape[:2]
    for y in range(height):
        for x in range(width):
            alpha = premultiplied[y, x, 3]
            if alpha <= np.float32(1e-6):
                continue
            for c in range(3):
                out[y, x, c] = min(max(np.rint(premultiplied[y, x, c] / alpha), 0.0), 255.0)
            out[y, x, 3] = min(max(np.rint(alpha * np.float32(255.0)), 0.0), 255.0)


def drawn_box(alpha: np.ndarray) -> tuple[slice, slice] | None:
    """The rows and columns holding every non-zero pixel of ``alpha`` (H, W), or None."""
    x, y, w, h = cv2.boundingRect(np.ascontiguousarray(alpha, dtype=np.uint8))
    if w == 0 or h == 0:
        return None
    return slice(y, y + h), slice(x, x + w)


def composite_layers(layers: Sequence[np.ndarray | None]) -> np.ndarray:
    """Composite straight-alpha RGBA layers bottom to top ("over"); None layers are skipped.

    Parameters
    ----------
    layers : sequence of (H, W, 4) uint8 or None
        Bottom first.

    Returns
    -------
    (H, W, 4) uint8
        Straight alpha; 0 wherever no layer draws.
    """
    present = [np.asarray(layer) for layer in layers if layer is not None]
    if not present:
        raise InputError("expected at least one layer", argument="layers")
    shape = present[0].shape
    for layer in present:
        if layer.shape != shape or layer.dtype != np.uint8 or layer.ndim != 3 or shape[2] != 4:
            raise InputError(f"expected uint8 RGBA layers of one shape {shape}, got "
                             f"{layer.dtype} {layer.shape}", argument="layers")
    out = np.zeros(shape[:2] + (4,), np.uint8)
    boxes = [box for box in (drawn_box(layer[..., 3]) for layer in present) if box is not None]
    if not boxes:
        return out
    box = (slice(min(b[0].start for b in boxes), max(b[0].stop for b in boxes)),
           slice(min(b[1].start for b in boxes), max(b[1].stop for b in boxes)))
    premultiplied = np.zeros(out[box].shape, np.float32)
    for layer in present:
        _over(premultiplied, layer[box])
    premultiplied_to_straight(premultiplied, out[box])
    return out
