"""Reading model-sheet images (parsing only): PNG or JPEG into one RGBA array.

Every input the formats allow is normalised to ``(H, W, 4) uint8`` RGBA: grey, grey + alpha,
palette (with or without transparency), RGB, RGBA, 1-bit and 16-bit files alike. JPEG EXIF
orientation is applied so the array shows the drawing the way a viewer does.

The size is checked from the file header, before any pixel is decoded, so a huge file is
refused without allocating its pixels.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image, ImageOps

from sheetanim.errors import InputError

#: Largest accepted width or height, pixels.
MAX_SIDE_PX = 8000

#: Formats accepted, as Pillow names them.
SHEET_FORMATS: tuple[str, ...] = ("PNG", "JPEG")

_EXPECTED = "expected a PNG or JPEG model-sheet image"


def read_sheet_image(path: str | os.PathLike) -> np.ndarray:
    """Read a PNG or JPEG model sheet as RGBA.

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    (H, W, 4) uint8
        RGBA; opaque files get alpha 255. High-bit-depth files are scaled to 8 bits.

    Raises
    ------
    InputError
        Missing or unreadable file, not a PNG/JPEG, corrupt or truncated data, or a width or
        height over :data:`MAX_SIDE_PX` (refused from the header, before decoding).
    """
    path = Path(path)
    if not path.is_file():
        what = "a folder" if path.is_dir() else "no such file"
        raise InputError(f"{what}: {_EXPECTED}", path=path)
    try:
        # Image.open reads only the header; it also refuses decompression bombs (far more
        # pixels than MAX_SIDE_PX allows) itself. We leave Pillow's global MAX_IMAGE_PIXELS
        # alone: the per-side check below is stricter and needs no process-wide state.
        with Image.open(path) as image:
            if image.format not in SHEET_FORMATS:
                raise InputError(f"found a {image.format} image: {_EXPECTED}", path=path)
            width, height = image.size
            if max(width, height) > MAX_SIDE_PX:
                raise InputError(f"image is {width}x{height} px: expected at most {MAX_SIDE_PX} "
                                 f"px per side (scale the sheet down)", path=path)
            image.load()
            image = ImageOps.exif_transpose(image)
            return _to_rgba(image)
    except Image.DecompressionBombError as exc:
        raise InputError(f"image is far too large ({exc}): expected at most {MAX_SIDE_PX} px "
                         f"per side", path=path) from exc
    except (OSError, SyntaxError, ValueError, EOFError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"cannot decode the file ({exc}): {_EXPECTED}; is it corrupt or "
                         f"truncated?", path=path) from exc


def _to_rgba(image: Image.Image) -> np.ndarray:
    if image.mode in ("I;16", "I;16B", "I;16L", "I;16N", "I", "F"):
        # Pillow's convert() clips 16-bit grey at 255 instead of scaling it.
        grey = np.asarray(image, dtype=np.float64)
        peak = 65535.0 if image.mode != "F" or grey.max(initial=0) > 1.0 else 1.0
        grey = np.clip(np.rint(grey * (255.0 / peak)), 0, 255).astype(np.uint8)
        alpha = np.full_like(grey, 255)
        return np.ascontiguousarray(np.stack([grey, grey, grey, alpha], axis=-1))
    if image.mode == "CMYK":
        image = image.convert("RGB")
    return np.ascontiguousarray(np.asarray(image.convert("RGBA"), dtype=np.uint8))
