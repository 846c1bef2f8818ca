"""A stick figure being sketched, with the paper's on-line assistance, without Qt.

Mao et al., "Sketch gesture for 3D stick figure animation", section 3: bones are straight
strokes; each new stroke snaps to the joints already drawn (within :attr:`StickSketch.radius`
stage pixels) and is recognised, from the body's topology and the direction it is drawn in, as
one bone of the reference skeleton (the character's own, else the canonical one); a bone drawn
longer than its true length is clamped to it and flagged; bones drawn at (nearly) their true
length are *full*, shorter ones *foreshortened*, shown in other colours. A stroke drawn over a
bone or a joint already drawn is a thickness cue ("nearer", section 3.3) and counts on that
joint. Any drawing order works once the first stroke (the torso by default, as the paper starts
from a default part) is down.

Stage coordinates are pixels of the square stage (the preview's frame image), x right, y down.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from sheetanim.errors import InputError

#: Pixels a stroke may run past its bone's true length before it is cut to it (the pen's
#: last pixel of wobble is no stretch worth a flag).
LENGTH_SLACK_PX = 0.5
#: Bones drawn within this share of their true length count as full length (not foreshortened).
FULL_LENGTH = 0.93


@dataclass(frozen=True, eq=False)
class StickReference:
    """The skeleton a sketch is checked against: its bones, true lengths and rest directions.

    Parameters
    ----------
    bones : tuple of (str, str)
        (parent, child) joint names, parents before children; the first bone is the part the
        first stroke is taken for.
    lengths : mapping of str to float
        True length of the bone ending at each child joint, metres.
    directions : mapping of str to (2,) float64
        Unit direction of each bone in the rest pose seen from the front, stage axes (x right,
        y down): what tells a sideways stroke from an upward one at a joint with several bones.
    pixels_per_metre : float
        Stage pixels per metre of the skeleton.
    """

    bones: tuple[tuple[str, str], ...]
    lengths: Mapping[str, float]
    directions: Mapping[str, np.ndarray]
    pixels_per_metre: float

    def __post_init__(self) -> None:
        if not self.bones or not (np.isfinite(self.pixels_per_metre)
                                  and self.pixels_per_metre > 0):
            raise InputError("expected bones and a positive pixels_per_metre",
                             argument="reference")
        missing = [c for _, c in self.bones if not self.lengths.get(c, 0) > 0]
        if missing:
            raise InputError(f"expected a positive true length for the bones ending at "
                             f"{', '.join(missing)}", argument="lengths")

    @property
    def joints(self) -> tuple[str, ...]:
        """Every joint of the bones, parents first."""
        names = [self.bones[0][0]]
        names += [c for _, c in self.bones]
        return tuple(names)

    def pixel_length(self, child: str) -> float:
        """True length of the bone ending at ``child``, stage pixels."""
        return float(self.lengths[child]) * self.pixels_per_metre

    def bones_at(self, joint: str) -> list[tuple[str, str]]:
        """The bones (parent, child) that meet at ``joint``."""
        return [b for b in self.bones if joint in b]


def stick_reference(names: Iterable[str], rest_positions: np.ndarray,
                    bones: Iterable[tuple[str, str]], pixels_per_metre: float,
                    lengths: Mapping[str, float] | None = None) -> StickReference:
    """The reference of a skeleton in its rest pose.

    Parameters
    ----------
    names : iterable of str
        The skeleton's joint names.
    rest_positions : (J, 3) float64
        Their rest positions, metres, y up, the figure facing +z.
    bones : iterable of (str, str)
        The stick figure's bones (parent, child), each pair joints of ``names``.
    pixels_per_metre : float
    lengths : mapping of str to float, optional
        True bone lengths by child joint (metres); by default the rest distances.
    """
    index = {n: i for i, n in enumerate(names)}
    rest = np.asarray(rest_positions, np.float64)
    bones = tuple((str(a), str(b)) for a, b in bones)
    unknown = sorted({j for b in bones for j in b} - set(index))
    if unknown:
        raise InputError(f"the skeleton has no joints {unknown}", argument="bones")
    offsets = {c: rest[index[c]] - rest[index[p]] for p, c in bones}
    directions = {}
    for c, d in offsets.items():
        flat = np.array([d[0], -d[1]])  # seen from the front, y down
        norm = np.linalg.norm(flat)
        directions[c] = flat / norm if norm > 1e-9 else np.array([0.0, 1.0])
    true = {c: float(np.linalg.norm(d)) for c, d in offsets.items()}
    true.update({k: float(v) for k, v in (lengths or {}).items() if k in true})
    return StickReference(bones, true, directions, float(pixels_per_metre))


@dataclass(frozen=True)
class DrawnBone:
    """A bone of the sketch: its joints and how its drawn length compares with the true one.

    ``drawn`` and ``true`` are stage pixels; ``clamped`` when the stroke was longer than the
    true length (by more than :data:`LENGTH_SLACK_PX`) and cut to it; ``full`` when drawn at
    (nearly) its true length, else it is foreshortened.
    """

    parent: str
    child: str
    drawn: float
    true: float
    clamped: bool

    @property
    def full(self) -> bool:
        """Whether the bone is drawn at (nearly) its true length: not foreshortened."""
        return self.drawn >= FULL_LENGTH * self.true

    @property
    def foreshortened(self) -> bool:
        """Whether the bone is drawn shorter than its true length (it points in or out)."""
        return not self.full


@dataclass(frozen=True)
class Recognition:
    """What a stroke from ``start`` to ``end`` is taken for.

    ``kind`` is ``'bone'`` (a new bone from ``parent`` at ``parent_at`` to ``child`` at
    ``child_at``, stage pixels, the new end clamped to the true length; ``new`` names the joint
    the stroke adds, ``'both'`` for the first stroke), ``'thickness'`` (a cue on the joint
    ``child``) or ``'rejected'`` (``message`` says why).
    """

    kind: str
    parent: str = ""
    child: str = ""
    new: str = ""
    parent_at: np.ndarray = field(default_factory=lambda: np.zeros(2))
    child_at: np.ndarray = field(default_factory=lambda: np.zeros(2))
    drawn: float = 0.0
    true: float = 0.0
    clamped: bool = False
    message: str = ""


class StickSketch:
    """A stick figure being drawn over the stage (see the module notes).

    Parameters
    ----------
    reference : StickReference
    radius : float
        Snapping radius, stage pixels.
    """

    def __init__(self, reference: StickReference, radius: float = 14.0) -> None:
        self.reference = reference
        self.radius = float(radius)
        self.joints: dict[str, np.ndarray] = {}
        self.bones: list[DrawnBone] = []
        self.thickness: dict[str, int] = {}
        # what each stroke added, to take strokes back one at a time
        self._history: list[tuple[str, str]] = []

    @classmethod
    def from_joints(cls, reference: StickReference, joints: Mapping[str, object],
                    thickness: Mapping[str, int] | None = None,
                    radius: float = 14.0) -> StickSketch:
        """A sketch holding ``joints`` (name -> (x, y) stage pixels), e.g. a key pose's.

        The reference's bones whose two joints are given are drawn, in the reference's order;
        thickness counts are kept as given.
        """
        sketch = cls(reference, radius)
        for parent, child in reference.bones:
            if parent in joints and child in joints:
                a, b = (np.asarray(joints[n], np.float64) for n in (parent, child))
                added = [n for n in (parent, child) if n not in sketch.joints]
                sketch.joints.update({n: np.asarray(joints[n], np.float64) for n in added})
                true = reference.pixel_length(child)
                sketch.bones.append(DrawnBone(parent, child, float(np.linalg.norm(b - a)),
                                              true, False))
                sketch._history.append(("bone", ",".join(added)))
        for name, count in (thickness or {}).items():
            if count > 0:
                sketch.thickness[name] = int(count)
        return sketch

    # ------------------------------------------------------------------ state

    @property
    def drawn(self) -> set[str]:
        """Child joints of the bones drawn."""
        return {b.child for b in self.bones}

    def missing(self) -> list[tuple[str, str]]:
        """The reference's bones not drawn yet."""
        drawn = self.drawn
        return [b for b in self.reference.bones if b[1] not in drawn]

    @property
    def complete(self) -> bool:
        """Whether every bone of the reference is drawn."""
        return not self.missing()

    def bone(self, child: str) -> DrawnBone | None:
        """The drawn bone ending at ``child``, or None."""
        return next((b for b in self.bones if b.child == child), None)

    def positions(self) -> dict[str, tuple[float, float]]:
        """Joint name -> (x, y) stage pixels of every joint drawn."""
        return {n: (float(p[0]), float(p[1])) for n, p in self.joints.items()}

    # ------------------------------------------------------------------ recognition

    def snap(self, point) -> str | None:
        """The drawn joint nearest ``point`` within :attr:`radius`, or None."""
        point = np.asarray(point, np.float64)
        best, dist = None, self.radius
        for name, p in self.joints.items():
            d = float(np.linalg.norm(p - point))
            if d <= dist:
                best, dist = name, d
        return best

    def recognise(self, start, end) -> Recognition:
        """What a stroke from ``start`` to ``end`` (stage pixels) would be, changing nothing."""
        start, end = np.asarray(start, np.float64), np.asarray(end, np.float64)
        if not (np.all(np.isfinite(start)) and np.all(np.isfinite(end))):
            return Recognition("rejected", message="the stroke has no finite points")
        if not self.joints:
            parent, child = self.reference.bones[0]
            # The first part's lower end is its parent when it points up (the torso).
            up = self.reference.directions[child][1] < 0
            low, high = (start, end) if start[1] >= end[1] else (end, start)
            a, b = (low, high) if up else (high, low)
            return self._bone(parent, child, a, b, new="both")
        a, b = self.snap(start), self.snap(end)
        if a is None and b is not None:
            a, b, start, end = b, a, end, start  # drawn toward a joint: the same bone
        if a is None:
            over = self._along_bone(start, end)
            if over is not None:
                return Recognition("thickness", child=over,
                                   message=f"thicker bone to {over.replace('_', ' ')}")
            return Recognition("rejected", message="start or end each bone at a joint "
                                                   "already drawn")
        if np.linalg.norm(end - self.joints[a]) < self.radius or a == b:
            return Recognition("thickness", child=a, message=f"thicker {a.replace('_', ' ')}")
        if b is not None:
            over = self._over_bone(a, b)
            if over is not None:
                return Recognition("thickness", child=over,
                                   message=f"thicker bone to {over.replace('_', ' ')}")
        return self._candidate(a, end - self.joints[a])

    def _over_bone(self, a: str, b: str) -> str | None:
        """The drawn bone joining ``a`` and ``b``, named by its child; None when none does."""
        drawn = next((x for x in self.bones if {x.parent, x.child} == {a, b}), None)
        return None if drawn is None else drawn.child

    def _along_bone(self, start: np.ndarray, end: np.ndarray) -> str | None:
        """The drawn bone both ends of a stroke lie near (within the radius), by its child."""
        for bone in self.bones:
            p, c = self.joints[bone.parent], self.joints[bone.child]
            axis = c - p
            span = max(float(axis @ axis), 1e-9)
            near = [np.linalg.norm(p + np.clip((q - p) @ axis / span, 0, 1) * axis - q)
                    <= self.radius for q in (start, end)]
            if all(near):
                return bone.child
        return None

    def _candidate(self, joint: str, direction: np.ndarray) -> Recognition:
        """The undrawn bone at ``joint`` best matching ``direction`` (stage pixels)."""
        drawn = self.drawn
        options = []
        for parent, child in self.reference.bones_at(joint):
            if child in drawn:
                continue
            # From the bone's child end the stroke runs to its parent: the direction reversed.
            sign = 1.0 if parent == joint else -1.0
            if sign < 0 and parent in self.joints:
                continue  # both ends exist: only a closing stroke would make it
            cosine = float(np.dot(self.reference.directions[child], sign * direction)
                           / max(np.linalg.norm(direction), 1e-9))
            options.append((cosine, parent, child))
        if not options:
            what = "a chain end" if len(self.reference.bones_at(joint)) == 1 else "complete"
            return Recognition("rejected", message=f"{joint.replace('_', ' ')} is {what}: "
                                                   f"nothing more joins it")
        _, parent, child = max(options)
        start = self.joints[joint]
        end = start + direction
        if parent == joint:
            return self._bone(parent, child, start, end, new=child)
        return self._bone(parent, child, end, start, new=parent)

    def _bone(self, parent: str, child: str, a: np.ndarray, b: np.ndarray,
              new: str) -> Recognition:
        """The bone from ``a`` (parent) to ``b`` (child), its new end clamped to the length."""
        true = self.reference.pixel_length(child)
        drawn = float(np.linalg.norm(b - a))
        clamped = drawn > true + LENGTH_SLACK_PX
        if drawn < 1e-6:
            return Recognition("rejected", message="the stroke has no length")
        if clamped:
            # The joint the stroke adds moves; the one it starts from stays.
            if new == parent:
                a = b + (a - b) * (true / drawn)
            else:
                b = a + (b - a) * (true / drawn)
        message = f"{parent} → {child}".replace("_", " ")
        if clamped:
            message += f": longer than its true length ({drawn:.0f} > {true:.0f} px), clamped"
        return Recognition("bone", parent, child, new, np.array(a, np.float64),
                           np.array(b, np.float64), min(drawn, true), true, clamped, message)

    # ------------------------------------------------------------------ changes

    def add_stroke(self, points) -> Recognition:
        """Add a stroke ((n, 2) stage pixels, n >= 2): a bone, a thickness cue or nothing.

        Returns what it was taken for; a rejected stroke changes nothing.
        """
        points = np.asarray(points, np.float64).reshape(-1, 2)
        if len(points) < 1:
            return Recognition("rejected", message="an empty stroke")
        got = self.recognise(points[0], points[-1])
        if got.kind == "thickness":
            self.thickness[got.child] = self.thickness.get(got.child, 0) + 1
            self._history.append(("thickness", got.child))
        elif got.kind == "bone":
            added = [got.parent, got.child] if got.new == "both" else [got.new]
            for name in added:
                self.joints[name] = got.parent_at if name == got.parent else got.child_at
            self.bones.append(DrawnBone(got.parent, got.child, got.drawn, got.true, got.clamped))
            self._history.append(("bone", ",".join(added)))
        return got

    def undo(self) -> bool:
        """Take the last stroke back; False when nothing is drawn."""
        if not self._history:
            return False
        kind, what = self._history.pop()
        if kind == "thickness":
            self.thickness[what] -= 1
            if not self.thickness[what]:
                del self.thickness[what]
        else:
            self.bones.pop()
            for name in what.split(","):
                self.joints.pop(name, None)
        return True

    def clear(self) -> None:
        """Remove everything drawn."""
        self.joints.clear()
        self.bones.clear()
        self.thickness.clear()
        self._history.clear()
