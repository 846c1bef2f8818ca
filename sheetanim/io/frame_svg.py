"""SVG frames (serialisation only): colour regions as filled paths under the strokes.

The regions' geometry is made by :mod:`sheetanim.render` (:func:`sheetanim.render.colour_regions`);
this module writes it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from sheetanim.io.atomic import atomic_path
from sheetanim.io.svg_writer import format_strokes_svg
from sheetanim.strokes import Stroke

Regions = Sequence[tuple[np.ndarray, Sequence[np.ndarray]]]
"""Colour regions: ``((4,) RGBA in 0..1, [(n, 2) polygons])`` each, painted in order."""


def _polygon_data(polygons: Sequence[np.ndarray]) -> str:
    parts = []
    for poly in polygons:
        pts = " L ".join(f"{x:.1f} {y:.1f}" for x, y in poly)
        parts.append(f"M {pts} Z")
    return " ".join(parts)


def format_frame_svg(strokes: Sequence[Stroke], size: tuple[int, int],
                     regions: Regions | None = None) -> str:
    """One frame as SVG: colour regions (filled paths, even-odd) under the strokes (paths)."""
    text = format_strokes_svg(strokes, size)
    if regions is None:
        return text
    lines = ['  <g id="colour">']
    for n, (rgba, polygons) in enumerate(regions):
        r, g, b = (int(round(c * 255)) for c in rgba[:3])
        lines.append(f'    <path id="region{n}" d="{_polygon_data(polygons)}" '
                     f'fill="#{r:02x}{g:02x}{b:02x}" fill-rule="evenodd" stroke="none"/>')
    lines.append("  </g>")
    marker = '  <g id="strokes">'
    return text.replace(marker, "\n".join(lines) + "\n" + marker, 1)


def write_frame_svg(path: str | os.PathLike, strokes: Sequence[Stroke], size: tuple[int, int],
                    regions: Regions | None = None) -> None:
    """Write :func:`format_frame_svg`'s document atomically."""
    text = format_frame_svg(strokes, size, regions)
    with atomic_path(path, suffix=".svg") as tmp:
        tmp.write_text(text, encoding="utf-8")
