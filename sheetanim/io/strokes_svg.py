"""Strokes from an SVG file of lines drawn over the sheet in Inkscape or Krita (reading only).

Every stroked ``path`` subpath, ``polyline``, ``polygon``, ``line``, ``rect``, ``circle`` and
``ellipse`` becomes one :class:`~sheetanim.strokes.Stroke`; curves (C/S/Q/T/A, absolute and
relative) are flattened into short chords. Coordinates are the root element's user units (the
viewBox frame) after every group's ``transform``: draw over the sheet image placed at 1:1 and
they are sheet pixels; :attr:`SvgStrokes.view_box` and :attr:`SvgStrokes.size` tell the frame.

Width comes from ``stroke-width`` (scaled by the transforms), colour from ``stroke``,
``stroke-opacity`` and ``opacity``, read from attributes and ``style`` and inherited from
groups. The ``data-width`` and ``data-pressure`` attributes that
:mod:`sheetanim.io.svg_writer` writes restore per-sample pressure.

The XML is parsed with defusedxml: entity declarations and external references are refused.
Elements that are not strokes (text, images, ``use``) and broken ones (a malformed path, NaN
coordinates, a one-point stroke) are skipped with a warning; a file with no stroke at all, or
that is not SVG, raises :class:`~sheetanim.errors.InputError`.

The path-data tokeniser, curve flattening and arc conversion (SVG 1.1 appendix F.6.5) are
hand-written: no small, well-kept library provides them.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io._documents import parse_xml, read_bytes
from sheetanim.io._svg_paths import MAX_VALUE, NUMBER, SkipElement, count_chords, parse_number
from sheetanim.io._svg_paths import path_polylines as _path_polylines
from sheetanim.strokes import Stroke

#: Largest SVG file read, bytes.
MAX_FILE_BYTES = 64 * 1024 * 1024
_MAX_DEPTH = 200

_SVG_NS = "http://www.w3.org/2000/svg"
_SHAPES = {"path", "polyline", "polygon", "line", "rect", "circle", "ellipse"}
_GROUPS = {"svg", "g", "a", "switch"}
# Containers of things that are not drawn where they stand (or not drawn at all).
_SILENT = {"defs", "metadata", "title", "desc", "style", "script", "clipPath", "mask",
           "symbol", "marker", "pattern", "linearGradient", "radialGradient", "filter",
           "namedview"}
_NAMED_COLOURS = {
    "black": (0, 0, 0), "white": (255, 255, 255), "red": (255, 0, 0),
    "green": (0, 128, 0), "lime": (0, 255, 0), "blue": (0, 0, 255),
    "yellow": (255, 255, 0), "cyan": (0, 255, 255), "aqua": (0, 255, 255),
    "magenta": (255, 0, 255), "fuchsia": (255, 0, 255), "gray": (128, 128, 128),
    "grey": (128, 128, 128), "silver": (192, 192, 192), "maroon": (128, 0, 0),
    "navy": (0, 0, 128), "olive": (128, 128, 0), "purple": (128, 0, 128),
    "teal": (0, 128, 128), "orange": (255, 165, 0), "brown": (165, 42, 42),
    "darkgray": (169, 169, 169), "darkgrey": (169, 169, 169), "dimgray": (105, 105, 105),
    "dimgrey": (105, 105, 105),
}
_UNITS = {"": 1.0, "px": 1.0, "pt": 96 / 72, "pc": 16.0, "mm": 96 / 25.4, "cm": 96 / 2.54,
          "in": 96.0}
_NUMBERS = re.compile(NUMBER)
_TRANSFORM = re.compile(r"\s*,?\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)")


@dataclass(frozen=True, eq=False)
class SvgStrokes:
    """What an SVG file gave.

    Parameters
    ----------
    strokes : tuple of Stroke
        In document order, root user units.
    warnings : tuple of str
        One line per element skipped or read approximately.
    view_box : (4,) float64 or None
        The root's ``viewBox`` (min-x, min-y, width, height), when it has one.
    size : (2,) float64 or None
        The root's ``width`` and ``height`` in CSS pixels, when given in absolute units.
    """

    strokes: tuple[Stroke, ...]
    warnings: tuple[str, ...]
    view_box: np.ndarray | None = None
    size: np.ndarray | None = None


def read_strokes_svg(path: str | os.PathLike, *, chord_px: float = 1.0) -> SvgStrokes:
    """Read the strokes of an SVG file.

    Parameters
    ----------
    path : str or PathLike
    chord_px : float
        Length of the chords that flattened curves are made of, pixels after transforms.

    Raises
    ------
    InputError
        The file cannot be read, is too large, is not well-formed XML, declares entities or
        external references, is not SVG, or holds no stroke.
    """
    data = read_bytes(path, "SVG file", MAX_FILE_BYTES)
    return parse_strokes_svg(data, source=str(path), chord_px=chord_px)


def parse_strokes_svg(data: bytes, *, source: str | None = None,
                      chord_px: float = 1.0) -> SvgStrokes:
    """Read the strokes of SVG text; as :func:`read_strokes_svg`, ``source`` names it."""
    if not (np.isfinite(chord_px) and chord_px > 0):
        raise InputError(f"expected a positive chord length, got {chord_px!r}",
                         argument="chord_px")
    if not data.strip():
        raise InputError("the SVG is empty", path=source)
    root = parse_xml(data, source, "SVG")
    if _local_name(root.tag) != "svg":
        raise InputError(f"expected an <svg> root element, got <{_local_name(root.tag)}>",
                         path=source)
    reader = _Reader(chord_px)
    reader.walk(root, np.eye(3), _Paint(), 0)
    if not reader.strokes:
        why = "; ".join(reader.warnings[:5])
        raise InputError("the SVG holds no stroke" + (f" ({why})" if why else ""), path=source)
    view_box = _view_box(root.get("viewBox"))
    width, height = (_length(root.get(k), None) for k in ("width", "height"))
    size = None if width is None or height is None else np.array([width, height])
    return SvgStrokes(tuple(reader.strokes), tuple(reader.warnings), view_box, size)


@dataclass(frozen=True)
class _Paint:
    """Inherited presentation properties."""

    stroke: str | None = None  # None: not set anywhere (SVG's initial value is 'none')
    fill: str | None = None
    width: str = "1"
    stroke_opacity: float = 1.0
    opacity: float = 1.0


def _local_name(tag: object) -> str:
    if not isinstance(tag, str):
        return ""  # comments and processing instructions
    return tag.rsplit("}", 1)[-1]


def _namespace(tag: str) -> str:
    return tag[1:].split("}", 1)[0] if tag.startswith("{") else ""


def _properties(element) -> dict[str, str]:
    props = {k: v for k, v in element.attrib.items() if "}" not in k}
    for item in (element.get("style") or "").split(";"):
        if ":" in item:
            key, value = item.split(":", 1)
            props[key.strip()] = value.strip()
    return props


def _float(text: str | None, default: float) -> float:
    try:
        return default if text is None else float(text)
    except ValueError:
        return default


def _length(text: str | None, default: float | None) -> float | None:
    if text is None:
        return default
    match = re.fullmatch(rf"\s*({NUMBER})\s*([a-z]*)\s*", text)
    if not match or match.group(2) not in _UNITS:
        return default
    value = float(match.group(1)) * _UNITS[match.group(2)]
    return value if abs(value) <= MAX_VALUE else default


def _view_box(text: str | None) -> np.ndarray | None:
    if not text:
        return None
    try:
        values = [parse_number(v) for v in _NUMBERS.findall(text)]
    except ValueError:
        return None
    return np.array(values) if len(values) == 4 else None


def _colour(text: str) -> tuple[float, float, float] | None:
    """RGB in [0, 1]; None when the colour is not understood."""
    text = text.strip().lower()
    if text.startswith("#"):
        hexes = text[1:]
        if len(hexes) == 3:
            hexes = "".join(c * 2 for c in hexes)
        if re.fullmatch(r"[0-9a-f]{6}([0-9a-f]{2})?", hexes):
            return tuple(int(hexes[i:i + 2], 16) / 255.0 for i in (0, 2, 4))
        return None
    match = re.fullmatch(r"rgba?\(([^)]*)\)", text)
    if match:
        parts = [p.strip() for p in match.group(1).split(",")]
        if len(parts) < 3:
            return None
        try:
            rgb = [float(p[:-1]) / 100.0 if p.endswith("%") else float(p) / 255.0
                   for p in parts[:3]]
        except ValueError:
            return None
        return tuple(min(max(c, 0.0), 1.0) for c in rgb)
    if text in _NAMED_COLOURS:
        return tuple(c / 255.0 for c in _NAMED_COLOURS[text])
    if text == "currentcolor":
        return (0.0, 0.0, 0.0)
    return None


def _transform(text: str | None) -> np.ndarray:
    """(3, 3) float64 affine matrix of an SVG transform list."""
    matrix = np.eye(3)
    if not text:
        return matrix
    pos = 0
    for match in _TRANSFORM.finditer(text):
        if text[pos:match.start()].strip(" ,"):
            raise SkipElement(f"transform {text!r} is not understood")
        pos = match.end()
        name = match.group(1)
        try:
            args = [parse_number(v) for v in _NUMBERS.findall(match.group(2))]
        except ValueError as why:
            raise SkipElement(f"transform {name}: {why}") from None
        step = np.eye(3)
        if name == "matrix" and len(args) == 6:
            step[:2] = np.array(args).reshape(3, 2).T
        elif name == "translate" and len(args) in (1, 2):
            step[:2, 2] = [args[0], args[1] if len(args) == 2 else 0.0]
        elif name == "scale" and len(args) in (1, 2):
            step[0, 0], step[1, 1] = args[0], args[1] if len(args) == 2 else args[0]
        elif name == "rotate" and len(args) in (1, 3):
            a = math.radians(args[0])
            rot = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0],
                            [0, 0, 1]])
            cx, cy = (args[1], args[2]) if len(args) == 3 else (0.0, 0.0)
            shift = np.array([[1, 0, cx], [0, 1, cy], [0, 0, 1]])
            back = np.array([[1, 0, -cx], [0, 1, -cy], [0, 0, 1]])
            step = shift @ rot @ back
        elif name == "skewX" and len(args) == 1:
            step[0, 1] = math.tan(math.radians(args[0]))
        elif name == "skewY" and len(args) == 1:
            step[1, 0] = math.tan(math.radians(args[0]))
        else:
            raise SkipElement(f"transform {name}({match.group(2)}) has the wrong arguments")
        matrix = matrix @ step
    if text[pos:].strip(" ,"):
        raise SkipElement(f"transform {text!r} is not understood")
    if not np.all(np.isfinite(matrix)):
        raise SkipElement(f"transform {text!r} is not finite")
    return matrix


class _Reader:
    def __init__(self, chord_px: float) -> None:
        self.chord_px = chord_px
        self.strokes: list[Stroke] = []
        self.warnings: list[str] = []

    def _name(self, element, tag: str) -> str:
        ident = element.get("id")
        return f"<{tag} id={ident!r}>" if ident else f"<{tag}>"

    def walk(self, element, matrix: np.ndarray, paint: _Paint, depth: int) -> None:
        tag = _local_name(element.tag)
        if not tag:
            return
        if _namespace(element.tag) not in ("", _SVG_NS):
            return  # editor metadata (sodipodi:namedview, inkscape:*, rdf:*)
        if tag in _SILENT:
            return
        if depth > _MAX_DEPTH:
            self.warnings.append(f"{self._name(element, tag)}: nested deeper than "
                                 f"{_MAX_DEPTH}; skipped")
            return
        props = _properties(element)
        if props.get("display", "").strip() == "none":
            return
        try:
            local = matrix @ _transform(element.get("transform"))
            if tag == "svg" and depth > 0:
                shift = np.eye(3)
                shift[:2, 2] = [_length(element.get("x"), 0.0), _length(element.get("y"), 0.0)]
                local = local @ shift
        except SkipElement as why:
            self.warnings.append(f"{self._name(element, tag)}: {why}; skipped")
            return
        paint = _Paint(
            stroke=props.get("stroke", paint.stroke),
            fill=props.get("fill", paint.fill),
            width=props.get("stroke-width", paint.width),
            stroke_opacity=_float(props.get("stroke-opacity"), paint.stroke_opacity),
            opacity=paint.opacity * _float(props.get("opacity"), 1.0),
        )
        if tag in _GROUPS:
            for child in element:
                self.walk(child, local, paint, depth + 1)
        elif tag in _SHAPES:
            try:
                self._shape(element, tag, local, paint)
            except SkipElement as why:
                self.warnings.append(f"{self._name(element, tag)}: {why}; skipped")
        else:
            self.warnings.append(f"{self._name(element, tag)}: not a stroke; skipped")

    def _shape(self, element, tag: str, matrix: np.ndarray, paint: _Paint) -> None:
        stroke = paint.stroke
        if stroke is None and paint.fill is not None and paint.fill.strip() not in (
                "none", "transparent"):
            raise SkipElement("a filled shape with no stroke")
        if stroke is not None and stroke.strip().lower() in ("none", "transparent"):
            raise SkipElement("stroke is none")
        rgb = (0.0, 0.0, 0.0) if stroke is None else _colour(stroke)
        if rgb is None:
            self.warnings.append(f"{self._name(element, tag)}: stroke colour {stroke!r} is "
                                 "not understood; drawn black")
            rgb = (0.0, 0.0, 0.0)
        alpha = min(max(paint.stroke_opacity * paint.opacity, 0.0), 1.0)
        linear = matrix[:2, :2]
        scale = math.sqrt(abs(np.linalg.det(linear)))
        width = _length(paint.width, 1.0) * scale
        if not (math.isfinite(width) and width > 0):
            raise SkipElement(f"stroke-width {paint.width!r} is not a positive length")
        chord = self.chord_px / max(scale, 1e-12)
        polylines = self._polylines(element, tag, chord)
        stored_width = _float(element.get("data-width"), math.nan) * scale
        pressure_text = element.get("data-pressure")
        for points in polylines:
            world = points @ linear.T + matrix[:2, 2]
            if not np.all(np.isfinite(world)):
                self.warnings.append(f"{self._name(element, tag)}: coordinates are not "
                                     "finite; a stroke skipped")
                continue
            step = np.concatenate([[True], np.any(np.diff(world, axis=0) != 0, axis=1)])
            world_kept = world[step]
            if len(world_kept) < 2:
                self.warnings.append(f"{self._name(element, tag)}: a stroke of one point; "
                                     "skipped")
                continue
            pressure = np.ones(len(world_kept))
            stroke_width = width
            if pressure_text is not None and len(polylines) == 1 and math.isfinite(
                    stored_width) and stored_width > 0:
                values = np.array([_float(v, math.nan) for v in
                                   _NUMBERS.findall(pressure_text)])
                if len(values) == len(world) and np.all((values >= 0) & (values <= 1)):
                    pressure, stroke_width = values[step], stored_width
            self.strokes.append(Stroke(world_kept, pressure, stroke_width, (*rgb, alpha)))
        if not polylines:
            raise SkipElement("no coordinates")

    def _polylines(self, element, tag: str, chord: float) -> list[np.ndarray]:
        get = element.get
        if tag == "path":
            return _path_polylines(get("d") or "", chord)
        if tag in ("polyline", "polygon"):
            text = get("points") or ""
            if re.sub(rf"{NUMBER}|[\s,]", "", text):
                raise SkipElement("points are not a list of numbers")
            try:
                values = [parse_number(v) for v in _NUMBERS.findall(text)]
            except ValueError as why:
                raise SkipElement(f"points: {why}") from None
            if len(values) % 2:
                raise SkipElement("points hold an odd count of numbers")
            points = np.array(values, dtype=np.float64).reshape(-1, 2)
            if tag == "polygon" and len(points):
                points = np.vstack([points, points[:1]])
            return [points] if len(points) else []
        numbers = {k: _length(get(k), math.nan) for k in
                   ("x1", "y1", "x2", "y2", "x", "y", "width", "height", "cx", "cy", "r",
                    "rx", "ry")}
        if tag == "line":
            pts = np.array([[numbers["x1"], numbers["y1"]], [numbers["x2"], numbers["y2"]]])
            return [np.nan_to_num(pts, nan=0.0)]
        if tag == "rect":
            x, y = (0.0 if math.isnan(numbers[k]) else numbers[k] for k in ("x", "y"))
            w, h = numbers["width"], numbers["height"]
            if not (w > 0 and h > 0):
                raise SkipElement("rect without a positive width and height")
            return [np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h], [x, y]])]
        cx, cy = (0.0 if math.isnan(numbers[k]) else numbers[k] for k in ("cx", "cy"))
        rx, ry = (numbers["r"], numbers["r"]) if tag == "circle" else (numbers["rx"],
                                                                      numbers["ry"])
        if not (rx > 0 and ry > 0):
            raise SkipElement(f"{tag} without a positive radius")
        count = count_chords(2 * math.pi * max(rx, ry), chord, 16, 4096)
        t = np.linspace(0.0, 2 * math.pi, count + 1)
        return [np.column_stack([cx + rx * np.cos(t), cy + ry * np.sin(t)])]


