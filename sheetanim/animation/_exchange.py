"""Files for the tools an export goes on to, assembled from the exported PNGs.

Game engines read sprite atlases; animators finish in tools that read layered frames and
exposure sheets:

* ``sprite``: ``sprite_sheet.png`` with ``sprite_sheet.json`` (:mod:`sheetanim.io.sprite_atlas`,
  the TexturePacker / Aseprite "frames" layout), cells at the frames' own size.
* ``xdts``: ``animation.xdts`` (:mod:`sheetanim.io.xdts`), the exposure sheet of the PNG
  cells: one column ``frames`` (``frames/frame_NNNNNN.png``, cell ``NNNNNN``), or with
  ``--layers`` the columns ``colour``, ``details``, ``lines`` bottom to top (their folders),
  each drawing held ``hold`` frames.
* ``ora`` is written with every frame (:mod:`sheetanim.io.openraster`, ``ora/``), not here.
"""

from __future__ import annotations

from pathlib import Path

from sheetanim import __version__
from sheetanim.io.frame_writers import (
    FRAME_FOLDERS,
    frame_path,
    read_frames,
    write_verified_png,
)
from sheetanim.io.sprite_atlas import frame_durations_ms, write_sprite_sheets
from sheetanim.io.xdts import exposure_sheet, write_xdts


def assemble_exchange(frames: range, folder: Path, formats: tuple[str, ...], fps: float,
                      hold: int, outputs: list[str]) -> None:
    """Write the exchange files ``formats`` asks for; each appended to ``outputs`` once written.

    Parameters
    ----------
    frames : range
        The export's frames (their PNGs complete).
    folder : Path
    formats : tuple of str
    fps : float
        Output frame rate; each drawing shows ``hold`` frames of it.
    hold : int
    outputs : list of str
    """
    paths = [frame_path(folder, "composite", f) for f in frames]
    if "xdts" in formats:
        write_xdts(folder / "animation.xdts", exposure_sheet(_xdts_tracks(frames, folder), hold))
        outputs.append("animation.xdts")
    if "sprite" in formats:
        outputs += write_sprite_sheets(folder, read_frames(paths), [p.name for p in paths],
                                       frame_durations_ms(len(paths), fps, hold),
                                       version=__version__, write_png=write_verified_png)


def _xdts_tracks(frames: range, folder: Path) -> list[tuple[str, list[int]]]:
    """The exposure sheet's columns, bottom first: the layer folders written, else frames/."""
    layers = [name for name in ("colour", "details", "lines")
              if frame_path(folder, name, frames[0]).is_file()]
    return [(FRAME_FOLDERS[name], list(frames)) for name in layers or ["composite"]]
