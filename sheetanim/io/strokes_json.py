"""Stroke lists as JSON (reading and writing only).

The file is a list of strokes, each an object::

    [{"points": [[x, y], ...], "pressure": [p, ...], "width": w, "colour": [r, g, b, a]}, ...]

``points`` (pixels, x right, y down) is required; ``pressure`` (each in [0, 1], default all 1),
``width`` (pixels at full pressure, default 2) and ``colour`` (RGBA in [0, 1], default near
black) are optional. An object ``{"strokes": [...]}`` is read too.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import atomic_path
from sheetanim.strokes import Stroke

_DEFAULT_WIDTH = 2.0
_DEFAULT_COLOUR = (0.1, 0.1, 0.12, 1.0)


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number")


def read_strokes_json(path: str | os.PathLike) -> list[Stroke]:
    """Read a stroke list written by :func:`write_strokes_json` (or by hand).

    Raises
    ------
    InputError
        Not JSON, not a list of stroke objects, or a stroke with fewer than two points, NaN or
        infinite coordinates, pressures outside [0, 1] or a bad width or colour; the message
        names the stroke's index.
    """
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError as error:
        raise InputError(f"cannot read the file: {error.strerror}", path=path) from error
    except UnicodeDecodeError as error:
        raise InputError("expected UTF-8 JSON text", path=path) from error
    try:
        document = json.loads(text, parse_constant=_reject_constant)
    except ValueError as error:
        line = getattr(error, "lineno", None)
        raise InputError(f"expected JSON: {error}", path=path, line=line) from error
    if isinstance(document, dict) and "strokes" in document:
        document = document["strokes"]
    if not isinstance(document, list):
        raise InputError("expected a list of stroke objects", path=path)
    return [_stroke(item, n, path) for n, item in enumerate(document)]


def _stroke(item: object, index: int, path: str | os.PathLike) -> Stroke:
    where = f"stroke {index}"
    if not isinstance(item, dict) or "points" not in item:
        raise InputError(f"{where}: expected an object with 'points'", path=path)
    try:
        points = np.asarray(item["points"], dtype=np.float64)
        pressure = (np.ones(len(points)) if item.get("pressure") is None
                    else np.asarray(item["pressure"], dtype=np.float64))
        width = float(item.get("width", _DEFAULT_WIDTH))
        colour = np.asarray(item.get("colour", _DEFAULT_COLOUR), dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputError(f"{where}: expected numbers ({error})", path=path) from error
    try:
        return Stroke(points, pressure, width, colour)
    except InputError as error:
        raise InputError(f"{where}: {error.message}", argument=error.argument,
                         path=path) from error


def write_strokes_json(path: str | os.PathLike, strokes: Sequence[Stroke]) -> None:
    """Write strokes as JSON, atomically; coordinates rounded to 1/1000 px."""
    document = []
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
        document.append({
            "points": [[round(float(x), 3), round(float(y), 3)] for x, y in stroke.points],
            "pressure": [round(float(p), 4) for p in stroke.pressure],
            "width": round(stroke.width, 4),
            "colour": [round(float(c), 4) for c in stroke.colour],
        })
    with atomic_path(path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(document, separators=(",", ":")) + "\n", encoding="utf-8")
