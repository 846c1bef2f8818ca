"""PNG writing (serialisation only)."""

from __future__ import annotations

import os

import imageio.v3 as iio
import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import atomic_path


def write_png(path: str | os.PathLike, image: np.ndarray, *, compress_level: int = 3) -> None:
    """Write an image as PNG, atomically.

    Parameters
    ----------
    path : str or PathLike
    image : (H, W) or (H, W, 3) or (H, W, 4) uint8
        Grey, RGB or RGBA.
    compress_level : int
        zlib level 0-9. 3 writes a 1024 px animation frame about 4x faster than zlib's default
        6 for files a few times larger; PNG stays lossless either way.
    """
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (
            image.ndim == 3 and image.shape[2] not in (3, 4)):
        raise InputError(f"expected a uint8 grey, RGB or RGBA image, got {image.dtype} "
                         f"{image.shape}", argument="image", path=path)
    with atomic_path(path, suffix=".png") as tmp:
        iio.imwrite(tmp, image, extension=".png", compress_level=compress_level)
