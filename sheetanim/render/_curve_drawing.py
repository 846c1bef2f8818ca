"""Preview pictures of boundary curves and render buffers (for people, not for the pipeline)."""

from __future__ import annotations

import colorsys

import cv2
import numpy as np

from sheetanim.errors import InputError
from sheetanim.render._bone_curves import FrameCurves
from sheetanim.render._renderer import FrameBuffers

_SUBPIXEL_BITS = 4  # cv2.polylines takes fixed-point coordinates with this many fraction bits


def bone_colours(count: int) -> np.ndarray:
    """(count, 3) uint8 RGB: distinct, saturated colours, neighbouring indices far apart."""
    # Golden-ratio hue steps keep consecutive joint indices (parent and child) distinguishable.
    hues = (np.arange(count) * 0.618033988749895) % 1.0
    rgb = [colorsys.hsv_to_rgb(h, 0.85, 0.9 if i % 2 else 0.7) for i, h in enumerate(hues)]
    return (np.array(rgb).reshape(-1, 3) * 255).round().astype(np.uint8)


def draw_bone_curves(curves: FrameCurves, size: tuple[int, int] | None = None,
                     colours: np.ndarray | None = None, thickness: int = 1,
                     background: np.ndarray | None = None) -> np.ndarray:
    """Draw every curve as an anti-aliased polyline, coloured by bone.

    Parameters
    ----------
    curves : FrameCurves
    size : (width, height), optional
        Image size; defaults to the size the curves were traced in.
    colours : (J, 3) uint8, optional
        RGB colour of each bone; :func:`bone_colours` by default.
    thickness : int
        Line width, pixels.
    background : (H, W, 3) uint8, optional
        Image to draw over (copied); white when omitted.

    Returns
    -------
    (H, W, 3) uint8 RGB
    """
    width, height = (curves.width, curves.height) if size is None else size
    if thickness < 1:
        raise InputError(f"expected a thickness of at least 1, got {thickness}",
                         argument="thickness")
    if background is None:
        image = np.full((height, width, 3), 255, dtype=np.uint8)
    else:
        image = np.array(background, dtype=np.uint8)
        if image.shape != (height, width, 3):
            raise InputError(f"expected ({height}, {width}, 3), got {image.shape}",
                             argument="background")
    top = max((c.bone for c in curves), default=-1) + 1
    palette = bone_colours(top) if colours is None else np.asarray(colours, dtype=np.uint8)
    if len(palette) < top:
        raise InputError(f"expected at least {top} colours, got {len(palette)}",
                         argument="colours")
    sx, sy = width / curves.width, height / curves.height
    for curve in curves:
        # Pixel coordinates put pixel centres at +0.5; OpenCV draws at integer centres.
        pts = (curve.points * (sx, sy) - 0.5) * (1 << _SUBPIXEL_BITS)
        colour = tuple(int(v) for v in palette[curve.bone])
        cv2.polylines(image, [np.round(pts).astype(np.int32)], curve.closed, colour,
                      thickness, cv2.LINE_AA, _SUBPIXEL_BITS)
    return image


def depth_image(buffers: FrameBuffers) -> np.ndarray:
    """(H, W, 3) uint8: near surfaces bright, far ones dark, background black."""
    d = buffers.depth
    out = np.zeros(d.shape, dtype=np.uint8)
    mask = buffers.mask
    if mask.any():
        lo, hi = d[mask].min(), d[mask].max()
        out[mask] = (40 + 215 * (hi - d[mask]) / max(hi - lo, 1e-9)).astype(np.uint8)
    return np.repeat(out[..., None], 3, axis=2)


def bone_id_image(buffers: FrameBuffers, colours: np.ndarray | None = None) -> np.ndarray:
    """(H, W, 3) uint8: each bone's region in its colour, background white."""
    ids = buffers.bone_ids
    top = int(ids.max()) + 1
    palette = bone_colours(max(top, 1)) if colours is None else np.asarray(colours, np.uint8)
    out = np.full(ids.shape + (3,), 255, dtype=np.uint8)
    out[buffers.mask] = palette[ids[buffers.mask]]
    return out


def faint_mask(buffers: FrameBuffers, grey: int = 225) -> np.ndarray:
    """(H, W, 3) uint8: the mesh's mask in light grey on white, a backdrop for curves."""
    out = np.full(buffers.bone_ids.shape + (3,), 255, dtype=np.uint8)
    out[buffers.mask] = grey
    return out
