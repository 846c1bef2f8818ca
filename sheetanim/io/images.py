"""PNG writing (serialisation only)."""

from __future__ import annotations

import os

import cv2
import numpy as np

from sheetanim.errors import InputError, SheetanimError
from sheetanim.io.atomic import atomic_path


def encode_png(image: np.ndarray, *, compress_level: int = 1) -> bytes:
    """PNG file bytes of a uint8 grey, RGB or RGBA image.

    libpng through OpenCV with the "up" row filter and zlib's run-length strategy: on
    animation frames (a figure on a transparent field) that is ~2.5x faster than libpng's
    adaptive filters with zlib's default strategy, and the file is ~20% smaller (1024 px
    frame: 12 ms, 89 kB against 23 ms, 116 kB). PNG stays lossless either way.
    """
    image = np.ascontiguousarray(image)
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGBA2BGRA if image.shape[2] == 4
                             else cv2.COLOR_RGB2BGR)
    ok, data = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, int(compress_level),
                                            cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP,
                                            cv2.IMWRITE_PNG_STRATEGY,
                                            cv2.IMWRITE_PNG_STRATEGY_RLE])
    if not ok:
        raise SheetanimError("OpenCV could not encode the image as PNG")
    return data.tobytes()


def write_png(path: str | os.PathLike, image: np.ndarray, *, compress_level: int = 1) -> None:
    """Write an image as PNG, atomically.

    Parameters
    ----------
    path : str or PathLike
    image : (H, W) or (H, W, 3) or (H, W, 4) uint8
        Grey, RGB or RGBA.
    compress_level : int
        zlib level 0-9 (see :func:`encode_png`).
    """
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (
            image.ndim == 3 and image.shape[2] not in (3, 4)):
        raise InputError(f"expected a uint8 grey, RGB or RGBA image, got {image.dtype} "
                         f"{image.shape}", argument="image", path=path)
    if not (isinstance(compress_level, int | np.integer) and 0 <= compress_level <= 9):
        raise InputError(f"expected a zlib level 0..9, got {compress_level!r}",
                         argument="compress_level", path=path)
    data = encode_png(image, compress_level=int(compress_level))
    with atomic_path(path, suffix=".png") as tmp:
        tmp.write_bytes(data)
