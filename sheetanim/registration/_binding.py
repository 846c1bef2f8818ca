"""Skin binding of the registered mesh: checked per body part, rebuilt where parts moved.

Shape fitting moves vertices to reach the drawn outline and may carry them off the bone
whose weights they keep (an arm's top pulled up to a big head's outline). Such a vertex
follows the wrong bone in every new pose. Each bone's *capsule* is the union of its
segment from its joint to its child joint, with the bone's largest fitted girth as radius,
grown by a tolerance relative to that radius.

* :func:`check_binding`: per part, the share of the vertices it dominates that lie outside
  its capsule (and of those nearer another bone's), and how much of its bone (joint to
  child joint) its vertices span.
* :func:`rebind`: the template's weights are kept where a vertex still lies in its dominant
  bone's capsule; where it left it, the weights are rebuilt for the fitted shape the way the
  template's were made (nearest primitive of the implicit body on the registered skeleton
  with the fitted girths, heat-diffused over the surface,
  :func:`sheetanim.template.skin_weights.skin_weights`), blended smoothly between the two.
  Shape fitting rebinds before its last round, which then fits the drawing with the new
  weights.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from sheetanim.errors import InputError
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import END_JOINTS
from sheetanim.template import BodyShape
from sheetanim.template.implicit_body import body_primitives
from sheetanim.template.skin_weights import skin_weights

#: Distance beyond a bone's capsule, in its radii, that still counts as on the bone: a vertex
#: within two radii of the bone's axis lies on it.
CAPSULE_TOLERANCE = 1.0
#: A part is badly bound when more than this share of its vertices lies off its bone, nearer
#: another one ...
MISBOUND_LIMIT = 0.2
#: ... or, for a limb's long bone, its vertices cover less than this share of the bone.
SPAN_LIMIT = 0.7
#: Long limb bones, whose mesh must run from joint to joint (elsewhere a neighbour may cover
#: a short bone: a chibi's neck inside its head).
_SPANNING = ("shoulder", "elbow", "hip", "knee")
#: Parts dominating fewer vertices than this are judged by their span alone.
_MIN_VERTICES = 10
#: Stations along a bone for the span: the share of them with a vertex of the part near.
_SPAN_STATIONS = 10
#: Rebinding blends from the carried weights (within the first distance beyond the capsule,
#: radii) to weights rebuilt for the fitted shape (beyond the second), so weights change
#: smoothly and well before a vertex would fail the check.
REBIND_RANGE = (0.3, 0.6)

#: Readable name of each bone's part (bones are named after the joint that drives them).
_PART_NAMES = {"clavicle": "clavicle", "shoulder": "upper arm", "elbow": "forearm",
               "wrist": "hand", "hip": "thigh", "knee": "shin", "ankle": "foot"}


def part_name(bone: str) -> str:
    """``'right upper arm (right_shoulder)'`` for bone ``right_shoulder``; centre bones as is."""
    for side in ("left_", "right_"):
        if bone.startswith(side):
            return f"{side[:-1]} {_PART_NAMES.get(bone[len(side):], bone[len(side):])} ({bone})"
    return bone


@dataclass(frozen=True, eq=False)
class BindingCheck:
    """How well each body part of a rigged mesh lies along its bone.

    Parameters
    ----------
    bones : tuple of str
        The checked bones (every bone with skin), ``P`` of them.
    outside : (P,) float64
        Share of the vertices each bone dominates that lie outside its capsule.
    misbound : (P,) float64
        Share of them that lie outside it and nearer another bone's capsule (in metres from
        the capsules' surfaces): they follow a bone they do not sit on. Outside every
        capsule but nearest its own, a vertex still moves with the right bone.
    span : (P,) float64
        Share of stations along each bone (joint to child joint) with one of its vertices
        within a capsule radius: 1 when the part's mesh runs from joint to joint.
    vertex_counts : (P,) int64
        Vertices each bone dominates.
    """

    bones: tuple[str, ...]
    outside: np.ndarray
    misbound: np.ndarray
    span: np.ndarray
    vertex_counts: np.ndarray

    @property
    def _bad(self) -> np.ndarray:
        """(P,) bool: too many vertices misbound, or a limb bone's span too short."""
        spanning = np.array([b.removeprefix("left_").removeprefix("right_") in _SPANNING
                             for b in self.bones], dtype=bool)
        return (((self.misbound > MISBOUND_LIMIT) & (self.vertex_counts >= _MIN_VERTICES))
                | (spanning & (self.span < SPAN_LIMIT)))

    @property
    def bad_bones(self) -> tuple[str, ...]:
        """Bones whose part does not follow them."""
        return tuple(b for b, bad in zip(self.bones, self._bad, strict=True) if bad)

    @property
    def passed(self) -> bool:
        """True when no part is badly bound."""
        return not self.bad_bones

    @property
    def warnings(self) -> tuple[str, ...]:
        """One line per badly bound part, naming it."""
        return tuple(f"binding: the {part_name(bone)} does not follow its bone: {share:.0%} "
                     f"of its vertices lie off it nearer another bone, its mesh covers "
                     f"{span:.0%} of its length"
                     for bone, share, span, bad in zip(self.bones, self.misbound, self.span,
                                                       self._bad, strict=True) if bad)

    def banner(self, image: np.ndarray) -> np.ndarray:
        """``image`` with a strip above saying whether the binding passed, and which parts not.

        Parameters
        ----------
        image : (h, w, 3) uint8
            A registration overlay.

        Returns
        -------
        (h + s, w, 3) uint8
        """
        rows = zip(self.bones, self.misbound, self.span, self._bad, strict=True)
        lines = (["binding ok: every part follows its bone"]
                 if self.passed else [f"{part_name(b)}: {o:.0%} off its bone, spans {s:.0%}"
                                      for b, o, s, bad in rows if bad])
        scale = max(0.6, image.shape[1] / 1000)
        step = int(round(28 * scale))
        strip = np.full((step * len(lines) + step // 2, image.shape[1], 3), 255, np.uint8)
        colour = (40, 140, 40) if self.passed else (200, 30, 30)
        for i, line in enumerate(lines):
            cv2.putText(strip, line, (step // 3, step * (i + 1)), cv2.FONT_HERSHEY_SIMPLEX,
                        0.7 * scale, colour, max(1, int(round(1.5 * scale))), cv2.LINE_AA)
        return np.concatenate([strip, np.asarray(image, dtype=np.uint8)[..., :3]], axis=0)

    def to_record(self) -> dict[str, Any]:
        """JSON-serialisable: per bone its shares and span, and the bad bones."""
        return {"parts": {b: {"outside": round(float(o), 4), "misbound": round(float(m), 4),
                              "span": round(float(s), 4), "vertices": int(n)}
                          for b, o, m, s, n in zip(self.bones, self.outside, self.misbound,
                                                   self.span, self.vertex_counts, strict=True)},
                "bad": list(self.bad_bones), "passed": self.passed}


def _skinned_bones(mesh: RiggedMesh) -> np.ndarray:
    """(P,) int64: the bones that carry skin (not chain ends, with a length)."""
    sk = mesh.skeleton
    return np.array([j for j, name in enumerate(sk.names)
                     if name not in END_JOINTS and sk.bone_lengths[j] > 0], dtype=np.int64)


def bone_distances(mesh: RiggedMesh, shape: BodyShape) -> np.ndarray:
    """Distance of every vertex beyond every bone's capsule, in the capsule's local radius.

    A bone's capsule runs from its joint to its primary child joint with the bone's largest
    girth radius (front or side, at either end) and round ends.

    Parameters
    ----------
    mesh : RiggedMesh
        Rest-pose mesh on the canonical joints.
    shape : BodyShape
        Girths of the bones (the registration's fitted shape).

    Returns
    -------
    (V, J) float64
        0 on the capsule's surface, negative inside, ``inf`` for bones without skin.
    """
    if not isinstance(mesh, RiggedMesh):
        raise InputError(f"expected a RiggedMesh, got {type(mesh).__name__}", argument="mesh")
    if not isinstance(shape, BodyShape):
        raise InputError(f"expected a BodyShape, got {type(shape).__name__}", argument="shape")
    sk = mesh.skeleton
    out = np.full((len(mesh.vertices), len(sk)), np.inf)
    radii = _capsule_radii(shape)
    for j in _skinned_bones(mesh):
        start, end = sk.rest_positions[j], sk.rest_positions[sk.primary_child[j]]
        axis = end - start
        rel = mesh.vertices - start
        t = np.clip(rel @ axis / float(axis @ axis), 0.0, 1.0)
        gap = np.linalg.norm(rel - t[:, None] * axis, axis=1)
        out[:, j] = gap / max(radii[j], 1e-9) - 1.0
    return out


def check_binding(mesh: RiggedMesh, shape: BodyShape, *,
                  tolerance: float = CAPSULE_TOLERANCE) -> BindingCheck:
    """Per body part, whether the vertices it dominates lie along its bone.

    Parameters
    ----------
    mesh : RiggedMesh
        Rest-pose mesh on the canonical joints.
    shape : BodyShape
        Girths of the bones.
    tolerance : float
        Distance beyond the bone's primitives that still counts as on it, mean radii.

    Returns
    -------
    BindingCheck
    """
    distance = bone_distances(mesh, shape)
    dominant = mesh.vertex_bones
    own = distance[np.arange(len(dominant)), dominant]
    radii = _capsule_radii(shape)
    off = own > tolerance
    # Nearness in metres from the capsules' surfaces: in radii a fat part (a robed pelvis)
    # would claim a long foot's toes.
    metres = distance * np.where(radii > 0, radii, 1.0)  # chain ends: inf either way
    wrong = off & (np.argmin(metres, axis=1) != dominant)
    bones = _skinned_bones(mesh)
    sk = mesh.skeleton
    outside, misbound, span, counts = [], [], [], []
    for j in bones:
        mine = dominant == j
        counts.append(int(np.count_nonzero(mine)))
        outside.append(float(np.mean(off[mine])) if mine.any() else 1.0)
        misbound.append(float(np.mean(wrong[mine])) if mine.any() else 1.0)
        span.append(_span(mesh.vertices[mine & (own <= tolerance)],
                          sk.rest_positions[j], sk.rest_positions[sk.primary_child[j]],
                          radii[j]))
    return BindingCheck(tuple(sk.names[j] for j in bones), np.array(outside),
                        np.array(misbound), np.array(span), np.array(counts, dtype=np.int64))


def _capsule_radii(shape: BodyShape) -> np.ndarray:
    """(J,) float64: each bone's largest girth radius, metres.

    One radius per bone: fitted girths may taper to almost nothing at a joint (extrapolated
    from the stations) where the drawn part is still wide.
    """
    return np.maximum(shape.front_radii.max(axis=1), shape.side_radii.max(axis=1))


def _span(points: np.ndarray, start: np.ndarray, end: np.ndarray, radius: float) -> float:
    """Share of stations along ``start``-``end`` with a point within ``radius`` along the bone.

    Points farther than four radii from the bone's axis do not count (a part's far side does).
    """
    if len(points) == 0:
        return 0.0
    axis = end - start
    length = float(np.linalg.norm(axis))
    rel = points - start
    along = rel @ (axis / length)
    across = np.linalg.norm(rel - along[:, None] * (axis / length), axis=1)
    near = along[across <= 4.0 * radius]
    stations = (np.arange(_SPAN_STATIONS) + 0.5) / _SPAN_STATIONS * length
    reach = max(radius, 0.5 * length / _SPAN_STATIONS)
    hit = [np.any(np.abs(near - s) <= reach) for s in stations]
    return float(np.mean(hit))


def rebind(mesh: RiggedMesh, shape: BodyShape, reference: RiggedMesh | None = None
           ) -> RiggedMesh:
    """Skin weights of ``mesh`` rebuilt where vertices left their dominant bone's capsule.

    Parameters
    ----------
    mesh : RiggedMesh
        The fitted rest-pose mesh with the template's (carried) weights.
    shape : BodyShape
        The fitted girths.
    reference : RiggedMesh, optional
        The same mesh before fitting (the parametric start, same weights): a vertex counts
        as moved by how much farther beyond its capsule it lies than it did there, so what
        the template itself builds off a bone's axis (the heel below the foot's) is kept.

    Returns
    -------
    RiggedMesh
        Same faces and skeleton; ``mesh`` itself when no vertex moved off its bone.
    """
    rows = np.arange(len(mesh.vertices))
    own = bone_distances(mesh, shape)[rows, mesh.vertex_bones]
    if reference is not None:
        if reference.vertices.shape != mesh.vertices.shape:
            raise InputError(f"expected a reference of {len(mesh.vertices)} vertices",
                             argument="reference")
        built = bone_distances(reference, shape)[rows, mesh.vertex_bones]
        own = own - np.maximum(built, 0.0)
    lo, hi = REBIND_RANGE
    moved = np.clip((own - lo) / (hi - lo), 0.0, 1.0)
    if not moved.any():
        return mesh
    primitives = body_primitives(mesh.skeleton, shape)
    fresh = skin_weights(mesh.vertices, mesh.faces, primitives, len(mesh.skeleton))
    weights = (1.0 - moved)[:, None] * mesh.weights + moved[:, None] * fresh
    return RiggedMesh(mesh.vertices, mesh.faces, weights / weights.sum(axis=1, keepdims=True),
                      mesh.skeleton)
