"""OpenRaster (``.ora``) files: a frame's layers for Krita, GIMP, MyPaint and OpenToonz.

An OpenRaster file (https://www.openraster.org, the Freedesktop layered-raster format) is a
zip whose first entry is ``mimetype`` holding ``image/openraster``, stored uncompressed so a
reader can sniff the type at a fixed offset; then ``stack.xml`` naming the layers top first,
each layer a straight-alpha RGBA PNG under ``data/``, ``mergedimage.png`` (the composite,
what viewers show) and ``Thumbnails/thumbnail.png`` (at most 256 pixels a side)::

    <image version="0.0.3" w="512" h="512" xres="72" yres="72">
      <stack>
        <layer name="lines" src="data/lines.png" x="0" y="0" opacity="1.000"
               visibility="visible" composite-op="svg:src-over"/>
        ...
      </stack>
    </image>
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

import cv2
import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import atomic_path

MIMETYPE = "image/openraster"
THUMBNAIL_SIDE = 256


def _png(image: np.ndarray) -> bytes:
    """PNG bytes of a straight-alpha RGBA image (OpenCV wants BGRA)."""
    ok, data = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(image),
                                                 cv2.COLOR_RGBA2BGRA))
    if not ok:
        raise InputError("expected an image OpenCV can encode as PNG", argument="layers")
    return data.tobytes()


def format_stack_xml(names: Sequence[str], size: tuple[int, int]) -> str:
    """``stack.xml`` for layers ``names`` (top first) of a ``size`` (w, h) image."""
    w, h = (int(v) for v in size)
    lines = ["<?xml version='1.0' encoding='UTF-8'?>",
             f'<image version="0.0.3" w="{w}" h="{h}" xres="72" yres="72">', "  <stack>"]
    for name in names:
        lines.append(f'    <layer name={quoteattr(name)} src={quoteattr(f"data/{name}.png")} '
                     'x="0" y="0" opacity="1.000" visibility="visible" '
                     'composite-op="svg:src-over"/>')
    lines += ["  </stack>", "</image>", ""]
    return "\n".join(lines)


def write_openraster(path: str | os.PathLike, layers: Sequence[tuple[str, np.ndarray]],
                     merged: np.ndarray) -> None:
    """Write a layered image as an OpenRaster file, atomically.

    Parameters
    ----------
    path : str or PathLike
        The ``.ora`` file.
    layers : sequence of (name, (H, W, 4) uint8)
        Straight-alpha RGBA layers, **top first** (as ``stack.xml`` lists them); names
        unique, usable as file names.
    merged : (H, W, 4) uint8
        The layers composited (``mergedimage.png`` and the thumbnail).
    """
    merged = np.asarray(merged)
    if merged.dtype != np.uint8 or merged.ndim != 3 or merged.shape[2] != 4:
        raise InputError(f"expected an (H, W, 4) uint8 merged image, got {merged.dtype} "
                         f"{merged.shape}", argument="merged")
    names = [str(name) for name, _ in layers]
    if not names or len(set(names)) != len(names) or any(
            not n or "/" in n or n.startswith(".") for n in names):
        raise InputError(f"expected unique plain layer names, got {names}", argument="layers")
    for name, image in layers:
        if np.asarray(image).shape != merged.shape or np.asarray(image).dtype != np.uint8:
            raise InputError(f"expected layer {name!r} as {merged.shape} uint8 like the merged "
                             f"image", argument="layers")
    h, w = merged.shape[:2]
    scale = min(1.0, THUMBNAIL_SIDE / max(w, h))
    thumb = merged if scale == 1.0 else cv2.resize(
        merged, (max(1, round(w * scale)), max(1, round(h * scale))),
        interpolation=cv2.INTER_AREA)
    with atomic_path(path, suffix=".ora") as tmp, zipfile.ZipFile(tmp, "w") as ora:
        # First and stored: readers check the type at byte 38 of the file.
        ora.writestr(zipfile.ZipInfo("mimetype"), MIMETYPE, compress_type=zipfile.ZIP_STORED)
        ora.writestr("stack.xml", format_stack_xml(names, (w, h)),
                     compress_type=zipfile.ZIP_DEFLATED)
        # PNGs are compressed already: stored, not deflated again.
        for name, image in layers:
            ora.writestr(f"data/{name}.png", _png(image))
        ora.writestr("mergedimage.png", _png(merged))
        ora.writestr("Thumbnails/thumbnail.png", _png(thumb))
