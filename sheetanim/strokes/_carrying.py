"""Carrying a bone's strokes on to the next frame (SheetAnim section 6.1).

The temporal smoothing (:mod:`sheetanim.strokes._temporal_smoothing`) decides per bone whether its
strokes are repeated at the next frame; this module carries them there, for every carried bone
of a frame in one batched pass (steps 2 to 5 of :mod:`sheetanim.strokes._temporal_smoothing`):

* **Rigid motion.** :func:`bone_rigid_motions` fits each bone's rigid 2D motion between two
  frames to its projected vertices, the paper's "appropriate rigid transformations".
* **Re-fit (equation 8).** :func:`carried_drawings` moves the strokes and their *anchors* (the
  point of the bone's outline each sample follows) by that motion and pushes each sample by
  ``w_b`` times its anchor's offset to the nearest point of the current outline
  (:class:`sheetanim.strokes._outline_projection.FrameOutline`); samples that lost their part of the
  outline are cut away, strokes cut where a chord strays from a bending outline, and a bone
  whose strokes no longer lie on the outline is left to be synthesized anew.
* **Gaps.** :func:`fill_gaps` synthesizes the stretches of a carried bone's outline that no
  stroke draws, and sends a bone that stays too little covered, or broke into too many pieces,
  back to synthesis.
* **Anchors.** :func:`anchor_synthesized` gives strokes synthesized anew the anchors the next
  frame carries them by.

The re-fit and the gap filling are not in section 6.1: see the deviations listed in
:mod:`sheetanim.strokes._temporal_smoothing`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sheetanim.errors import InputError
from sheetanim.render import BoneCurve
from sheetanim.strokes._outline_projection import FrameOutline
from sheetanim.strokes._rigid_fit import rotation_matrix
from sheetanim.strokes._stroke import Stroke

if TYPE_CHECKING:  # the smoothing's types; it imports this module
    from sheetanim.strokes._temporal_smoothing import (
        BoneStrokes,
        BoneSynthesis,
        FramePose,
        SmoothingOptions,
    )

_KEEP_STROKE_ON_CURVE = 0.5  # a moved stroke with less of its length on the curves is dropped
_MIN_GAP_PX = 6.0  # uncovered stretches shorter than this are left (coverage tolerates them)
_GAP_PAD_PX = 3.0  # new strokes reach this far into the covered outline on both sides


def bone_rigid_motions(reference: FramePose,
                       current: FramePose) -> tuple[np.ndarray, np.ndarray]:
    """Every bone's rigid 2D motion from ``reference`` to ``current`` at once.

    The closed form of :func:`sheetanim.strokes._rigid_fit.fit_rigid` per bone, from sums over each
    bone's projected vertices (``np.bincount``), so one frame costs a few passes over the
    vertices rather than one fit per bone.

    Returns
    -------
    rotations : (B, 2, 2) float64
    translations : (B, 2) float64
        ``p_current ~ rotations[b] @ p_reference + translations[b]`` for bone ``b``, with
        ``B`` the skeleton's joint count (or one more than the largest vertex bone);
        identity for a bone driving no vertex.
    """
    if reference.vertex_pixels.shape != current.vertex_pixels.shape:
        raise InputError("expected two poses of one mesh", argument="current")
    bones = reference.vertex_bones
    count = max(len(reference.local_rotations), int(bones.max(initial=-1)) + 1)
    n = np.bincount(bones, minlength=count).astype(np.float64)
    inv = 1.0 / np.maximum(n, 1.0)
    p, q = reference.vertex_pixels, current.vertex_pixels
    sums = [np.bincount(bones, w, count) for w in (
        p[:, 0], p[:, 1], q[:, 0], q[:, 1], np.einsum("nd,nd->n", p, q),
        p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])]
    pm = np.column_stack(sums[0:2]) * inv[:, None]
    qm = np.column_stack(sums[2:4]) * inv[:, None]
    # Centred sums from raw ones: sum (p - pm).(q - qm) = sum p.q - n pm.qm, and so for x.
    s_dot = sums[4] - n * np.einsum("bd,bd->b", pm, qm)
    s_cross = sums[5] - n * (pm[:, 0] * qm[:, 1] - pm[:, 1] * qm[:, 0])
    rotations = rotation_matrix(np.arctan2(s_cross, s_dot))
    translations = np.where((n > 0)[:, None], qm - np.einsum("bij,bj->bi", rotations, pm), 0.0)
    return rotations, translations


def bone_rigid_motion(reference: FramePose, current: FramePose,
                      bone: int) -> tuple[np.ndarray, np.ndarray]:
    """One bone's rigid 2D motion from ``reference`` to ``current``.

    Returns
    -------
    rotation : (2, 2) float64
    translation : (2,) float64
        ``p_current ~ rotation @ p_reference + translation``; identity for a bone driving no
        vertex.
    """
    rotations, translations = bone_rigid_motions(reference, current)
    if not 0 <= int(bone) < len(rotations):
        return np.eye(2), np.zeros(2)
    return rotations[int(bone)], translations[int(bone)]


@dataclass
class BoneDrawing:
    """One bone's strokes while the frame is being made."""

    strokes: list[Stroke]
    anchors: list[np.ndarray]
    positions: list[np.ndarray]  # where carried and gap strokes' anchors lie on the outline
    made_at: FramePose
    reused: bool
    made_count: int


