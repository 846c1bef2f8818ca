"""XDTS exposure sheets: the exported cells' timing for OpenToonz, Tahoma2D, Clip Studio Paint.

XDTS (eXchange Digital Time Sheet) is the JSON timesheet format Celsys published (file
format version 5, 2018-11-29) and OpenToonz/Tahoma2D import (File > Import > XDTS,
``toonz/sources/toonz/xdtsio.cpp``). The file is the identifier line
``exchangeDigitalTimeSheet Save Data`` followed by one JSON object::

    {"header": {"cut": "1", "scene": "1"},
     "timeTables": [{"name": "animation", "duration": 48,
                     "timeTableHeaders": [{"fieldId": 0, "names": ["frames"]}],
                     "fields": [{"fieldId": 0, "tracks": [
                         {"trackNo": 0, "frames": [
                             {"frame": 0, "data": [{"id": 0, "values": ["0"]}]},
                             {"frame": 2, "data": [{"id": 0, "values": ["1"]}]},
                             ...
                             {"frame": 48, "data": [{"id": 0,
                                                     "values": ["SYMBOL_NULL_CELL"]}]}]}]}]}],
     "version": 5}

Field 0 is the cell field; a track is a column (a level, ``trackNo`` 0 the bottom one) named
by the header's ``names``; a frame entry starts holding a cell (a drawing's number in the
level) until the next entry, and ``SYMBOL_NULL_CELL`` ends the exposure.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence

from sheetanim.errors import InputError
from sheetanim.io._documents import parse_json, read_text
from sheetanim.io.atomic import write_atomically

IDENTIFIER = "exchangeDigitalTimeSheet Save Data"
VERSION = 5
CELL_FIELD = 0
NULL_CELL = "SYMBOL_NULL_CELL"


def _cell(frame: int, value: str) -> dict:
    return {"frame": int(frame), "data": [{"id": 0, "values": [value]}]}


def exposure_sheet(tracks: Sequence[tuple[str, Sequence[int]]], hold: int = 1, *,
                   name: str = "animation") -> dict:
    """The XDTS document exposing every track's drawings in order, each for ``hold`` frames.

    Parameters
    ----------
    tracks : sequence of (level name, drawing numbers)
        Bottom column first; every track the same number of drawings (the cell values: the
        numbers in the drawings' file names).
    hold : int
        Frames each drawing is exposed (2: on twos).
    name : str
        The timesheet's name.

    Returns
    -------
    dict
        As :func:`write_xdts` writes it (after the identifier line).
    """
    counts = {len(cells) for _, cells in tracks}
    if not tracks or len(counts) != 1 or 0 in counts:
        raise InputError("expected tracks of one, positive number of drawings",
                         argument="tracks")
    if int(hold) != hold or hold < 1:
        raise InputError(f"expected a hold of at least one frame, got {hold!r}",
                         argument="hold")
    duration = counts.pop() * int(hold)
    columns = []
    for number, (_, cells) in enumerate(tracks):
        frames = [_cell(k * hold, str(int(c))) for k, c in enumerate(cells)]
        columns.append({"trackNo": number, "frames": [*frames, _cell(duration, NULL_CELL)]})
    table = {"name": str(name), "duration": duration,
             "timeTableHeaders": [{"fieldId": CELL_FIELD,
                                   "names": [str(level) for level, _ in tracks]}],
             "fields": [{"fieldId": CELL_FIELD, "tracks": columns}]}
    return {"header": {"cut": "1", "scene": "1"}, "timeTables": [table], "version": VERSION}


def write_xdts(path: str | os.PathLike, document: dict) -> None:
    """Write an XDTS document (the identifier line, then its JSON) atomically."""
    text = f"{IDENTIFIER}\n{json.dumps(document, indent=1)}\n".encode()
    write_atomically(path, lambda handle: handle.write(text))


def read_xdts(path: str | os.PathLike) -> dict:
    """The JSON object of an XDTS file, after checking its identifier line."""
    text = read_text(path, "XDTS exposure sheet")
    if not text.startswith(IDENTIFIER):
        raise InputError(f"expected an XDTS file starting with {IDENTIFIER!r}", path=path)
    return parse_json(text[len(IDENTIFIER):], path, "XDTS exposure sheet")
