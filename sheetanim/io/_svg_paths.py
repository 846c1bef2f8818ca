"""SVG path data flattened into polylines (for :mod:`sheetanim.io.strokes_svg`).

The path grammar's tokens, cubic and quadratic Beziers flattened by one matrix product with
a cached Bernstein basis, and elliptical arcs, all in user units.
"""

from __future__ import annotations

import functools
import math
import re

import numpy as np

#: Largest magnitude of a coordinate, length or transform argument read, user units (more is a
#: typo or an attack: squares of such numbers overflow in the curve and arc arithmetic).
MAX_VALUE = 1e7
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PATH_TOKEN = re.compile(rf"\s*,?\s*(?:([MmLlHhVvCcSsQqTtAaZz])|({NUMBER})|(\S))")
# Radii below this are zero (a straight line, as SVG says of a zero radius): dividing by them
# overflows.
_MIN_RADIUS = 1e-9
# Bernstein polynomials by degree as coefficients of 1, t, t^2...: basis = powers @ matrix.
_BERNSTEIN_COEFFICIENTS = {2: np.array([[1.0, 0, 0], [-2, 2, 0], [1, -2, 1]]),
                           3: np.array([[1.0, 0, 0, 0], [-3, 3, 0, 0], [3, -6, 3, 0],
                                        [-1, 3, -3, 1]])}
_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}


class SkipElement(Exception):
    """One element cannot be read; the reader warns and goes on."""


def parse_number(text: str) -> float:
    """``text`` as a float within :data:`MAX_VALUE`; ValueError otherwise (NaN included)."""
    value = float(text)
    if not abs(value) <= MAX_VALUE:
        raise ValueError(f"{text[:20]} is not a number within {MAX_VALUE:g}")
    return value


def count_chords(span: float, chord: float, low: int, high: int) -> int:
    """Chords to flatten ``span`` into: ``span / chord`` within [low, high].

    ``high`` when the ratio is not finite.
    """
    ratio = span / chord if chord > 0 else math.inf
    return int(min(max(math.ceil(ratio), low), high)) if math.isfinite(ratio) else high


def _tokens(d: str) -> list[str | float]:
    out: list[str | float] = []
    for match in _PATH_TOKEN.finditer(d):
        command, number, junk = match.groups()
        if junk is not None:
            raise SkipElement(f"path data has {junk!r} at character {match.start(3)}")
        if command is not None:
            out.append(command)
        elif number is not None:
            try:
                out.append(parse_number(number))
            except ValueError as why:
                raise SkipElement(f"path data: {why}") from None
    return out


@functools.lru_cache(maxsize=128)
def _bernstein(count: int, degree: int) -> np.ndarray:
    """(count, degree + 1) float64: the Bernstein basis at ``t = 1/count, ..., 1``.

    Row ``k`` weighs the control points for the ``k``-th point after the first; read-only,
    shared by every curve flattened into ``count`` chords.
    """
    t = np.linspace(0.0, 1.0, count + 1)[1:, None]
    basis = (t ** np.arange(degree + 1)) @ _BERNSTEIN_COEFFICIENTS[degree]
    basis.setflags(write=False)
    return basis


def _bezier(control: np.ndarray, chord: float) -> np.ndarray:
    """Points along a quadratic or cubic Bezier after its first control point."""
    step = np.diff(control, axis=0)
    length = float(np.sqrt((step * step).sum(axis=1)).sum())
    # One matrix product per curve: 5 times faster than evaluating the polynomials.
    return _bernstein(count_chords(length, chord, 2, 512), len(control) - 1) @ control


