"""Straight-alpha RGBA layers composited "over" each other (colour, details, lines).

Hand-written as a numba kernel: OpenCV and numpy have no alpha-compositing operator, and
numpy's temporaries of whole frames cost far more than one fused pass over the figure's box
(``benchmarks/`` measures it). Only the box the layers draw in is visited; pixels outside
stay transparent.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numba
import numpy as np

from sheetanim.errors import InputError

_INV_255 = np.float32(1.0 / 255.0)


@numba.njit(cache=True, nogil=True)
def _composite_box(layers, rows: tuple[int, int], cols: tuple[int, int],
                   out: np.ndarray) -> None:
    """Composite uint8 straight-alpha layers into ``out`` inside a box.

    Composite a tuple of uint8 straight-alpha layers (bottom first) into ``out`` inside ``rows`` x
    ``cols``: per pixel, each layer "over" a float32 premultiplied sum (colour in 0..255 times
    alpha), then back to straight uint8, rounded; pixels no layer covers are left as they are. One
    pass, no full-size float buffer.

    A pixel only one layer covers, or whose topmost covering layer is opaque, is that
    layer's pixel: the sum would give it back exactly, so it is copied (most of a frame).
    """
    one = np.float32(1.0)
    count = len(layers)
    for y in range(rows[0], rows[1]):
        for x in range(cols[0], cols[1]):
            covering, first = 0, -1
            for k in range(count - 1, -1, -1):  # top down: below an opaque pixel is hidden
                a8 = layers[k][y, x, 3]
                if a8 != 0:
                    covering += 1
                    if first < 0:
                        first = k
                    if a8 == 255:
                        break
            if covering == 0:
                continue
            top = layers[first]
            if covering == 1 or top[y, x, 3] == 255:
                for c in range(4):
                    out[y, x, c] = top[y, x, c]
                continue
            r = g = b = a = np.float32(0.0)
            for k in range(count):
                layer = layers[k]
                a8 = layer[y, x, 3]
                if a8 == 0:
                    continue
                la = np.float32(a8) * _INV_255
                keep = one - la
                r = r * keep + np.float32(layer[y, x, 0]) * la
                g = g * keep + np.float32(layer[y, x, 1]) * la
                b = b * keep + np.float32(layer[y, x, 2]) * la
                a = a * keep + la
            out[y, x, 0] = min(max(np.rint(r / a), 0.0), 255.0)
            out[y, x, 1] = min(max(np.rint(g / a), 0.0), 255.0)
            out[y, x, 2] = min(max(np.rint(b / a), 0.0), 255.0)
            out[y, x, 3] = min(max(np.rint(a * np.float32(255.0)), 0.0), 255.0)


@numba.njit(cache=True, nogil=True)
def premultiplied_to_straight(premultiplied: np.ndarray, out: np.ndarray) -> None:
    """Write premultiplied float32 pixels into ``out`` as straight RGBA.

    Write ``premultiplied`` (h, w, 4) float32 (colour 0..255 times alpha, alpha 0..1) into ``out``
    (h, w, 4) uint8 as straight RGBA, rounded; pixels with no alpha are left as they are.
    """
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
    rows = (min(b[0].start for b in boxes), max(b[0].stop for b in boxes))
    cols = (min(b[1].start for b in boxes), max(b[1].stop for b in boxes))
    # One numba type for the tuple: C-contiguous and read-only (frame buffers are frozen).
    frozen = []
    for layer in present:
        view = np.ascontiguousarray(layer).view()
        view.setflags(write=False)
        frozen.append(view)
    _composite_box(tuple(frozen), rows, cols, out)
    return out
