"""Readers for MakeHuman rig files: ``base.obj`` face groups, ``.mhskel`` and ``.mhw`` JSON.

They also read the MPFB2 (MakeHuman plugin for Blender) ``rig.<name>.json`` and
``weights.<name>.json`` files, which rig the same ``base.obj`` with other bone sets (CMU, Mixamo,
game-engine names). Parsing only: positions stay in the file's units (MakeHuman: decimetres,
Y up, +Z forward) and nothing is normalised here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from os import PathLike
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError


@dataclass(frozen=True, eq=False)
class ObjGroups:
    """An OBJ mesh with its faces split by ``g`` group.

    Parameters
    ----------
    vertices : (N, 3) float64
        Every ``v`` line, in file units.
    group_faces : dict of str to (T, 3) int64
        Triangles of each face group (polygons fanned into triangles), 0-based indices into
        ``vertices``. Faces before any ``g`` line belong to group ``""``.
    """

    vertices: np.ndarray
    group_faces: dict[str, np.ndarray]

    def group_vertices(self, group: str) -> np.ndarray:
        """(n,) int64: sorted indices of the vertices used by the faces of ``group``."""
        if group not in self.group_faces:
            raise InputError(f"no face group {group!r}; expected one of "
                             f"{', '.join(sorted(self.group_faces)[:20])}...", argument="group")
        return np.unique(self.group_faces[group])


@dataclass(frozen=True)
class MhBone:
    """One bone of a MakeHuman skeleton: its parent and the joints at its two ends."""

    name: str
    parent: str | None
    head_joint: str
    tail_joint: str


@dataclass(frozen=True, eq=False)
class MhSkeleton:
    """A parsed ``.mhskel`` file.

    Parameters
    ----------
    bones : tuple of MhBone
        In file order (which need not put parents first).
    joints : dict of str to (n,) int64
        Each named joint location as the ``base.obj`` vertices whose mean it is.
    """

    bones: tuple[MhBone, ...]
    joints: dict[str, np.ndarray]

    @cached_property
    def bone_names(self) -> tuple[str, ...]:
        """The bones' names, in order."""
        return tuple(b.name for b in self.bones)


