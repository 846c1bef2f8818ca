"""Read and write the joints placed on a model sheet's views.

Two formats are read:

* JSON ``{"front": {joint: [x, y], ...}, "side": {...}}`` with canonical joint names and
  source-image pixels (a bare ``{joint: [x, y]}`` is the front view alone; ``null`` marks a
  joint left unplaced).
* AnimatedDrawings ``char_cfg.yaml`` (a ``skeleton`` list of ``{name, loc, parent}``), front
  view only. Its joints are mapped onto canonical names by where AnimatedDrawings puts them:
  ``hip`` (= ``root``) is the pelvis, ``torso`` the chest, ``hand`` the wrist, ``foot`` the
  ankle, and ``neck`` - which AnimatedDrawings places at the centre of the face - becomes the
  canonical ``head``; it sits higher on the head than the template's head joint (the skull's
  pivot), so a sheet read from it gets a longer neck bone and a shorter head bone. Canonical
  joints it lacks (spine, neck, clavicles, hands, toes, head top) stay NaN for
  :func:`sheetanim.sheet.place_joints` to derive.

Only the writer's JSON format is written. The files are checked as they are read: unknown
joint names, required joints missing and malformed positions raise :class:`InputError` naming
the file; left and right swapped in the front view give a :class:`SwappedJointsWarning`
(or are swapped back with ``fix_swaps=True``). Joints outside the image need the image size:
see :func:`sheetanim.sheet.validate_joints`.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io._documents import parse_json, parse_yaml, read_text
from sheetanim.io.atomic import atomic_path
from sheetanim.sheet import (
    REQUIRED_SHEET_JOINTS,
    VIEW_NAMES,
    ViewJoints,
    left_right_swaps,
    swap_left_right,
)
from sheetanim.skeleton import CANONICAL_JOINTS

#: AnimatedDrawings joint name -> canonical joint name (``root`` duplicates ``hip``).
ANIMATED_DRAWINGS_JOINTS: dict[str, str] = {
    "hip": "pelvis", "torso": "chest", "neck": "head",
    "right_shoulder": "right_shoulder", "right_elbow": "right_elbow", "right_hand": "right_wrist",
    "left_shoulder": "left_shoulder", "left_elbow": "left_elbow", "left_hand": "left_wrist",
    "right_hip": "right_hip", "right_knee": "right_knee", "right_foot": "right_ankle",
    "left_hip": "left_hip", "left_knee": "left_knee", "left_foot": "left_ankle",
}


MAX_COORDINATE_PX = 1e6
"""Largest joint coordinate taken, pixels (sheets are at most some thousand pixels a side)."""


class SwappedJointsWarning(UserWarning):
    """Left and right joints look swapped in a front view."""


def joint_coordinate(value: object) -> float | None:
    """A number within :data:`MAX_COORDINATE_PX` as a float, else None.

    None also for an integer too large for a float, and for NaN.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if abs(number) <= MAX_COORDINATE_PX else None  # also refuses NaN


def _position(value: object, where: str, path: str) -> list[float]:
    if value is None:
        return [np.nan, np.nan]
    xy = [joint_coordinate(v) for v in value] if isinstance(value, (list, tuple)) else []
    if len(xy) != 2 or None in xy:
        raise InputError(f"{where}: expected [x, y] pixel coordinates within "
                         f"{MAX_COORDINATE_PX:g} px, got {str(value)[:80]}", argument="path",
                         path=path)
    return xy


def _view_joints(view: str, table: Mapping[str, list[float]], path: str) -> ViewJoints:
    unknown = sorted(set(table) - set(CANONICAL_JOINTS))
    if unknown:
        raise InputError(f"unknown joint names {', '.join(unknown)} in view {view!r}; expected "
                         f"{', '.join(CANONICAL_JOINTS)}", argument="path", path=path)
    positions = np.full((len(CANONICAL_JOINTS), 2), np.nan)
    for name, value in table.items():
        positions[CANONICAL_JOINTS.index(name)] = value
    joints = ViewJoints(view, CANONICAL_JOINTS, positions)
    missing = [n for n in REQUIRED_SHEET_JOINTS if joints.get(n) is None]
    if missing:
        raise InputError(f"view {view!r} lacks required joints {', '.join(missing)}",
                         argument="path", path=path)
    return joints