def synthesized_drawing(bone_curves: Sequence[BoneCurve], pose: FramePose,
                        synthesize: BoneSynthesis) -> BoneDrawing:
    """One bone's strokes synthesized anew for ``pose``.

    (anchors come later, for all bones in one query: :func:`anchor_synthesized`).
    """
    strokes = list(synthesize(bone_curves))
    return BoneDrawing(strokes, [], [], pose, False, len(strokes))


def carried_drawings(befores: Sequence[BoneStrokes], pose: FramePose, outline: FrameOutline,
                     options: SmoothingOptions) -> dict[int, BoneDrawing]:
    """The bones' strokes carried onto this frame and re-fitted to its outline.

    The bones' strokes moved from the frame they were drawn in onto this one and re-fitted to the
    current outline, all samples at once; bones whose strokes no longer lie on it are absent.
    """
    tol, reach = options.tolerance_px, options.reach_px
    references = {id(b.last_seen): b.last_seen for b in befores}
    group_of = {key: g for g, key in enumerate(references)}
    motions = [bone_rigid_motions(reference, pose) for reference in references.values()]
    rotations = np.stack([m[0] for m in motions])
    translations = np.stack([m[1] for m in motions])
    strokes = [s for b in befores for s in b.strokes]
    sizes = np.array([len(s.points) for s in strokes])
    stroke_of = np.repeat(np.arange(len(strokes)), sizes)
    owner = np.repeat(np.repeat(np.arange(len(befores)), [len(b.strokes) for b in befores]),
                      sizes)  # index into befores, per sample
    bone = np.array([b.bone for b in befores], np.int64)[owner]
    group = np.array([group_of[id(b.last_seen)] for b in befores], np.int64)[owner]
    rotation, translation = rotations[group, bone], translations[group, bone]
    points = np.einsum("nij,nj->ni", rotation, np.concatenate([s.points for s in strokes]))
    points += translation
    anchors = np.einsum("nij,nj->ni", rotation, np.concatenate([a for b in befores
                                                                for a in b.anchors]))
    anchors += translation
    foot, dist, at = outline.project(anchors, bone, within=reach)
    # Past an end of the bone's outline (a joint seam that moved) a sample may follow the
    # outline on into the neighbouring bone's curve; else it is cut rather than heaped onto
    # the end point.
    past = outline.at_open_end(at) & (dist > tol) & np.isfinite(dist)
    valid = dist <= reach
    if past.any():
        f2, d2, a2 = outline.project(anchors[past])
        on = (d2 <= reach) & (np.linalg.norm(f2 - foot[past], axis=1) <= reach)
        foot[past] = np.where(on[:, None], f2, foot[past])
        at[past] = np.where(on, a2, at[past])
        valid[past] = on
    # Equation (8) with the moved outline as C and the current one as B: each sample is
    # pushed by w_b times its anchor's offset from the current outline.
    shift = options.push_weight * (foot - anchors)
    points += shift
    anchors += shift
    # Distance to the outline, bounded by the distance to the sample's own outline point.
    on = valid & (np.linalg.norm(points - foot, axis=1) <= tol)
    # Anchors slid apart along a bending outline: the chord between two of them strays from
    # the outline by at most half of sqrt(arc^2 - chord^2) (the ellipse with the anchors as
    # foci and the arc as the string); the stroke is cut where that passes the tolerance.
    same = stroke_of[:-1] == stroke_of[1:]
    arc = outline.pair_arcs(at[:-1], at[1:])[0]
    chord = np.linalg.norm(np.diff(anchors, axis=0), axis=1)
    bulge = 0.5 * np.sqrt(np.maximum(np.where(np.isfinite(arc), arc, 0.0) ** 2 - chord ** 2,
                                     0.0))
    cut = same & (bulge > tol)
    on[:-1] &= ~cut
    on[1:] &= ~cut
    counted = np.bincount(owner, valid, len(befores))
    fits = (counted > 0) & (np.bincount(owner, on, len(befores))
                            >= options.min_fidelity * counted)
    keep = ((np.bincount(stroke_of, valid, len(strokes)) >= _KEEP_STROKE_ON_CURVE * sizes)
            & fits[owner[np.cumsum(sizes) - 1]])
    link = same & valid[:-1] & valid[1:] & ~cut & keep[stroke_of[:-1]]
    breaks = np.flatnonzero(~link) + 1
    starts = np.concatenate([[0], breaks])
    ends = np.concatenate([breaks, [len(points)]])
    long_enough = ends - starts >= 2
    pressure = np.concatenate([s.pressure for s in strokes])
    out: dict[int, BoneDrawing] = {}
    for a, b in zip(starts[long_enough].tolist(), ends[long_enough].tolist(), strict=True):
        before = befores[owner[a]]
        drawing = out.get(before.bone)
        if drawing is None:
            drawing = out[before.bone] = BoneDrawing([], [], [], before.made_at, True,
                                                  before.made_count)
        drawing.strokes.append(strokes[stroke_of[a]].with_samples(points[a:b], pressure[a:b]))
        drawing.anchors.append(anchors[a:b])
        drawing.positions.append(at[a:b])
    return out


