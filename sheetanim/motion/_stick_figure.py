"""A 2D stick figure as drawn: canonical joints at pixel points, extra strokes counted per joint.

A stick figure (Mao et al., section 3) names the canonical joints it has; each joint's *stick
bone* runs to it from its nearest drawn ancestor (the forearm ends at the wrist, the chest's
bone runs from the pelvis when no spine joint is drawn). Bones are named after the joint they
end at, like :mod:`sheetanim.skeleton`'s. Extra strokes drawn over a joint, or over the bone
ending at it, count towards that joint's thickness: thicker means nearer the viewer.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.skeleton import CANONICAL_JOINTS, canonical_skeleton

#: Joints every stick figure draws (the paper's 13 and the head, the hips and the chest).
STICK_JOINTS: tuple[str, ...] = (
    "pelvis", "chest", "neck", "head",
    "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist",
    "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle",
)
#: A joint closer than this to the joint its bone starts from, pixels, lies on the same point
#: (a mis-snapped stroke; joints of different bones may cross).
SAME_POINT_PX = 0.5
_PARENTS = canonical_skeleton().parents


def stick_parent_names(names: tuple[str, ...]) -> tuple[str | None, ...]:
    """Each joint's nearest ancestor among ``names`` (canonical names), None for the root."""
    present = set(names)
    out: list[str | None] = []
    for name in names:
        parent = int(_PARENTS[CANONICAL_JOINTS.index(name)])
        while parent >= 0 and CANONICAL_JOINTS[parent] not in present:
            parent = int(_PARENTS[parent])
        out.append(None if parent < 0 else CANONICAL_JOINTS[parent])
    return tuple(out)


@dataclass(frozen=True, eq=False)
class StickFigure:
    """One drawn key pose.

    Parameters
    ----------
    names : tuple of str
        Canonical joint names, ``n`` of them, every one of :data:`STICK_JOINTS` among them,
        in canonical order (the constructor sorts them).
    points : (n, 2) float64
        Joint positions in the drawing, pixels, x right and y down.
    thickness : (n,) int64, optional
        Extra strokes over each joint or the bone ending at it; default none.
    frame : int, optional
        Position of this figure in its sequence, named by every message about it.

    Raises
    ------
    InputError
        An unknown, repeated or missing joint, a point that is not finite, a bone's two joints
        on one point (closer than :data:`SAME_POINT_PX`) or a negative thickness, naming the
        frame and the joint.
    """

    names: tuple[str, ...]
    points: np.ndarray
    thickness: np.ndarray = field(default=None)  # type: ignore[assignment]
    frame: int = 0

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.names)
        where = f"frame {self.frame}"
        for name in names:
            if name not in CANONICAL_JOINTS:
                raise InputError(f"{where}: unknown joint {name!r}; expected canonical names "
                                 f"such as {', '.join(STICK_JOINTS)}", argument="names")
            if names.count(name) > 1:
                raise InputError(f"{where}: joint {name} is given twice", argument="names")
        missing = [n for n in STICK_JOINTS if n not in names]
        if missing:
            raise InputError(f"{where}: joint {missing[0]} is missing; a stick figure draws "
                             f"every one of {', '.join(STICK_JOINTS)}", argument="names")
        points = np.asarray(self.points, dtype=np.float64)
        n = len(names)
        if points.shape != (n, 2):
            raise InputError(f"{where}: expected ({n}, 2) points, got {points.shape}",
                             argument="points")
        thickness = np.zeros(n, np.int64) if self.thickness is None else self.thickness
        thickness = np.asarray(thickness)
        if thickness.shape != (n,) or not np.all(np.isfinite(thickness)):
            raise InputError(f"{where}: expected ({n},) stroke counts", argument="thickness")
        order = sorted(range(n), key=lambda i: CANONICAL_JOINTS.index(names[i]))
        names = tuple(names[i] for i in order)
        points, thickness = points[order], thickness[order]
        _check_points(names, points, thickness, where)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "points", frozen_array(points))
        object.__setattr__(self, "thickness", frozen_array(thickness, np.int64))
        object.__setattr__(self, "frame", int(self.frame))

    @classmethod
    def from_mapping(cls, joints: Mapping[str, object], thickness: Mapping[str, int] | None = None,
                     frame: int = 0) -> StickFigure:
        """A figure from ``{joint: (x, y)}`` pixels and ``{joint: strokes}``.

        Raises
        ------
        InputError
            As the constructor, and for a thickness naming a joint the figure does not draw.
        """
        names = tuple(joints)
        points = np.array([_pair(joints[n], n, frame) for n in names], np.float64).reshape(-1, 2)
        counts = np.zeros(len(names), np.int64)
        for name, count in (thickness or {}).items():
            if name not in joints:
                raise InputError(f"frame {frame}: thickness given for joint {name}, which the "
                                 "figure does not draw", argument="thickness")
            counts[names.index(name)] = count
        return cls(names, points, counts, frame)

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of joint ``name`` in this figure."""
        if name not in self.names:
            raise InputError(f"frame {self.frame}: the figure has no joint {name}",
                             argument="name")
        return self.names.index(name)

    @cached_property
    def parents(self) -> np.ndarray:
        """(n,) int64: index of each joint's stick parent, -1 for the pelvis."""
        parents = stick_parent_names(self.names)
        out = np.array([-1 if p is None else self.names.index(p) for p in parents], np.int64)
        out.setflags(write=False)
        return out

    @cached_property
    def drawn_lengths(self) -> np.ndarray:
        """(n,) float64: drawn length of the bone ending at each joint, pixels (pelvis 0)."""
        parents = self.parents
        out = np.zeros(len(self))
        has = parents >= 0
        out[has] = np.linalg.norm(self.points[has] - self.points[parents[has]], axis=1)
        out.setflags(write=False)
        return out


def _pair(value: object, name: str, frame: int) -> tuple[float, float]:
    if (isinstance(value, (list, tuple, np.ndarray)) and len(value) == 2
            and all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                    for v in value)):
        return float(value[0]), float(value[1])
    raise InputError(f"frame {frame}: joint {name}: expected [x, y] pixels, got {value!r:.60}",
                     argument="joints")


def _check_points(names: tuple[str, ...], points: np.ndarray, thickness: np.ndarray,
                  where: str) -> None:
    bad = ~np.all(np.isfinite(points), axis=1)
    if np.any(bad):
        name = names[int(np.argmax(bad))]
        raise InputError(f"{where}: joint {name} is not at a finite point", argument="points")
    if np.any(thickness < 0):
        name = names[int(np.argmax(thickness < 0))]
        raise InputError(f"{where}: joint {name} has a negative stroke count",
                         argument="thickness")
    parents = stick_parent_names(names)
    for i, parent in enumerate(parents):
        if parent is None:
            continue
        if np.linalg.norm(points[i] - points[names.index(parent)]) < SAME_POINT_PX:
            x, y = points[i]
            raise InputError(f"{where}: joints {parent} and {names[i]} lie on one point "
                             f"({x:g}, {y:g}); each joint needs a point of its own",
                             argument="points")
