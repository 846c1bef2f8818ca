"""Strokes as an SVG document (writing only), for Inkscape and browsers.

One ``<path>`` per stroke, in drawing order. Two ways to show pen pressure:

- ``'centreline'`` (default): the stroke's samples as ``M x y L ...`` with round caps and
  joins, ``stroke-width`` the stroke's mean drawn width (width times mean pressure). The exact
  width and pressure ride along as ``data-width`` and ``data-pressure``, so
  :func:`sheetanim.io.strokes_svg.read_strokes_svg` reads the strokes back unchanged and the
  path stays editable as a line in Inkscape.
- ``'outline'``: the variable-width outline (:func:`sheetanim.strokes.stroke_outline`)
  as a filled path, nonzero fill rule; looks like the raster render but is a shape, not a line.

The document has an XML declaration, the SVG namespace, ``width``/``height`` in pixels and a
``viewBox`` in the strokes' pixel frame.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io._svg_numbers import format_numbers
from sheetanim.io.atomic import atomic_path
from sheetanim.strokes import Stroke, stroke_outline

MODES = ("centreline", "outline")


def _number(value: float) -> str:
    text = f"{value:.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _hex(colour: np.ndarray) -> str:
    r, g, b = (int(round(float(c) * 255)) for c in colour[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


def _path_data(points: np.ndarray, closed: bool) -> str:
    points = np.asarray(points, np.float64)
    head, rest = format_numbers(points[:1]), format_numbers(points[1:])
    return "M " + head + " L " + rest + (" Z" if closed else "")


def format_strokes_svg(strokes: Sequence[Stroke], size: tuple[float, float], *,
                       mode: str = "centreline", background: str | None = None) -> str:
    """The SVG document text.

    Parameters
    ----------
    strokes : sequence of Stroke
    size : (2,) float
        (width, height) of the strokes' pixel frame: the viewBox and the document size.
    mode : str
        ``'centreline'`` or ``'outline'`` (see the module notes).
    background : str, optional
        A CSS colour for a full-size rectangle under the strokes; transparent when omitted.
    """
    if mode not in MODES:
        raise InputError(f"expected one of {', '.join(MODES)}, got {mode!r}", argument="mode")
    try:
        width, height = (float(v) for v in size)
    except (TypeError, ValueError) as error:
        raise InputError(f"expected (width, height), got {size!r}", argument="size") from error
    if not (np.isfinite(width) and np.isfinite(height) and width > 0 and height > 0):
        raise InputError(f"expected a positive size, got {size!r}", argument="size")
    w, h = _number(width), _number(height)
    lines = ['<?xml version="1.0" encoding="UTF-8" standalone="no"?>',
             f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{w}" '
             f'height="{h}" viewBox="0 0 {w} {h}">']
    if background is not None:
        lines.append(f'  <rect x="0" y="0" width="{w}" height="{h}" '
                     f'fill={quoteattr(background)}/>')
    lines.append('  <g id="strokes">')
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
        colour, opacity = _hex(stroke.colour), _number(float(stroke.colour[3]))
        if mode == "centreline":
            mean_width = max(stroke.width * float(stroke.pressure.mean()), 0.05)
            pressure = format_numbers(stroke.pressure)
            lines.append(
                f'    <path id="stroke{n}" d="{_path_data(stroke.points, False)}" fill="none" '
                f'stroke="{colour}" stroke-opacity="{opacity}" '
                f'stroke-width="{_number(mean_width)}" stroke-linecap="round" '
                f'stroke-linejoin="round" data-width="{_number(stroke.width)}" '
                f'data-pressure="{pressure}"/>')
        else:
            outline = stroke_outline(stroke)
            lines.append(
                f'    <path id="stroke{n}" d="{_path_data(outline, True)}" fill="{colour}" '
                f'fill-opacity="{opacity}" fill-rule="nonzero" stroke="none"/>')
    lines += ["  </g>", "</svg>", ""]
    return "\n".join(lines)


def write_strokes_svg(path: str | os.PathLike, strokes: Sequence[Stroke],
                      size: tuple[float, float], *, mode: str = "centreline",
                      background: str | None = None) -> None:
    """Write strokes as an SVG file, atomically (see :func:`format_strokes_svg`)."""
    text = format_strokes_svg(strokes, size, mode=mode, background=background)
    with atomic_path(path, suffix=".svg") as tmp:
        tmp.write_text(text, encoding="utf-8")
