"""Files for the tools an export goes on to, assembled from the exported PNGs.

Game engines read sprite atlases; animators finish in tools that read layered frames and
exposure sheets:

* ``sprite``: ``sprite_sheet.png`` with ``sprite_sheet.json`` (:mod:`sheetanim.io.sprite_atlas`,
  the TexturePacker / Aseprite "frames" layout), cells at the frames' own size.
"""

from __future__ import annotations

from pathlib import Path

from sheetanim import __version__
from sheetanim.io.frame_writers import frame_path, read_frames, write_verified_png
from sheetanim.io.sprite_atlas import frame_durations_ms, write_sprite_sheets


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
    if "sprite" in formats:
        outputs += write_sprite_sheets(folder, read_frames(paths), [p.name for p in paths],
                                       frame_durations_ms(len(paths), fps, hold),
                                       version=__version__, write_png=write_verified_png)