def _parse_json(data: object, path: str) -> dict[str, dict[str, list[float]]]:
    if not isinstance(data, dict) or not data:
        raise InputError("expected a JSON object of views or joints", argument="path", path=path)
    views = data if set(data) <= set(VIEW_NAMES) else {"front": data}
    out = {}
    for view, table in views.items():
        if not isinstance(table, dict):
            raise InputError(f"view {view!r}: expected an object {{joint: [x, y]}}",
                             argument="path", path=path)
        out[view] = {str(k): _position(v, f"view {view!r}, joint {k!r}", path)
                     for k, v in table.items()}
    return out


def _parse_animated_drawings(data: dict, path: str) -> dict[str, dict[str, list[float]]]:
    bones = data.get("skeleton")
    if not isinstance(bones, list):
        raise InputError("expected a 'skeleton' list of {name, loc, parent}", argument="path",
                         path=path)
    table = {}
    for i, bone in enumerate(bones):
        if not isinstance(bone, dict) or "name" not in bone or "loc" not in bone:
            raise InputError(f"skeleton entry {i}: expected {{name, loc, parent}}",
                             argument="path", path=path)
        name = str(bone["name"])
        if name == "root":
            continue
        if name not in ANIMATED_DRAWINGS_JOINTS:
            raise InputError(f"unknown AnimatedDrawings joint {name!r}; expected root, "
                             f"{', '.join(ANIMATED_DRAWINGS_JOINTS)}", argument="path", path=path)
        table[ANIMATED_DRAWINGS_JOINTS[name]] = _position(bone["loc"], f"joint {name!r}", path)
    return {"front": table}


def read_joints_file(path: str | os.PathLike, *, fix_swaps: bool = False
                     ) -> dict[str, ViewJoints]:
    """Joints per view from a JSON joints file or an AnimatedDrawings ``char_cfg.yaml``.

    Parameters
    ----------
    path : str or PathLike
    fix_swaps : bool
        Swap back the left/right pairs that look swapped in the front view instead of
        warning about them.

    Returns
    -------
    dict of str to ViewJoints
        ``'front'`` and, when the file has one, ``'side'``; every canonical joint, NaN where
        unplaced.

    Raises
    ------
    InputError
        Unreadable or malformed file, unknown joint names, required joints missing.
    """
    path = Path(path)
    text = read_text(path, "joints file")
    where = str(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        data = parse_yaml(text, path, "joints file")
        if not isinstance(data, dict):
            raise InputError("expected an AnimatedDrawings char_cfg mapping", argument="path",
                             path=path)
        tables = _parse_animated_drawings(data, where)
    else:
        data = parse_json(text, path, "joints file")
        tables = _parse_json(data, where)
    joints = {view: _view_joints(view, table, where) for view, table in tables.items()}
    if "front" not in joints:
        raise InputError("expected a 'front' view", argument="path", path=path)
    pairs = left_right_swaps(joints["front"])
    if pairs and fix_swaps:
        joints["front"] = swap_left_right(joints["front"], pairs)
    elif pairs:
        warnings.warn(SwappedJointsWarning(
            f"{where}: left and right look swapped in the front view for "
            f"{', '.join(pairs)} (the character's left is on the image's right); pass "
            "fix_swaps=True to swap them back"), stacklevel=2)
    return joints


def write_joints_file(path: str | os.PathLike, joints: Mapping[str, ViewJoints]) -> None:
    """Write joints per view as ``{"front": {joint: [x, y]}, "side": {...}}`` JSON, atomically.

    Parameters
    ----------
    path : str or PathLike
    joints : mapping of view name to ViewJoints
        Unplaced (NaN) joints are left out.
    """
    if not isinstance(joints, Mapping) or not joints:
        raise InputError("expected a mapping of view name to ViewJoints", argument="joints")
    for view, value in joints.items():
        if view not in VIEW_NAMES or not isinstance(value, ViewJoints):
            raise InputError(f"expected views {VIEW_NAMES} mapped to ViewJoints, got {view!r}",
                             argument="joints")
    data = {view: joints[view].as_dict() for view in VIEW_NAMES if view in joints}
    with atomic_path(path, ".json") as tmp:
        tmp.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
