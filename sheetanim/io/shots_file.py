"""Read a batch of shots, ``SHOTS.toml``: what ``sheetanim batch`` renders.

A shot is one ``sheetanim render``: a registered project, a motion, and how to film and
write it. The file lists them as an array of tables::

    [[shot]]
    name = "walk-front"          # optional; default "shot N"
    project = "hero.sheetanim"   # a registered project folder
    motion = "walk"              # a built-in motion, or a BVH file ("motions/run.bvh")
    frames = "0:48"              # optional, as render's --frames (START:END, END exclusive)
    camera = "orbit:0:90"        # optional, as render's --camera; default front
    style = "long"               # optional, as render's --style
    formats = ["png", "mp4"]     # optional, a list or "png,mp4"; default png
    out = "out/walk-front"       # the shot's export folder
    fps = 24                     # optional: output rate (default the motion's, rounded)
    size = 256                   # optional: frame side in pixels (default 512)
    # also optional: framing = "shot" | "follow", on_twos = false, layers = false

Relative paths are read from the file's folder. Every fault is an
:class:`~sheetanim.errors.InputError` naming the file, the shot (its number, from 1, and
name) and the key, and what was expected. What needs the project or the motion to check (the
frame range, the camera and style names) is checked by the batch before it starts
(:func:`sheetanim.animation.check_shots`).
"""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sheetanim.errors import InputError
from sheetanim.io._documents import read_text
from sheetanim.io.frame_writers import FORMATS
from sheetanim.motion import DEFAULT_MOTIONS

_REQUIRED = ("project", "motion", "out")
_OPTIONAL = ("name", "frames", "camera", "style", "formats", "fps", "size", "framing",
             "on_twos", "layers")
_FRAMES = re.compile(r"\s*-?\d*\s*(:\s*-?\d*\s*)?")
_TOML_LINE = re.compile(r"\(at line (\d+)")


@dataclass(frozen=True)
class Shot:
    """One shot of a batch: the arguments of one ``sheetanim render``.

    Parameters
    ----------
    name : str
        Unique within the batch (progress, reports, messages).
    project : Path
        A registered ``NAME.sheetanim`` folder.
    motion : Path or str
        A BVH file (a Path), or the name of a built-in motion (a str,
        :data:`sheetanim.motion.DEFAULT_MOTIONS`).
    out : Path
        Export folder (one shot's only).
    frames : str, optional
        ``START:END`` at the output rate; default every frame.
    camera, style, framing : str
        As the ``render`` command's options (``style`` None: the project's strokes).
    formats : tuple of str
    fps : float, optional
    size : int
    on_twos, layers : bool
    index : int
        Position in the file, from 1.
    source : Path, optional
        The shots file it was read from (named by messages).
    """

    name: str
    project: Path
    motion: Path | str
    out: Path
    frames: str | None = None
    camera: str = "front"
    style: str | None = None
    formats: tuple[str, ...] = ("png",)
    fps: float | None = None
    size: int = 512
    framing: str = "shot"
    on_twos: bool = False
    layers: bool = False
    index: int = 1
    source: Path | None = None

    def __post_init__(self) -> None:
        for key in ("project", "out", "source"):  # paths given as text in Python
            value = getattr(self, key)
            if value is not None and not isinstance(value, Path):
                object.__setattr__(self, key, Path(value))
        object.__setattr__(self, "formats", tuple(self.formats))

    def error(self, key: str, message: str) -> InputError:
        """An :class:`InputError` about ``key`` of this shot, naming it and its file."""
        return _Where(self.source, self.index, self.name).error(key, message)


@dataclass(frozen=True)
class _Where:
    """A shot of a file, as messages name it before the shot is read."""

    source: Path | None
    index: int
    name: str

    def error(self, key: str, message: str) -> InputError:
        return InputError(message, argument=f"shot {self.index} ({self.name!r}) {key}",
                          path=self.source)


def read_shots_file(path: str | os.PathLike) -> tuple[Shot, ...]:
    """The shots of a ``SHOTS.toml`` file, in its order.

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    tuple of Shot
        At least one; names and export folders unique.

    Raises
    ------
    InputError
        Unreadable, not TOML, or a shot not as described in this module.
    """
    path = Path(path)
    text = read_text(path, "shots file")
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        line = _TOML_LINE.search(str(error))
        raise InputError(f"not valid TOML in the shots file: {error}", path=path,
                         line=None if line is None else int(line.group(1))) from None
    extra = sorted(set(document) - {"shot"})
    if extra:
        raise InputError(f"expected only [[shot]] tables, got {', '.join(extra)}", path=path)
    tables = document.get("shot")
    if not isinstance(tables, list) or not tables:
        raise InputError("expected at least one [[shot]] table", path=path)
    folder = path.resolve().parent
    shots = tuple(_shot(table, i + 1, folder, path) for i, table in enumerate(tables))
    check_unique_shots(shots)
    return shots