def _arc(start: np.ndarray, rx: float, ry: float, angle: float, large: bool, sweep: bool,
         end: np.ndarray, chord: float) -> np.ndarray:
    """Points along an elliptical arc after its start (SVG 1.1 F.6.5 and F.6.6)."""
    rx, ry = abs(rx), abs(ry)
    if rx < _MIN_RADIUS or ry < _MIN_RADIUS or np.allclose(start, end):
        return end[None, :]
    phi = math.radians(angle)
    c, s = math.cos(phi), math.sin(phi)
    dx, dy = (start - end) / 2.0
    x1, y1 = c * dx + s * dy, -s * dx + c * dy
    grow = (x1 / rx) ** 2 + (y1 / ry) ** 2
    if grow > 1:
        rx, ry = rx * math.sqrt(grow), ry * math.sqrt(grow)
    num = rx * rx * ry * ry - rx * rx * y1 * y1 - ry * ry * x1 * x1
    den = rx * rx * y1 * y1 + ry * ry * x1 * x1
    root = math.sqrt(max(num, 0.0) / den) if den > 0 else 0.0
    if large == sweep:
        root = -root
    cx1, cy1 = root * rx * y1 / ry, -root * ry * x1 / rx
    centre = np.array([c * cx1 - s * cy1, s * cx1 + c * cy1]) + (start + end) / 2.0
    theta = math.atan2((y1 - cy1) / ry, (x1 - cx1) / rx)
    delta = math.atan2((-y1 - cy1) / ry, (-x1 - cx1) / rx) - theta
    if sweep and delta < 0:
        delta += 2 * math.pi
    elif not sweep and delta > 0:
        delta -= 2 * math.pi
    count = count_chords(abs(delta) * max(rx, ry), chord, 2, 1024)
    t = theta + delta * np.linspace(0.0, 1.0, count + 1)[1:]
    ex, ey = rx * np.cos(t), ry * np.sin(t)
    points = np.column_stack([c * ex - s * ey, s * ex + c * ey]) + centre
    points[-1] = end
    return points


def path_polylines(d: str, chord: float) -> list[np.ndarray]:
    """Each subpath of SVG path data as a polyline (hand-written path-data interpreter)."""
    tokens = _tokens(d)
    subpaths: list[list[np.ndarray]] = []
    current = np.zeros(2)
    start = np.zeros(2)
    last_control: np.ndarray | None = None
    last_command = ""
    command = ""
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if isinstance(token, str):
            command = token
            i += 1
            if command in "Zz":
                if subpaths:
                    subpaths[-1].append(start[None, :].copy())
                current = start.copy()
                last_command, last_control = "Z", None
                continue
        elif not command or command in "Zz":
            raise SkipElement("path data does not start with a move")
        upper = command.upper()
        count = _ARGS[upper]
        args = tokens[i:i + count]
        if len(args) < count or any(isinstance(a, str) for a in args):
            raise SkipElement(f"path command {command} needs {count} numbers")
        i += count
        vals = np.array(args, dtype=np.float64)
        relative = command.islower()
        base = current if relative else np.zeros(2)
        if upper == "M":
            current = base + vals
            start = current.copy()
            subpaths.append([current[None, :].copy()])
            # Further pairs after a move are lines.
            command = "l" if relative else "L"
            last_control = None
            last_command = "M"
            continue
        if not subpaths:
            raise SkipElement("path data does not start with a move")
        if last_command == "Z":
            subpaths.append([current[None, :].copy()])
        if upper == "L":
            end = base + vals
            new = end[None, :]
        elif upper == "H":
            end = np.array([vals[0] + (current[0] if relative else 0.0), current[1]])
            new = end[None, :]
        elif upper == "V":
            end = np.array([current[0], vals[0] + (current[1] if relative else 0.0)])
            new = end[None, :]
        elif upper in "CS":
            if upper == "C":
                c1, c2, end = base + vals[0:2], base + vals[2:4], base + vals[4:6]
            else:
                c1 = (2 * current - last_control if last_command in "CS"
                      and last_control is not None else current.copy())
                c2, end = base + vals[0:2], base + vals[2:4]
            new = _bezier(np.array([current, c1, c2, end]), chord)
            last_control = c2
        elif upper in "QT":
            if upper == "Q":
                c1, end = base + vals[0:2], base + vals[2:4]
            else:
                c1 = (2 * current - last_control if last_command in "QT"
                      and last_control is not None else current.copy())
                end = base + vals[0:2]
            new = _bezier(np.array([current, c1, end]), chord)
            last_control = c1
        else:  # A
            end = base + vals[5:7]
            new = _arc(current, vals[0], vals[1], vals[2], bool(vals[3]), bool(vals[4]),
                       end, chord)
        subpaths[-1].append(new)
        current = end
        last_command = upper
        if upper not in "CSQT":
            last_control = None
    return [np.vstack(parts) for parts in subpaths]