def _covered(drawings: Mapping[int, BoneDrawing], outline: FrameOutline,
             tolerance_px: float) -> np.ndarray:
    """Which outline segments some carried or gap stroke draws.

    (n,) bool per outline segment: drawn by some carried or gap stroke. Consecutive samples cover
    the outline between their anchors when that arc is not much longer than the stroke between them.
    """
    strokes = [s for d in drawings.values() if d.positions for s in d.strokes]
    positions = [p for d in drawings.values() for p in d.positions]
    if not strokes:
        return np.zeros(len(outline.points), bool)
    sizes = np.array([len(s.points) for s in strokes])
    run_id = np.repeat(np.arange(len(sizes)), sizes)
    points = np.concatenate([s.points for s in strokes])
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return outline.covered(np.concatenate(positions), run_id, step + 2.0 * tolerance_px)


def fill_gaps(drawings: dict[int, BoneDrawing], by_bone: Mapping[int, Sequence[BoneCurve]],
              outline: FrameOutline, pose: FramePose, synthesize: BoneSynthesis,
              options: SmoothingOptions) -> None:
    """New strokes for the stretches of reused bones' outlines no stroke draws.

    Stretches of a reused bone's outline that no stroke draws (an outline that grew at a joint seam
    or came into view) get strokes of their own; a reused bone whose outline stays too little
    covered is synthesized anew.
    """
    covered = _covered(drawings, outline, options.tolerance_px)
    reused = frozenset(bone for bone, d in drawings.items() if d.reused)
    added = [(piece.bone, stroke)
             for piece in outline.uncovered_pieces(covered, reused, _MIN_GAP_PX, _GAP_PAD_PX)
             for stroke in synthesize([piece])]
    if added:
        anchors, positions = _anchored([s for _, s in added], [b for b, _ in added], outline)
        for (bone, stroke), anchor, position in zip(added, anchors, positions, strict=True):
            drawings[bone].strokes.append(stroke)
            drawings[bone].anchors.append(anchor)
            drawings[bone].positions.append(position)
        covered = _covered(drawings, outline, options.tolerance_px)
    length = np.bincount(outline.bone_of, outline.segment)
    drawn = np.bincount(outline.bone_of, outline.segment * covered, len(length))
    for bone in reused:
        d = drawings[bone]
        if ((length[bone] > 0 and drawn[bone] < options.min_coverage * length[bone])
                or len(d.strokes) > max(options.max_pieces * d.made_count, d.made_count + 2)):
            drawings[bone] = synthesized_drawing(by_bone[bone], pose, synthesize)


def _anchored(strokes: Sequence[Stroke], bones: Sequence[int],
              outline: FrameOutline) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each stroke's samples projected onto its bone's outline.

    Per stroke (drawn for ``bones[k]``), its samples' nearest points of that bone's outline and
    where they lie on it: one query for all.
    """
    if not strokes:
        return [], []
    sizes = [len(s.points) for s in strokes]
    foot, _, at = outline.project(np.concatenate([s.points for s in strokes]),
                                  np.repeat(np.asarray(bones, np.int64), sizes))
    cut = np.cumsum(sizes)[:-1]
    return np.split(foot, cut), np.split(at, cut)


def anchor_synthesized(drawings: Mapping[int, BoneDrawing],
                       outline: FrameOutline | None) -> None:
    """Anchors for every bone synthesized anew this frame, in one query.

    The points of its outline its samples follow (their own points where the bone has no outline).
    """
    fresh = [(bone, d) for bone, d in drawings.items() if not d.reused]
    onto = [(bone, d) for bone, d in fresh if outline is not None and bone in outline.bones]
    for _, d in fresh:
        d.anchors = [s.points for s in d.strokes]
    if onto:
        anchors, _ = _anchored([s for _, d in onto for s in d.strokes],
                               [bone for bone, d in onto for _ in d.strokes], outline)
        it = iter(anchors)
        for _, d in onto:
            d.anchors = [next(it) for _ in d.strokes]