@dataclass(frozen=True, eq=False)
class MhWeights:
    """Parsed skin weights (``.mhw`` or MPFB2 ``weights.*.json``), as stored (not normalised).

    Parameters
    ----------
    bone_weights : dict of str to tuple of ((n,) int64, (n,) float64)
        For each bone, the vertex indices it weights and the weights.
    """

    bone_weights: dict[str, tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class MpfbJoint:
    """Where an MPFB2 bone end lies: the mean of a ``joint-*`` cube group or of vertices."""

    cube_name: str | None
    vertex_indices: tuple[int, ...] | None


@dataclass(frozen=True)
class MpfbBone:
    """One bone of an MPFB2 rig."""

    name: str
    parent: str | None
    head: MpfbJoint
    tail: MpfbJoint


def _load_json(path: str | PathLike, what: str) -> dict:
    path = Path(path)
    if not path.is_file():
        raise InputError(f"file not found; expected {what}", path=path)
    try:
        with path.open(encoding="utf-8") as fh:
            data = json.load(fh)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        line = getattr(exc, "lineno", None)
        raise InputError(f"not valid JSON ({exc}); expected {what}", path=path, line=line) from None
    if not isinstance(data, dict):
        raise InputError(f"expected a JSON object ({what})", path=path)
    return data


def read_obj_groups(path: str | PathLike) -> ObjGroups:
    """Read the vertices and per-group triangles of a Wavefront OBJ file.

    Only ``v``, ``f`` and ``g`` lines matter; texture and normal indices are dropped.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("file not found; expected a Wavefront .obj mesh", path=path)
    vertices: list[list[float]] = []
    faces: dict[str, list[list[int]]] = {}
    current = faces.setdefault("", [])
    with path.open(encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            tag, _, rest = line.partition(" ")
            if tag == "v":
                parts = rest.split()
                try:
                    vertices.append([float(x) for x in parts[:3]])
                except ValueError:
                    parts = []
                if len(parts) < 3:
                    raise InputError("expected 'v x y z'", path=path, line=lineno)
            elif tag == "g":
                current = faces.setdefault(rest.strip(), [])
            elif tag == "f":
                try:
                    # OBJ indices are 1-based; negative ones count back from the last vertex.
                    idx = [int(tok.split("/")[0]) for tok in rest.split()]
                except ValueError:
                    idx = []
                if len(idx) < 3:
                    raise InputError("expected 'f' with at least 3 vertex indices", path=path,
                                     line=lineno)
                idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]
                if min(idx) < 0 or max(idx) >= len(vertices):
                    raise InputError("face refers to a vertex not defined before it", path=path,
                                     line=lineno)
                # Fan triangulation keeps the polygon's winding (MakeHuman quads are planar).
                current.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    if not vertices:
        raise InputError("no 'v' lines; expected a Wavefront .obj mesh", path=path)
    group_faces = {g: np.asarray(f, dtype=np.int64).reshape(-1, 3)
                   for g, f in faces.items() if f or g}
    return ObjGroups(np.asarray(vertices, dtype=np.float64), group_faces)


def read_mhskel(path: str | PathLike) -> MhSkeleton:
    """Read a MakeHuman ``.mhskel`` skeleton (JSON with ``bones`` and ``joints``)."""
    data = _load_json(path, "a MakeHuman .mhskel skeleton (JSON with 'bones' and 'joints')")
    bones_raw, joints_raw = data.get("bones"), data.get("joints")
    if not isinstance(bones_raw, dict) or not isinstance(joints_raw, dict) or not bones_raw:
        raise InputError("expected JSON objects 'bones' and 'joints'", path=path)
    joints: dict[str, np.ndarray] = {}
    for name, verts in joints_raw.items():
        if not isinstance(verts, list) or not verts or not all(isinstance(v, int) for v in verts):
            raise InputError(f"joint {name!r}: expected a non-empty list of vertex indices",
                             path=path)
        joints[name] = np.asarray(verts, dtype=np.int64)
    bones = []
    for name, spec in bones_raw.items():
        if not isinstance(spec, dict) or "head" not in spec or "tail" not in spec:
            raise InputError(f"bone {name!r}: expected 'head' and 'tail' joint names", path=path)
        for end in ("head", "tail"):
            if spec[end] not in joints:
                raise InputError(f"bone {name!r}: {end} joint {spec[end]!r} is not in 'joints'",
                                 path=path)
        parent = spec.get("parent")
        if parent is not None and parent not in bones_raw:
            raise InputError(f"bone {name!r}: parent {parent!r} is not a bone", path=path)
        bones.append(MhBone(name, parent, spec["head"], spec["tail"]))
    return MhSkeleton(tuple(bones), joints)


def read_weights(path: str | PathLike) -> MhWeights:
    """Read MakeHuman ``.mhw`` (or MPFB2 ``weights.*.json``) skin weights."""
    data = _load_json(path, "skin weights (JSON with 'weights': {bone: [[vertex, weight], ...]})")
    raw = data.get("weights")
    if not isinstance(raw, dict):
        raise InputError("expected a JSON object 'weights' mapping bone names to "
                         "[[vertex, weight], ...]", path=path)
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for bone, pairs in raw.items():
        arr = np.asarray(pairs, dtype=np.float64) if isinstance(pairs, list) else np.empty(0)
        if arr.size == 0:
            continue
        if arr.ndim != 2 or arr.shape[1] != 2 or np.any(arr[:, 0] < 0) or np.any(arr[:, 1] < 0):
            raise InputError(f"bone {bone!r}: expected [[vertex, weight], ...] with "
                             "non-negative entries", path=path)
        out[bone] = (arr[:, 0].astype(np.int64), arr[:, 1])
    if not out:
        raise InputError("'weights' holds no bone with weights", path=path)
    return MhWeights(out)


def _mpfb_joint(spec: object, bone: str, end: str, path: str | PathLike) -> MpfbJoint:
    if isinstance(spec, dict):
        if spec.get("strategy") == "CUBE" and isinstance(spec.get("cube_name"), str):
            return MpfbJoint(spec["cube_name"], None)
        verts = spec.get("vertex_indices")
        if isinstance(verts, list) and verts and all(isinstance(v, int) for v in verts):
            return MpfbJoint(None, tuple(verts))
    raise InputError(f"bone {bone!r}: {end}: expected strategy CUBE with 'cube_name' or "
                     "'vertex_indices'", path=path)


def read_mpfb_rig(path: str | PathLike) -> tuple[MpfbBone, ...]:
    """Read an MPFB2 ``rig.<name>.json`` (bare or wrapped in ``{"bones": ...}``)."""
    data = _load_json(path, "an MPFB2 rig (JSON {bone: {parent, head, tail, ...}})")
    bones_raw = data["bones"] if isinstance(data.get("bones"), dict) else data
    bones = []
    for name, spec in bones_raw.items():
        if not isinstance(spec, dict) or "head" not in spec or "tail" not in spec:
            raise InputError(f"bone {name!r}: expected 'head' and 'tail'", path=path)
        parent = spec.get("parent") or None
        if parent is not None and parent not in bones_raw:
            raise InputError(f"bone {name!r}: parent {parent!r} is not a bone", path=path)
        bones.append(MpfbBone(name, parent, _mpfb_joint(spec["head"], name, "head", path),
                              _mpfb_joint(spec["tail"], name, "tail", path)))
    if not bones:
        raise InputError("no bones", path=path)
    return tuple(bones)
