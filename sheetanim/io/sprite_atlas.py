"""Sprite sheets for game engines: frames tiled at their own size, with an atlas JSON.

The atlas is the JSON-hash layout TexturePacker and Aseprite write (and Phaser, PixiJS,
Godot importers, Unity's TexturePacker importer read)::

    {"frames": {"frame_000000.png": {"frame": {"x": 0, "y": 0, "w": 512, "h": 512},
                                     "rotated": false, "trimmed": false,
                                     "spriteSourceSize": {"x": 0, "y": 0, "w": 512, "h": 512},
                                     "sourceSize": {"w": 512, "h": 512},
                                     "duration": 42},
                ...},
     "meta": {"app": "sheetanim", "version": "...", "image": "sprite_sheet.png",
              "format": "RGBA8888", "size": {"w": 4096, "h": 4096}, "scale": "1",
              "frameTags": [{"name": "animation", "from": 0, "to": 47,
                             "direction": "forward"}]}}

Cells keep the frames' size (a wider and taller sheet, never smaller cells). A sheet stays
within ``max_side`` pixels a side (8192 by default, what every current GPU loads as one
texture); more frames go to further pages, ``sprite_sheet_1.png`` with
``sprite_sheet_1.json`` and so on, as TexturePacker's multipack does (each page's
``meta.related_multi_packs`` names the other pages' JSON).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import write_atomically

DEFAULT_MAX_SIDE = 8192


def frame_durations_ms(count: int, fps: float, hold: int = 1) -> list[int]:
    """Whole milliseconds each of ``count`` drawings shows, held ``hold`` frames at ``fps``.

    Rounded cumulatively, so they add up to the clip's length (24 fps: 42, 41, 42, ...).
    """
    if not (np.isfinite(fps) and fps > 0) or count < 1 or hold < 1:
        raise InputError(f"expected frames, a positive rate and hold, got {count}, {fps}, "
                         f"{hold}", argument="fps")
    ends = np.rint(np.arange(count + 1) * (1000.0 * hold / fps)).astype(np.int64)
    return [int(d) for d in np.diff(ends)]


def sprite_pages(count: int, cell: tuple[int, int],
                 max_side: int = DEFAULT_MAX_SIDE) -> list[list[tuple[int, int, int]]]:
    """Where each frame goes: per page, ``(frame index, x, y)`` of its cell's top-left corner.

    Parameters
    ----------
    count : int
    cell : (2,) int
        Frame (width, height), pixels.
    max_side : int
        Largest page side, pixels (a frame larger than this gets a page of its own size).
    """
    w, h = (int(v) for v in cell)
    if count < 1 or w < 1 or h < 1:
        raise InputError(f"expected frames of a positive size, got {count} of {cell}",
                         argument="frames")
    columns = max(1, min(int(np.ceil(np.sqrt(count))), max_side // w))
    per_page = columns * max(1, max_side // h)
    pages = []
    for first in range(0, count, per_page):
        page = range(first, min(first + per_page, count))
        pages.append([(n, (k % columns) * w, (k // columns) * h) for k, n in enumerate(page)])
    return pages


def page_names(pages: int, stem: str = "sprite_sheet") -> list[str]:
    """File stems of the pages: ``sprite_sheet``, ``sprite_sheet_1``, ..."""
    return [stem if p == 0 else f"{stem}_{p}" for p in range(pages)]


def format_atlas(page: Sequence[tuple[int, int, int]], names: Sequence[str],
                 durations_ms: Sequence[int], cell: tuple[int, int], size: tuple[int, int],
                 image: str, *, version: str = "", related: Sequence[str] = ()) -> dict:
    """One page's atlas document (see the module docstring).

    Parameters
    ----------
    page : sequence of (frame index, x, y)
        As :func:`sprite_pages` gives.
    names, durations_ms : sequence
        Every frame's name (its PNG's file name) and duration, by frame index.
    cell, size : (2,) int
        Frame and page (width, height), pixels.
    image : str
        The page's PNG file name.
    """
    w, h = (int(v) for v in cell)
    frames = {}
    for n, x, y in page:
        frames[names[n]] = {"frame": {"x": x, "y": y, "w": w, "h": h}, "rotated": False,
                            "trimmed": False,
                            "spriteSourceSize": {"x": 0, "y": 0, "w": w, "h": h},
                            "sourceSize": {"w": w, "h": h}, "duration": int(durations_ms[n])}
    meta = {"app": "sheetanim", "version": version, "image": image, "format": "RGBA8888",
            "size": {"w": int(size[0]), "h": int(size[1])}, "scale": "1",
            "frameTags": [{"name": "animation", "from": page[0][0], "to": page[-1][0],
                           "direction": "forward"}]}
    if related:
        meta["related_multi_packs"] = list(related)
    return {"frames": frames, "meta": meta}


def write_sprite_sheets(folder: str | os.PathLike, frames: Iterable[np.ndarray],
                        names: Sequence[str], durations_ms: Sequence[int], *,
                        stem: str = "sprite_sheet", max_side: int = DEFAULT_MAX_SIDE,
                        version: str = "", write_png=None) -> list[str]:
    """Tile ``frames`` into sheet pages with their atlas JSON; returns the files written.

    Parameters
    ----------
    folder : str or PathLike
    frames : iterable of (H, W, 4) or (H, W, 3) uint8
        One per name, all one size, read one at a time.
    names, durations_ms : sequence
        Each frame's name in the atlas and its duration in milliseconds.
    write_png : callable, optional
        ``write_png(path, image)``; default :func:`sheetanim.io.images.write_png`.

    Returns
    -------
    list of str
        ``[sprite_sheet.png, sprite_sheet.json, sprite_sheet_1.png, ...]``, relative to the
        folder.
    """
    if write_png is None:
        from sheetanim.io.images import write_png
    if len(names) != len(durations_ms) or not names:
        raise InputError("expected one name and duration per frame", argument="frames")
    folder = Path(folder)
    images = iter(frames)
    first = _rgba(next(images))
    cell = (first.shape[1], first.shape[0])
    pages = sprite_pages(len(names), cell, max_side)
    stems = page_names(len(pages), stem)
    written = []
    pending = [first]
    for p, page in enumerate(pages):
        columns = max(x for _, x, _ in page) // cell[0] + 1
        size = (columns * cell[0], (max(y for _, _, y in page) // cell[1] + 1) * cell[1])
        sheet = np.zeros((size[1], size[0], 4), np.uint8)
        for n, x, y in page:
            image = pending.pop() if pending else _rgba(next(images))
            if image.shape[1::-1] != cell:
                raise InputError(f"expected every frame {cell[0]}x{cell[1]}, frame {n} is "
                                 f"{image.shape[1]}x{image.shape[0]}", argument="frames")
            sheet[y:y + cell[1], x:x + cell[0]] = image
        write_png(folder / f"{stems[p]}.png", sheet)
        related = [f"{s}.json" for s in stems if s != stems[p]]
        atlas = format_atlas(page, names, durations_ms, cell, size, f"{stems[p]}.png",
                             version=version, related=related)
        text = (json.dumps(atlas, indent=1) + "\n").encode("utf-8")
        write_atomically(folder / f"{stems[p]}.json", lambda handle, t=text: handle.write(t))
        written += [f"{stems[p]}.png", f"{stems[p]}.json"]
    return written


def _rgba(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise InputError(f"expected (H, W, 3|4) uint8 frames, got {image.dtype} {image.shape}",
                         argument="frames")
    if image.shape[2] == 3:
        image = np.concatenate([image, np.full((*image.shape[:2], 1), 255, np.uint8)], 2)
    return image
