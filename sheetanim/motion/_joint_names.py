"""Match a source skeleton's joints to the canonical joints by name and hierarchy.

Names alone are ambiguous (``LeftShoulder`` is the clavicle in Mixamo and CMU but the shoulder
joint in SMPL and amc2bvh files; ``upperleg01`` and ``upperleg02`` both name the thigh), so each
name is first labelled with the part it suggests (:mod:`sheetanim.motion._body_parts`) and the
roles are then resolved along the limb chains, from the wrist and ankle upwards. A canonical
joint sits where its bone *starts*: ``left_hip`` is the topmost thigh joint, ``left_knee`` the
topmost shin joint, ``left_shoulder`` the topmost upper-arm joint. Hand-written: no library
matches rig naming conventions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sheetanim.errors import InputError
from sheetanim.motion._body_parts import JointLabel, Part, Side, label_joint
from sheetanim.skeleton import CANONICAL_JOINTS

# Where the canonical spine and chest sit along pelvis -> neck, as a fraction of its length
# (from canonical_skeleton(): pelvis 0.95 m, spine 1.07 m, chest 1.25 m, neck 1.45 m).
_SPINE_FRACTION = 0.24
_CHEST_FRACTION = 0.60
# Joints closer than this fraction of the pelvis-neck distance to an end sit on it.
_COINCIDENT = 0.03


@dataclass(frozen=True, eq=False)
class JointMapping:
    """Which source joint plays each canonical joint.

    Parameters
    ----------
    mapping : dict of str to str
        Canonical joint name -> source joint name, for the canonical joints found.
    unmapped : tuple of str
        Source joints no canonical joint uses (fingers, twist bones, face...), source order.
    missing : tuple of str
        Canonical joints no source joint plays, canonical order.
    """

    mapping: dict[str, str]
    unmapped: tuple[str, ...]
    missing: tuple[str, ...]


class _Hierarchy:
    """Parent links, depths and labels of a source skeleton, for walking its chains."""

    def __init__(self, names: Sequence[str], parents: np.ndarray,
                 rest: np.ndarray | None) -> None:
        self.names = tuple(names)
        self.parents = parents
        self.rest = rest
        self.labels: tuple[JointLabel, ...] = tuple(label_joint(n) for n in self.names)
        depth = np.zeros(len(self.names), dtype=np.int64)
        for j, p in enumerate(parents):
            depth[j] = 0 if p < 0 else depth[p] + 1
        self.depth = depth

    def ancestors(self, j: int) -> list[int]:
        """Strict ancestors of ``j``, nearest first."""
        out = []
        p = int(self.parents[j])
        while p >= 0:
            out.append(p)
            p = int(self.parents[p])
        return out

    def descendants(self, j: int) -> list[int]:
        """Strict descendants of ``j`` (parents precede children in BVH order)."""
        inside = {j}
        out = []
        for k in range(j + 1, len(self.names)):
            if int(self.parents[k]) in inside:
                inside.add(k)
                out.append(k)
        return out

    def distance(self, a: int, b: int) -> float:
        """Rest distance between two joints (1 when rest positions are unknown)."""
        if self.rest is None:
            return 1.0
        return float(np.linalg.norm(self.rest[a] - self.rest[b]))

    def of(self, joints: list[int] | range, parts: set[Part], side: Side | None) -> list[int]:
        return [j for j in joints if self.labels[j].part in parts
                and (side is None or self.labels[j].side is side)]

    def topmost(self, joints: list[int]) -> int | None:
        return min(joints, key=lambda j: (self.depth[j], j)) if joints else None

    def lowest(self, joints: list[int]) -> int | None:
        return max(joints, key=lambda j: (self.depth[j], -j)) if joints else None

    def parent_of(self, j: int | None) -> int | None:
        """Nearest ancestor that is not a helper bone."""
        if j is None:
            return None
        for a in self.ancestors(j):
            if self.labels[a].part is not Part.HELPER:
                return a
        return None


def _first(*candidates: int | None) -> int | None:
    """First candidate that was found (joint 0 is a valid answer, so no ``or``)."""
    return next((c for c in candidates if c is not None), None)


def _leg(h: _Hierarchy, side: Side) -> dict[str, int | None]:
    every = range(len(h.names))
    ankle = _first(h.topmost(h.of(every, {Part.ANKLE}, side)),
                   h.topmost(h.of(every, {Part.FOOT_WEAK}, side)))
    if ankle is None:
        ankle = h.parent_of(h.topmost(h.of(every, {Part.TOE}, side)))
    if ankle is None:
        return {}
    above = h.ancestors(ankle)
    knee = _first(h.topmost(h.of(above, {Part.SHIN}, side)), h.parent_of(ankle))
    if knee is None:
        return {"ankle": ankle}
    above = h.ancestors(knee)
    hip = _first(h.topmost(h.of(above, {Part.THIGH}, side)),
                 h.lowest(h.of(above, {Part.HIP_WEAK}, side)), h.parent_of(knee))
    below = [j for j in h.descendants(ankle) if h.distance(j, ankle) > 0]
    toe = _first(_best_digit(h, h.of(below, {Part.TOE}, side)),
                 _best_digit(h, h.of(below, {Part.FOOT_WEAK, Part.TOE_WEAK}, side)))
    return {"hip": hip, "knee": knee, "ankle": ankle, "toe": toe}


def _best_digit(h: _Hierarchy, joints: list[int]) -> int | None:
    """Topmost joint, preferring the middle digit where digits are numbered (toe3 of 1..5)."""
    if not joints:
        return None
    digits = {h.labels[j].numbers[0] for j in joints if h.labels[j].numbers}
    middle = (min(digits) + 2) if len(digits) >= 3 else None
    return min(joints, key=lambda j: (
        middle is not None and (not h.labels[j].numbers or h.labels[j].numbers[0] != middle),
        h.depth[j], j))


def _arm(h: _Hierarchy, side: Side) -> dict[str, int | None]:
    every = range(len(h.names))
    wrist = _first(h.topmost(h.of(every, {Part.WRIST}, side)),
                   h.topmost(h.of(every, {Part.HAND_WEAK}, side)))
    if wrist is None:
        return {}
    above = h.ancestors(wrist)
    elbow = _first(h.topmost(h.of(above, {Part.FOREARM}, side)), h.parent_of(wrist))
    if elbow is None:
        return {"wrist": wrist}
    above = h.ancestors(elbow)
    upper = h.of(above, {Part.UPPER_ARM}, side)
    if upper:
        shoulder = h.topmost(upper)
    else:
        shoulder = _first(h.lowest(h.of(above, {Part.SHOULDER_WEAK}, side)),
                          h.parent_of(elbow))
    clavicle = None
    if shoulder is not None:
        above = h.ancestors(shoulder)
        clavicle = _first(h.topmost(h.of(above, {Part.CLAVICLE}, side)),
                          h.topmost(h.of(above, {Part.SHOULDER_WEAK}, side)))
    return {"clavicle": clavicle, "shoulder": shoulder, "elbow": elbow, "wrist": wrist,
            "hand": _hand_end(h, wrist, side)}


def _hand_end(h: _Hierarchy, wrist: int, side: Side) -> int | None:
    """A joint marking the far end of the hand: a hand-end joint, else the middle knuckle."""
    below = [j for j in h.descendants(wrist) if h.distance(j, wrist) > 0
             and h.labels[j].finger != "thumb"]
    end = h.topmost(h.of(below, {Part.HAND_END, Part.HAND_WEAK}, side))
    if end is not None:
        return end
    fingers = h.of(below, {Part.FINGER}, side)
    knuckles = [j for j in fingers if not {"in", "metacarpal", "carpal"} & set(h.labels[j].words)]
    middle = [j for j in knuckles if h.labels[j].finger == "middle"]
    if middle:
        return h.topmost(middle)
    numbered = [j for j in knuckles if h.labels[j].finger is None and h.labels[j].numbers]
    if numbered:
        return _best_digit(h, numbered)
    return h.topmost(knuckles)


def _lowest_common_ancestor(h: _Hierarchy, a: int, b: int) -> int | None:
    chain_a = [a] + h.ancestors(a)
    chain_b = set([b] + h.ancestors(b))
    return next((j for j in chain_a if j in chain_b), None)


def _path(h: _Hierarchy, a: int, b: int) -> list[int]:
    """Joints on the tree path from ``a`` to ``b``, both excluded."""
    top = _lowest_common_ancestor(h, a, b)
    if top is None:
        return []
    up = [j for j in h.ancestors(a) if h.depth[j] >= h.depth[top]]
    down = [j for j in h.ancestors(b) if h.depth[j] > h.depth[top]]
    return [j for j in up + down[::-1] if j not in (a, b)]


def _spine(h: _Hierarchy, pelvis: int, neck: int) -> dict[str, int | None]:
    """Place the canonical spine and chest on the source chain at the nearest fractions."""
    chain = [j for j in _path(h, pelvis, neck) if h.labels[j].part is not Part.HELPER]
    spines = [j for j in chain if h.labels[j].part is Part.SPINE]
    chain = spines or chain
    if h.rest is not None:
        axis = h.rest[neck] - h.rest[pelvis]
        length = float(np.linalg.norm(axis))
        if length > 0:
            fractions = {j: float((h.rest[j] - h.rest[pelvis]) @ axis) / length**2 for j in chain}
        else:
            fractions = {j: (i + 1) / (len(chain) + 1) for i, j in enumerate(chain)}
        chain = [j for j in chain if _COINCIDENT < fractions[j] < 1 - _COINCIDENT]
    else:
        fractions = {j: (i + 1) / (len(chain) + 1) for i, j in enumerate(chain)}
    if not chain:
        return {"spine": None, "chest": None}
    if len(chain) == 1:
        j = chain[0]
        near_spine = abs(fractions[j] - _SPINE_FRACTION) < abs(fractions[j] - _CHEST_FRACTION)
        return {"spine": j, "chest": None} if near_spine else {"spine": None, "chest": j}
    pairs = [(a, b) for a in chain for b in chain if fractions[a] < fractions[b]]
    spine, chest = min(pairs, key=lambda ab: abs(fractions[ab[0]] - _SPINE_FRACTION)
                       + abs(fractions[ab[1]] - _CHEST_FRACTION))
    return {"spine": spine, "chest": chest}


def _rest_positions(parents: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    rest = np.zeros_like(offsets)
    for j, p in enumerate(parents):
        rest[j] = offsets[j] if p < 0 else rest[p] + offsets[j]
    return rest


def _neck_and_head_by_structure(h: _Hierarchy, found: dict[str, int | None]
                                ) -> tuple[int | None, int | None]:
    """Neck and head of a rig that does not name them.

    (Rigify's ``spine.004``-``.006``): the longest chain above the joint the two arms branch from,
    not leading into an arm.
    """
    tops = [found.get(f"{s}_clavicle", found.get(f"{s}_shoulder")) for s in ("left", "right")]
    if tops[0] is None or tops[1] is None:
        return None, None
    branch = _lowest_common_ancestor(h, tops[0], tops[1])
    if branch is None:
        return None, None
    arms = set(tops) | {a for t in tops for a in h.ancestors(t)}
    chain: list[int] = []
    joint = branch
    while True:
        kids = [k for k in range(joint + 1, len(h.names)) if h.parents[k] == joint
                and k not in arms and h.labels[k].part in (Part.SPINE, Part.NECK)]
        if not kids:
            break
        joint = max(kids, key=lambda k: len(h.descendants(k)))
        chain.append(joint)
    if len(chain) < 2:
        return None, None
    return chain[0], chain[-1]


def _automatic(h: _Hierarchy) -> dict[str, int]:
    found: dict[str, int | None] = {}
    for side, prefix in ((Side.LEFT, "left_"), (Side.RIGHT, "right_")):
        for role, j in _leg(h, side).items():
            found[prefix + role] = j
        for role, j in _arm(h, side).items():
            found[prefix + role] = j
    every = range(len(h.names))
    head = h.topmost(h.of(every, {Part.HEAD}, Side.CENTRE))
    if head is not None:
        neck = _first(h.topmost(h.of(h.ancestors(head), {Part.NECK}, None)), h.parent_of(head))
        found["head_top"] = h.topmost(h.of(h.descendants(head), {Part.HEAD_TOP}, None))
    else:
        neck = h.topmost(h.of(every, {Part.NECK}, Side.CENTRE))
    if head is None and neck is None:
        neck, head = _neck_and_head_by_structure(h, found)
    found["head"] = head
    found["neck"] = neck
    hips = found.get("left_hip"), found.get("right_hip")
    pelvis = None
    if hips[0] is not None and hips[1] is not None:
        pelvis = _lowest_common_ancestor(h, hips[0], hips[1])
    if pelvis is not None:
        labelled = [j for j in [pelvis] + h.ancestors(pelvis) if h.labels[j].part is Part.PELVIS]
        pelvis = labelled[0] if labelled else pelvis
    else:
        pelvis = h.topmost(h.of(every, {Part.PELVIS}, None))
        pelvis = 0 if pelvis is None else pelvis
    found["pelvis"] = pelvis
    if neck is not None and neck != pelvis:
        found.update(_spine(h, pelvis, neck))
    return {k: v for k, v in found.items() if v is not None}


def map_joint_names(
    names: Sequence[str],
    parents: np.ndarray,
    user_mapping: Mapping[str, str | None] | None = None,
    *,
    offsets: np.ndarray | None = None,
) -> JointMapping:
    """Find which source joint plays each canonical joint, with no per-rig tables.

    Parameters
    ----------
    names : sequence of str
        Source joint names, ``J`` of them, parents before children.
    parents : (J,) int
        Parent index of each source joint, ``-1`` for the root.
    user_mapping : mapping of str to str or None, optional
        Canonical name -> source name entries that override the automatic match; ``None``
        marks a canonical joint as absent. A :class:`~sheetanim.io.joint_mapping.
        JointMappingFile` has its file and line named in errors.
    offsets : (J, 3) float64, optional
        Rest offsets from each parent. When given, the spine and chest are placed by height
        along the source spine and end joints at the wrist or ankle itself are skipped;
        otherwise the spine is split by joint count.

    Returns
    -------
    JointMapping
    """
    names = tuple(str(n) for n in names)
    parents = np.asarray(parents)
    n = len(names)
    if n == 0 or len(set(names)) != n:
        raise InputError("expected at least one joint and unique joint names", argument="names")
    if parents.shape != (n,) or not np.issubdtype(parents.dtype, np.integer) \
            or np.any(parents < -1) or np.any(parents >= np.arange(n)):
        raise InputError(f"expected ({n},) integer parents, -1 for a root and each parent "
                         "before its child", argument="parents")
    rest = None
    if offsets is not None:
        offsets = np.asarray(offsets, dtype=np.float64)
        if offsets.shape != (n, 3) or not np.all(np.isfinite(offsets)):
            raise InputError(f"expected finite ({n}, 3) offsets, got {offsets.shape}",
                             argument="offsets")
        rest = _rest_positions(parents, offsets)
    h = _Hierarchy(names, parents.astype(np.int64), rest)
    found = {k: names[j] for k, j in _automatic(h).items()}
    if user_mapping is not None:
        _apply_user_mapping(found, user_mapping, names)
    mapping = {k: found[k] for k in CANONICAL_JOINTS if k in found}
    used = set(mapping.values())
    return JointMapping(
        mapping=mapping,
        unmapped=tuple(name for name in names if name not in used),
        missing=tuple(k for k in CANONICAL_JOINTS if k not in mapping),
    )


def _apply_user_mapping(found: dict[str, str], user_mapping: Mapping[str, str | None],
                        names: tuple[str, ...]) -> None:
    path = getattr(user_mapping, "path", None)
    lines = getattr(user_mapping, "lines", {})
    known = set(names)
    for canonical, source in user_mapping.items():
        where = {"argument": "user_mapping", "path": path, "line": lines.get(canonical)}
        if canonical not in CANONICAL_JOINTS:
            raise InputError(f"entry {canonical!r}: not a canonical joint; expected one of "
                             f"{', '.join(CANONICAL_JOINTS)}", **where)
        if source is None:
            found.pop(canonical, None)
            continue
        if source not in known:
            raise InputError(f"entry {canonical}: {source!r} is not a joint of the source "
                             "skeleton", **where)
        for other in [k for k, v in found.items() if v == source and k != canonical]:
            del found[other]  # one source joint plays one canonical joint
        found[canonical] = source
