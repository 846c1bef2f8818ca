"""Strokes as JSON-serialisable records for ``Project.extras`` (the format of
:mod:`sheetanim.io.strokes_json`: ``{"points", "pressure", "width", "colour"}``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from sheetanim.errors import InputError
from sheetanim.strokes import Stroke


def stroke_record(stroke: Stroke) -> dict[str, Any]:
    """One stroke as a JSON object, coordinates rounded to 1/1000 px."""
    return {
        "points": [[round(float(x), 3), round(float(y), 3)] for x, y in stroke.points],
        "pressure": [round(float(p), 4) for p in stroke.pressure],
        "width": round(stroke.width, 4),
        "colour": [round(float(c), 4) for c in stroke.colour],
    }


def stroke_from_record(record: Any, where: str) -> Stroke:
    """A stroke from :func:`stroke_record`'s object; ``where`` names it in errors."""
    if not isinstance(record, dict) or "points" not in record:
        raise InputError(f"{where}: expected a stroke object with 'points'", argument="extras")
    try:
        points = np.asarray(record["points"], dtype=np.float64)
        pressure = np.asarray(record.get("pressure") or np.ones(len(points)), dtype=np.float64)
        return Stroke(points, pressure, float(record.get("width", 2.0)),
                      np.asarray(record.get("colour", (0.1, 0.1, 0.12, 1.0)), np.float64))
    except (TypeError, ValueError) as error:
        raise InputError(f"{where}: expected numbers ({error})", argument="extras") from error
    except InputError as error:
        raise InputError(f"{where}: {error.message}", argument="extras") from error


def strokes_by_view(records: Any, layer: str) -> dict[str, list[Stroke]]:
    """``{view: [Stroke]}`` from ``extras[layer]`` (``{view: [record, ...]}``)."""
    if records is None:
        return {}
    if not isinstance(records, dict):
        raise InputError(f"expected extras[{layer!r}] as {{view: [stroke, ...]}}",
                         argument="extras")
    return {view: [stroke_from_record(r, f"{layer}.{view}[{n}]") for n, r in enumerate(items)]
            for view, items in records.items()}