def _shot(table: Any, index: int, folder: Path, path: Path) -> Shot:
    """Shot ``index`` (from 1) of the file ``path`` from its TOML table."""
    if not isinstance(table, dict):
        raise InputError(f"expected shot {index} to be a table", path=path)
    name = table.get("name", f"shot {index}")
    where = _Where(path, index, str(name))
    if not isinstance(name, str) or not name.strip():
        raise where.error("name", f"expected a non-empty string, got {name!r}")
    unknown = sorted(set(table) - set(_REQUIRED) - set(_OPTIONAL))
    if unknown:
        raise where.error(unknown[0], "unknown key; expected among "
                          f"{', '.join(_REQUIRED + _OPTIONAL)}")
    for key in _REQUIRED:
        if key not in table:
            raise where.error(key, "missing; every shot needs project, motion and out")
    values = {key: _value(where, key, table[key], folder) for key in table if key != "name"}
    return Shot(name=name, index=index, source=path, **values)


def _value(where: _Where, key: str, value: Any, folder: Path) -> Any:
    """The checked value of ``key`` (relative paths resolved against ``folder``)."""
    if key in ("on_twos", "layers"):
        if not isinstance(value, bool):
            raise where.error(key, f"expected true or false, got {value!r}")
        return value
    if key == "size":
        if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= 8192:
            raise where.error(key, f"expected a whole number of pixels 16..8192, got {value!r}")
        return value
    if key == "fps":
        if isinstance(value, bool) or not isinstance(value, int | float) or value <= 0:
            raise where.error(key, f"expected a positive frame rate, got {value!r}")
        return float(value)
    if key == "formats":
        return _formats(where, value)
    if not isinstance(value, str) or not value.strip():
        raise where.error(key, f"expected a non-empty string, got {value!r}")
    if key == "project":
        project = _path(folder, value)
        if not project.is_dir():
            raise where.error(key, f"expected a project folder (NAME.sheetanim), "
                              f"{project} is not one")
        return project
    if key == "motion":
        return _motion(where, value, folder)
    if key == "out":
        return _path(folder, value)
    if key == "frames" and not _FRAMES.fullmatch(value):
        raise where.error(key, f"expected START:END frame numbers, got {value!r}")
    if key == "framing" and value not in ("shot", "follow"):
        raise where.error(key, f"expected shot or follow, got {value!r}")
    return value


def _motion(where: _Where, value: str, folder: Path) -> Path | str:
    """A built-in motion's name, or the BVH file ``value`` names."""
    if value in DEFAULT_MOTIONS:
        return value
    bvh = _path(folder, value)
    if not value.lower().endswith(".bvh") or not bvh.is_file():
        raise where.error("motion", f"expected a BVH file or a built-in motion "
                          f"({', '.join(DEFAULT_MOTIONS)}), got {value!r}")
    return bvh


def _path(folder: Path, value: str) -> Path:
    """``value`` (``~`` expanded) from ``folder`` when relative."""
    return folder / Path(value).expanduser()


def _formats(where: _Where, value: Any) -> tuple[str, ...]:
    """``['png', 'mp4']`` or ``'png,mp4'`` as a tuple of known formats."""
    items = value.split(",") if isinstance(value, str) else value
    if not isinstance(items, list) or not all(isinstance(v, str) for v in items):
        raise where.error("formats", f"expected a list of formats or 'png,mp4', got {value!r}")
    formats = tuple(dict.fromkeys(v.strip().lower() for v in items if v.strip()))
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise where.error("formats", f"expected formats among {', '.join(FORMATS)}, got "
                          f"{value!r}")
    return formats


def check_unique_shots(shots: Sequence[Shot]) -> None:
    """Refuse two shots of one name, or two writing into one folder.

    Raises
    ------
    InputError
        Naming the second shot and the first.
    """
    names: dict[str, Shot] = {}
    outs: dict[Path, Shot] = {}
    for shot in shots:
        if shot.name in names:
            raise shot.error("name", f"expected a name of its own, shot "
                             f"{names[shot.name].index} has it too")
        out = Path(os.path.normpath(shot.out))
        if out in outs:
            raise shot.error("out", f"expected a folder of its own, shot "
                             f"{outs[out].index} writes into {shot.out} too")
        names[shot.name] = shot
        outs[out] = shot
