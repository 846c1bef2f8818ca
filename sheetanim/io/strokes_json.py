"""Stroke lists as JSON (reading and writing only).

The file is a list of strokes, each an object::

    [{"points": [[x, y], ...], "pressure": [p, ...], "width": w, "colour": [r, g, b, a]}, ...]

``points`` (pixels, x right, y down) is required; ``pressure`` (each in [0, 1], default all 1),
``width`` (pixels at full pressure, default 2) and ``colour`` (RGBA in [0, 1], default near
black) are optional. An object ``{"strokes": [...]}`` is read too. This module owns the
stroke object: :func:`stroke_record` and :func:`stroke_from_record` are what project files
(:mod:`sheetanim.io.project_records`) store strokes as.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io._documents import parse_json, read_text
from sheetanim.io.atomic import atomic_path
from sheetanim.strokes import Stroke

_DEFAULT_WIDTH = 2.0
#: Largest coordinate and width read, pixels: beyond them a file is broken (1e308 was taken, and
#: overflowed where the stroke was drawn).
MAX_COORDINATE_PX = 1e7
MAX_WIDTH_PX = 1e4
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
    text = read_text(path, "strokes file")
    document = parse_json(text, path, "strokes file", parse_constant=_reject_constant)
    if isinstance(document, dict) and "strokes" in document:
        document = document["strokes"]
    if not isinstance(document, list):
        raise InputError("expected a list of stroke objects", path=path)
    return [_stroke(item, n, path) for n, item in enumerate(document)]


def stroke_record(stroke: Stroke) -> dict[str, Any]:
    """One stroke as its JSON object, coordinates rounded to 1/1000 px."""
    return {
        "points": [[round(float(x), 3), round(float(y), 3)] for x, y in stroke.points],
        "pressure": [round(float(p), 4) for p in stroke.pressure],
        "width": round(stroke.width, 4),
        "colour": [round(float(c), 4) for c in stroke.colour],
    }


def stroke_from_record(record: Any, where: str) -> Stroke:
    """A stroke from its JSON object (:func:`stroke_record`'s, or one written by hand).

    Raises
    ------
    InputError
        A malformed object; the message starts with ``where`` (e.g. ``'stroke 3'``).
    """
    if not isinstance(record, Mapping) or "points" not in record:
        raise InputError(f"{where}: expected an object with 'points'")
    try:
        points = np.asarray(record["points"], dtype=np.float64)
        pressure = (np.ones(len(points)) if record.get("pressure") is None
                    else np.asarray(record["pressure"], dtype=np.float64))
        width = float(record.get("width", _DEFAULT_WIDTH))
        colour = np.asarray(record.get("colour", _DEFAULT_COLOUR), dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as error:  # Overflow: a 400-digit integer
        raise InputError(f"{where}: expected numbers ({error})") from error
    finite = points[np.isfinite(points)]  # NaN and infinity are the stroke's to refuse
    if np.any(np.abs(finite) > MAX_COORDINATE_PX) or abs(width) > MAX_WIDTH_PX:
        raise InputError(f"{where}: expected coordinates within {MAX_COORDINATE_PX:g} px and a "
                         f"width within {MAX_WIDTH_PX:g} px")
    try:
        return Stroke(points, pressure, width, colour)
    except InputError as error:
        raise InputError(f"{where}: {error.message}", argument=error.argument) from error


def _stroke(item: object, index: int, path: str | os.PathLike) -> Stroke:
    try:
        return stroke_from_record(item, f"stroke {index}")
    except InputError as error:
        raise InputError(error.message, argument=error.argument, path=path) from error


def write_strokes_json(path: str | os.PathLike, strokes: Sequence[Stroke]) -> None:
    """Write strokes as JSON, atomically; coordinates rounded to 1/1000 px."""
    document = []
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
        document.append(stroke_record(stroke))
    with atomic_path(path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(document, separators=(",", ":")) + "\n", encoding="utf-8")
