"""Stick figures from JSON and SVG (reading, and writing JSON).

JSON (``STICK.json``)::

    {"pixels_per_metre": 200,                   (optional)
     "bone_lengths": {"left_elbow": 0.27, ...}, (optional; metres of the bone ending there)
     "frames": [{"joints": {"pelvis": [x, y], ...},       (pixels, x right, y down)
                 "thickness": {"left_wrist": 2, ...}},    (optional; extra strokes)
                ...]}

Joints are canonical names (every one of :data:`~sheetanim.motion.STICK_JOINTS` in each
frame); frames are in time order.

SVG: one ``<line>`` or ``<polyline>`` per bone whose ``id`` (or ``data-joint``) names the
joint the bone ends at; its first point is the parent joint, its last the joint itself, and
``data-strokes`` counts extra strokes over it. The pelvis is the first point of a bone
leaving it. Each ``<g>`` holding bones is one frame, in document order (a file without
groups is one frame); ``data-pixels-per-metre`` on the root gives the scale. Transforms are
refused (flatten them in the editor): a stick file is drawn in the drawing's own pixels.

The XML is parsed with defusedxml (no entities, no external references).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io._documents import parse_json, parse_xml, read_bytes, read_text
from sheetanim.io._svg_paths import MAX_VALUE, NUMBER, parse_number
from sheetanim.io.atomic import write_atomically
from sheetanim.motion import StickFigure, stick_parent_names
from sheetanim.skeleton import CANONICAL_JOINTS

#: Largest stick file read, bytes.
MAX_FILE_BYTES = 16 * 1024 * 1024
_KEYS = {"pixels_per_metre", "bone_lengths", "frames"}
_FRAME_KEYS = {"joints", "thickness"}
_NUMBERS = re.compile(NUMBER)


@dataclass(frozen=True, eq=False)
class StickFigureFile:
    """What a stick-figure file holds.

    Parameters
    ----------
    frames : tuple of StickFigure
        In time order, ``frame`` numbered from 0.
    bone_lengths : mapping of str to float
        Metres of the bone ending at each named joint (empty: the template's).
    pixels_per_metre : float or None
        The drawing's scale, when the file gives it.
    """

    frames: tuple[StickFigure, ...]
    bone_lengths: Mapping[str, float] = field(default_factory=dict)
    pixels_per_metre: float | None = None


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number")


def _number(value: Any, what: str, path: str | os.PathLike | None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not (np.isfinite(value) and 0 < value <= MAX_VALUE):
        raise InputError(f"{what}: expected a positive number, got {value!r:.60}", path=path)
    return float(value)


def read_stick_figures(path: str | os.PathLike) -> StickFigureFile:
    """Read a stick-figure file, JSON or SVG by its suffix (``.svg``), else JSON.

    Raises
    ------
    InputError
        Unreadable, malformed, or a bad figure (naming the file, frame and joint).
    """
    if os.fspath(path).lower().endswith(".svg"):
        return parse_stick_svg(read_bytes(path, "stick-figure SVG", MAX_FILE_BYTES),
                               source=path)
    return parse_stick_json(read_text(path, "stick-figure file"), path)


def parse_stick_json(text: str, path: str | os.PathLike | None = None) -> StickFigureFile:
    """The stick figures of JSON text; ``path`` names it in messages."""
    data = parse_json(text, path, "stick-figure file", parse_constant=_reject_constant)
    if not isinstance(data, dict) or not isinstance(data.get("frames"), list) \
            or not data["frames"]:
        raise InputError('expected an object with a non-empty "frames" list', path=path)
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r}; expected {sorted(_KEYS)}", path=path)
    scale = data.get("pixels_per_metre")
    scale = None if scale is None else _number(scale, "pixels_per_metre", path)
    lengths = data.get("bone_lengths") or {}
    if not isinstance(lengths, dict):
        raise InputError('"bone_lengths": expected {joint: metres}', path=path)
    lengths = {str(k): _number(v, f"bone_lengths: {k}", path) for k, v in lengths.items()}
    frames = tuple(_json_frame(item, i, path) for i, item in enumerate(data["frames"]))
    return StickFigureFile(frames, lengths, scale)


def _json_frame(item: Any, index: int, path: str | os.PathLike | None) -> StickFigure:
    if not isinstance(item, dict) or not isinstance(item.get("joints"), dict):
        raise InputError(f'frame {index}: expected {{"joints": {{name: [x, y]}}}}', path=path)
    unknown = sorted(set(item) - _FRAME_KEYS)
    if unknown:
        raise InputError(f"frame {index}: unknown key {unknown[0]!r}; expected "
                         f"{sorted(_FRAME_KEYS)}", path=path)
    thickness = item.get("thickness") or {}
    if not isinstance(thickness, dict) or not all(
            isinstance(v, int) and not isinstance(v, bool) for v in thickness.values()):
        raise InputError(f'frame {index}: "thickness": expected {{joint: stroke count}}',
                         path=path)
    try:
        return StickFigure.from_mapping(item["joints"], thickness, frame=index)
    except InputError as error:
        raise InputError(error.message, path=path) from None


def stick_figures_record(file: StickFigureFile) -> dict[str, Any]:
    """The JSON object of :func:`parse_stick_json` for ``file``."""
    record: dict[str, Any] = {}
    if file.pixels_per_metre is not None:
        record["pixels_per_metre"] = file.pixels_per_metre
    if file.bone_lengths:
        record["bone_lengths"] = dict(file.bone_lengths)
    record["frames"] = [
        {"joints": {n: [float(x), float(y)] for n, (x, y) in zip(f.names, f.points,
                                                                    strict=True)},
         **({"thickness": {n: int(t) for n, t in zip(f.names, f.thickness, strict=True) if t}}
            if np.any(f.thickness) else {})}
        for f in file.frames]
    return record


def write_stick_figures(path: str | os.PathLike, file: StickFigureFile) -> None:
    """Write ``file`` as stick-figure JSON (atomically)."""
    data = json.dumps(stick_figures_record(file), indent=1).encode("utf-8")
    write_atomically(path, lambda handle: handle.write(data))


def parse_stick_svg(data: bytes, *, source: str | os.PathLike | None = None
                    ) -> StickFigureFile:
    """The stick figures of SVG bytes; ``source`` names them in messages."""
    root = parse_xml(data, source, "stick-figure SVG")
    if _local(root.tag) != "svg":
        raise InputError(f"expected an <svg> root element, got <{_local(root.tag)}>",
                         path=source)
    groups: list[list[Any]] = []
    _collect(root, groups, None, source)
    if not groups:
        raise InputError("the SVG names no bone (a <line> or <polyline> whose id is a joint)",
                         path=source)
    scale = root.get("data-pixels-per-metre")
    scale = None if scale is None else _number(_svg_number(scale, source),
                                               "data-pixels-per-metre", source)
    frames = tuple(_svg_frame(bones, i, source) for i, bones in enumerate(groups))
    return StickFigureFile(frames, {}, scale)


def _local(tag: object) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _collect(element: Any, groups: list[list[Any]], current: list[Any] | None,
             source: str | os.PathLike | None, depth: int = 0) -> None:
    """Append each group's bone elements to ``groups`` (the root's own as one group)."""
    if element.get("transform"):
        raise InputError(f"<{_local(element.tag)}> has a transform; flatten transforms "
                         "before saving a stick figure", path=source)
    if depth > 32:
        raise InputError("elements nested deeper than 32", path=source)
    for child in element:
        tag = _local(child.tag)
        if tag == "g":
            bones: list[Any] = []
            _collect(child, groups, bones, source, depth + 1)
            if bones:
                groups.append(bones)
        elif tag in ("line", "polyline") and (child.get("data-joint") or child.get("id")):
            if child.get("transform"):
                raise InputError(f"<{tag}> has a transform; flatten transforms before "
                                 "saving a stick figure", path=source)
            if current is None:
                current = []
                groups.append(current)
            current.append(child)


def _svg_number(text: str, source: str | os.PathLike | None) -> float:
    try:
        return parse_number(text.strip())
    except ValueError as why:
        raise InputError(f"expected a number, got {text!r:.40}: {why}", path=source) from None


def _svg_points(element: Any, source: str | os.PathLike | None) -> np.ndarray:
    if _local(element.tag) == "line":
        values = [_svg_number(element.get(k) or "0", source) for k in ("x1", "y1", "x2", "y2")]
    else:
        values = [_svg_number(v, source) for v in _NUMBERS.findall(element.get("points") or "")]
    if len(values) < 4 or len(values) % 2:
        raise InputError(f"bone {element.get('id')!r}: expected at least two points",
                         path=source)
    return np.array(values).reshape(-1, 2)


def _svg_frame(bones: list[Any], index: int, source: str | os.PathLike | None) -> StickFigure:
    ends: dict[str, np.ndarray] = {}
    starts: dict[str, np.ndarray] = {}
    strokes: dict[str, int] = {}
    for element in bones:
        name = element.get("data-joint") or element.get("id")
        if name not in CANONICAL_JOINTS or name == "pelvis":
            raise InputError(f"frame {index}: bone {name!r} is not named after the joint it "
                             "ends at (a canonical joint other than the pelvis)", path=source)
        if name in ends:
            raise InputError(f"frame {index}: joint {name}: two bones end there", path=source)
        points = _svg_points(element, source)
        starts[name], ends[name] = points[0], points[-1]
        count = element.get("data-strokes")
        if count is not None:
            if not re.fullmatch(r"\s*\d{1,6}\s*", count):
                raise InputError(f"frame {index}: joint {name}: data-strokes {count!r} is not "
                                 "a stroke count", path=source)
            strokes[name] = int(count)
    names = tuple(sorted(("pelvis", *ends), key=CANONICAL_JOINTS.index))
    parents = dict(zip(names, stick_parent_names(names), strict=True))
    from_pelvis = [n for n in ends if parents[n] == "pelvis"]
    if not from_pelvis:
        raise InputError(f"frame {index}: joint pelvis is missing (no bone leaves it)",
                         path=source)
    joints = {"pelvis": starts[from_pelvis[0]], **ends}
    try:
        return StickFigure.from_mapping(joints, strokes, frame=index)
    except InputError as error:
        raise InputError(error.message, path=source) from None
