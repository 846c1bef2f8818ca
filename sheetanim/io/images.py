"""PNG writing (serialisation only)."""

from __future__ import annotations

import os
import struct
import zlib

import numpy as np
from isal import isal_zlib

from sheetanim.errors import InputError
from sheetanim.io.atomic import atomic_path

# PNG's colour type by channel count: grey, RGB, RGBA (8 bits each).
_COLOUR_TYPES = {1: 0, 3: 2, 4: 6}
_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))


def encode_png(image: np.ndarray, *, compress_level: int = 1) -> bytes:
    """PNG file bytes of a uint8 grey, RGB or RGBA image.

    Every row gets PNG's "up" filter (the difference to the row above: an animation frame is
    a figure on a flat field, so most of it becomes zeros) and the stream is deflated by
    ISA-L's igzip (python-isal). libpng, as OpenCV and imageio use it, has only zlib's deflate:
    on 1024 px animation frames igzip at level 1 takes 3.7 ms where libpng with its fastest
    settings (up filter, zlib's RLE strategy, level 1) takes 10.5 ms, for files of 120 kB
    against 95 kB. The chunks are written here because no library pairs PNG with igzip.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) or (H, W, 4) uint8
    compress_level : int
        igzip level 0-3 (higher levels are slower and barely smaller on frames).
    """
    image = np.ascontiguousarray(image)
    height, width = image.shape[:2]
    channels = 1 if image.ndim == 2 else image.shape[2]
    rows = image.reshape(height, width * channels)
    filtered = np.empty((height, width * channels + 1), np.uint8)
    filtered[:, 0] = 2  # "up"
    filtered[0, 1:] = rows[0]  # the first row's "above" is zeros
    np.subtract(rows[1:], rows[:-1], out=filtered[1:, 1:])  # modulo 256, as PNG wants
    header = struct.pack(">IIBBBBB", width, height, 8, _COLOUR_TYPES[channels], 0, 0, 0)
    data = isal_zlib.compress(filtered.data, int(compress_level))
    return _SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", data) + _chunk(b"IEND", b"")


def write_png(path: str | os.PathLike, image: np.ndarray, *, compress_level: int = 1) -> None:
    """Write an image as PNG, atomically.

    Parameters
    ----------
    path : str or PathLike
    image : (H, W) or (H, W, 3) or (H, W, 4) uint8
        Grey, RGB or RGBA.
    compress_level : int
        0-3 (see :func:`encode_png`).
    """
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (
            image.ndim == 3 and image.shape[2] not in (3, 4)):
        raise InputError(f"expected a uint8 grey, RGB or RGBA image, got {image.dtype} "
                         f"{image.shape}", argument="image", path=path)
    if not (isinstance(compress_level, int | np.integer) and 0 <= compress_level <= 3):
        raise InputError(f"expected a compression level 0..3, got {compress_level!r}",
                         argument="compress_level", path=path)
    data = encode_png(image, compress_level=int(compress_level))
    with atomic_path(path, suffix=".png") as tmp:
        tmp.write_bytes(data)
