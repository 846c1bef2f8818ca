"""Temporal smoothing of synthesized strokes (SheetAnim section 6.1).

Strokes synthesized independently per frame flicker: each frame splits its boundary curves
into other strokes. The paper tracks joint angles instead: a bone's strokes made at frame
``j`` are repeated at later frames "with appropriate rigid transformations" while the bone's
joint angle stays within a threshold (5 degrees); past it the bone's curves are synthesized
anew (section 5.2).

How the smoothing does it, frame ``t`` to ``t + 1``, per bone:

1. **Threshold.** The paper's test is frame to frame: "if the change in joint angle from
   frame j+1 to j+2 is less than 5 degrees, again the same strokes from frame j are
   repeated". By default (``since='previous'``) the joint angle change
   (:func:`joint_angle_change`) is measured from the frame before; ``since='strokes'``
   measures it from the frame of the bone's last synthesis instead. Past the threshold the
   bone is synthesized anew. Under the frame-to-frame test a slow steady motion never
   passes the threshold, so what bounds the strokes' drift over many frames is the re-fit
   to the current outline (3) and the guards (5), not the threshold.
2. **Carry.** Otherwise the strokes as drawn at ``t`` move by the bone's rigid 2D motion from
   ``t`` to ``t + 1`` (:func:`bone_rigid_motion`, a least-squares fit of the bone's projected
   vertices): the rigid motions chain frame to frame rather than reaching back to the
   synthesis frame, so a bending or foreshortening bone never needs one rigid motion for a
   long stretch of frames.
3. **Re-fit (equation 8).** Every stroke sample keeps an *anchor*, the point of the bone's
   outline it was drawn against. The moved anchors are the paper's ``C``, the bone's current
   outline its ``B``: each sample is pushed by ``w_b`` times its anchor's offset to the
   nearest point of the outline (``push_weight``, 1 by default: each stroke keeps its own
   offset from the outline, its wobble, and nothing accumulates). Samples that lost their
   part of the outline (further than ``reach_px``, or past an end of the bone's curves that
   does not continue into a neighbouring bone's) are cut away; a stroke with less than half
   its samples left is dropped.
4. **Repair.** Stretches of a reused bone's outline that no stroke draws (an outline that
   grew at a joint seam or came into view), at least 6 px long, are synthesized on their own,
   reaching 3 px into the drawn outline on both sides, and join the bone's strokes. Only what
   changed changes.
5. **Guards.** A reused bone whose strokes lie less than ``min_fidelity`` on the outline, or
   whose outline ends up less than ``min_coverage`` drawn, is synthesized anew.

Step 1 and the bookkeeping between frames are this module's; steps 2 to 5, carrying the
strokes on, are :mod:`sheetanim.strokes._carrying`'s (re-exported here:
:func:`bone_rigid_motions`, :func:`bone_rigid_motion`), on the nearest-point and coverage
queries of :mod:`sheetanim.strokes._outline_projection`.

Deviations from the paper and interpretations:

* The re-fit (3) and the repair (4) are not in section 6.1; they replace its rigid
  transformation's mismatch, the paper's reason for a small threshold ("larger thresholds
  resulted in strokes that did not match the frame boundary curves well"), by a fit to the
  current boundary curves.
* "Joint angle change" is the larger of the rotation angle between the local rotations of
  the joint driving the bone (the paper's measure) and the swing of the body's root off the
  image plane as the camera sees it: a moving camera or a turn of the whole body leaves every
  joint angle unchanged but shows the body from elsewhere. In-plane turns are what the 2D
  motion reproduces, so only the swing counts. A bone swinging out of the image plane because
  its parents' joints turn is covered by the re-fit, not by the threshold.
* With ``since='strokes'`` a walking leg at 30 fps passes 5 degrees about every other frame,
  and each new synthesis of a bone flickers like unsmoothed strokes; the default
  ``since='previous'`` re-synthesizes a bone only when it moves fast or its strokes no longer
  fit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render import BoneCurve, FrameCurves
from sheetanim.strokes._carrying import (
    anchor_synthesized,
    bone_rigid_motion,
    bone_rigid_motions,
    carried_drawings,
    fill_gaps,
    synthesized_drawing,
)
from sheetanim.strokes._outline_projection import FrameOutline
from sheetanim.strokes._stroke import Stroke

__all__ = [
    "DEFAULT_THRESHOLD_DEG",
    "BoneStrokes",
    "BoneSynthesis",
    "FramePose",
    "SmoothedFrame",
    "SmoothingOptions",
    "bone_rigid_motion",
    "bone_rigid_motions",
    "joint_angle_change",
    "smooth_frame",
]

DEFAULT_THRESHOLD_DEG = 5.0
"""The paper's empirical threshold on a bone's joint angle change."""


@dataclass(frozen=True)
class SmoothingOptions:
    """When a bone's strokes may be reused.

    Parameters
    ----------
    threshold_deg : float
        Largest joint angle change (see ``since``) at which strokes are reused, degrees.
    min_fidelity : float
        Share of the moved strokes' length that must lie on the bone's current curves.
    min_coverage : float
        Share of the bone's current curves the moved strokes must cover.
    tolerance_px : float
        Distance counted as "on the curve" by both guards, pixels.
    push_weight : float
        ``w_b`` of equation (8) when carried strokes are re-fitted to the current outline;
        1 keeps each stroke's own offset from the outline, less lets the offsets drift by the
        rest of the body-motion error every frame.
    reach_px : float
        A carried sample further than this from the bone's current outline has lost its
        part of the outline (hidden, or past a joint seam) and is cut away, pixels.
    since : str
        ``'previous'`` (default, the paper's test): the change is measured from the frame
        before, which lets strokes ride along a steady motion for as long as the guards
        accept them; ``'strokes'``: from the frame the strokes were made for.
    max_pieces : float
        A reused bone drawn with more strokes than this many times (and two more than) it
        was synthesized with is synthesized anew: carried strokes cut apart and gaps filled
        over many frames would otherwise break its lines into ever more pieces.
    """

    threshold_deg: float = DEFAULT_THRESHOLD_DEG
    min_fidelity: float = 0.9
    min_coverage: float = 0.9
    tolerance_px: float = 2.0
    push_weight: float = 1.0
    reach_px: float = 6.0
    since: str = "previous"
    max_pieces: float = 1.5

    def __post_init__(self) -> None:
        if not (np.isfinite(self.threshold_deg) and self.threshold_deg >= 0):
            raise InputError(f"expected a threshold >= 0 degrees, got {self.threshold_deg!r}",
                             argument="threshold_deg")
        for name in ("min_fidelity", "min_coverage"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"expected a share in [0, 1], got {getattr(self, name)!r}",
                                 argument=name)
        for name in ("tolerance_px", "reach_px", "max_pieces"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"expected a positive distance, got {value!r}", argument=name)
        if not 0.0 <= self.push_weight <= 1.0:
            raise InputError(f"expected w_b in [0, 1], got {self.push_weight!r}",
                             argument="push_weight")
        if self.since not in ("strokes", "previous"):
            raise InputError(f"expected 'strokes' or 'previous', got {self.since!r}",
                             argument="since")


@dataclass(frozen=True, eq=False)
class FramePose:
    """The skeleton of one frame as the smoothing compares it.

    Parameters
    ----------
    frame : int
    local_rotations : (J, 4) float64
        Local joint rotations, scalar-last unit quaternions.
    view_rotations : (J, 3, 3) float64
        Each joint's global rotation in the camera's frame (``R_cam^T R_world``).
    vertex_pixels : (V, 2) float64
        The posed mesh's vertices projected into the frame, pixels.
    vertex_bones : (V,) int64
        The bone driving each vertex most.
    """

    frame: int
    local_rotations: np.ndarray
    view_rotations: np.ndarray
    vertex_pixels: np.ndarray
    vertex_bones: np.ndarray

    @classmethod
    def from_frame(cls, frame: int, local_rotations: np.ndarray, global_rotations: np.ndarray,
                   vertices: np.ndarray, vertex_bones: np.ndarray,
                   camera: Camera) -> FramePose:
        """From the motion's rotations at ``frame``, the posed vertices and the camera.

        Parameters
        ----------
        local_rotations : (J, 4) float64
        global_rotations : (J, 3, 3) float64
            World rotations of the joints (:attr:`sheetanim.motion.Motion.global_rotations`).
        vertices : (V, 3) float64
        vertex_bones : (V,) int
        camera : Camera
        """
        local = np.asarray(local_rotations, np.float64)
        world = np.asarray(global_rotations, np.float64)
        if local.ndim != 2 or local.shape[1] != 4 or world.shape != (len(local), 3, 3):
            raise InputError(f"expected (J, 4) local and (J, 3, 3) global rotations, got "
                             f"{local.shape} and {world.shape}", argument="local_rotations")
        view = np.einsum("ba,jbc->jac", camera.pose[:3, :3], world)
        return cls(int(frame), local, view, camera.project(np.asarray(vertices)),
                   np.asarray(vertex_bones, np.int64))

    @cached_property
    def bone_vertices(self) -> dict[int, np.ndarray]:
        """Vertex indices per bone (bones driving no vertex are absent)."""
        order = np.argsort(self.vertex_bones, kind="stable")
        bones, starts = np.unique(self.vertex_bones[order], return_index=True)
        return {int(b): idx for b, idx in zip(bones, np.split(order, starts[1:]), strict=True)}


def joint_angle_change(reference: FramePose, current: FramePose) -> np.ndarray:
    """(J,) float64 degrees: each bone's joint angle change (see the module docstring).

    The larger of the rotation angle between the two local rotations of the joint driving the
    bone and the swing of the body's root off the image plane as the camera sees it (a
    viewpoint change, which no joint angle measures).
    """
    q0, q1 = reference.local_rotations, current.local_rotations
    if q0.shape != q1.shape:
        raise InputError("expected two poses of one skeleton", argument="current")
    dot = np.abs(np.sum(q0 * q1, axis=1)) / np.maximum(
        np.linalg.norm(q0, axis=1) * np.linalg.norm(q1, axis=1), 1e-12)
    local = 2.0 * np.degrees(np.arccos(np.clip(dot, -1.0, 1.0)))
    # Root's relative rotation in camera space; its (2, 2) entry is the cosine of the swing of
    # the view axis.
    relative = current.view_rotations[0] @ reference.view_rotations[0].T
    swing = float(np.degrees(np.arccos(np.clip(relative[2, 2], -1.0, 1.0))))
    return np.maximum(local, swing)


@dataclass(frozen=True, eq=False)
class BoneStrokes:
    """One bone's strokes as last drawn, and the pose they were synthesized for.

    Parameters
    ----------
    bone : int
    strokes : tuple of Stroke
        As drawn at ``last_seen``, in that frame's pixels.
    anchors : tuple of (n_i, 2) float64
        Per stroke, the point of the bone's outline each sample follows (same pixels).
    made_at : FramePose
        The frame of the bone's last synthesis (the threshold counts from it).
    last_seen : FramePose
        The frame the strokes were drawn in.
    made_count : int
        How many strokes the bone's last synthesis made.
    """

    bone: int
    strokes: tuple[Stroke, ...]
    anchors: tuple[np.ndarray, ...]
    made_at: FramePose
    last_seen: FramePose
    made_count: int = 0


@dataclass(frozen=True, eq=False)
class SmoothedFrame:
    """The strokes of one frame, per bone, and what the next frame may reuse.

    Parameters
    ----------
    frame : int
    strokes_by_bone : dict of int to tuple of Stroke
        Strokes drawn this frame, in this frame's pixels, in bone order.
    state : dict of int to BoneStrokes
        Per bone, the strokes the next frame carries on.
    reused : frozenset of int
        Bones drawn with strokes carried on from an earlier frame.
    """

    frame: int
    strokes_by_bone: dict[int, tuple[Stroke, ...]]
    state: dict[int, BoneStrokes] = field(repr=False)
    reused: frozenset[int] = frozenset()

    @cached_property
    def strokes(self) -> tuple[Stroke, ...]:
        """Every stroke of the frame, bone by bone."""
        return tuple(s for bone in sorted(self.strokes_by_bone)
                     for s in self.strokes_by_bone[bone])


BoneSynthesis = Callable[[Sequence[BoneCurve]], tuple[Stroke, ...]]
"""Strokes for one bone's boundary curves in the current frame's pixels."""


def smooth_frame(curves: FrameCurves, pose: FramePose, previous: Mapping[int, BoneStrokes] | None,
                 synthesize: BoneSynthesis, options: SmoothingOptions | None = None
                 ) -> SmoothedFrame:
    """Strokes for one frame, carrying each bone's strokes on where the pose allows.

    Every carried bone is moved, re-fitted and checked in one pass over all their samples
    (one nearest-point query), and every stroke synthesized anew is anchored in one more.

    Parameters
    ----------
    curves : FrameCurves
        The frame's boundary curves.
    pose : FramePose
        The frame's pose.
    previous : mapping of int to BoneStrokes, or None
        :attr:`SmoothedFrame.state` of the frame before (None: synthesize every bone).
    synthesize : callable
        ``synthesize(bone_curves) -> strokes`` for one bone (or for one piece of its outline).
    options : SmoothingOptions, optional
        None: smoothing off, every bone synthesized anew.

    Returns
    -------
    SmoothedFrame
    """
    if not isinstance(curves, FrameCurves):
        raise InputError(f"expected FrameCurves, got {type(curves).__name__}",
                         argument="curves")
    if not isinstance(pose, FramePose):
        raise InputError(f"expected a FramePose, got {type(pose).__name__}", argument="pose")
    by_bone = sorted(curves.by_bone().items())
    if options is None:
        drawn = {bone: tuple(synthesize(c)) for bone, c in by_bone}
        return SmoothedFrame(pose.frame, drawn, {}, frozenset())
    previous = {} if previous is None else previous
    usable = [c for c in curves if len(c.points) >= (3 if c.closed else 2)]
    outline = FrameOutline(usable) if usable else None
    candidates = []
    if outline is not None:
        change: dict[int, np.ndarray] = {}
        for bone, _ in by_bone:
            before = previous.get(bone)
            if before is None or not before.strokes or bone not in outline.bones:
                continue
            reference = before.last_seen if options.since == "previous" else before.made_at
            if id(reference) not in change:
                change[id(reference)] = joint_angle_change(reference, pose)
            if change[id(reference)][bone] <= options.threshold_deg:
                candidates.append(before)
    carried = carried_drawings(candidates, pose, outline, options) if candidates else {}
    drawings = {bone: carried.get(bone) or synthesized_drawing(c, pose, synthesize)
                for bone, c in by_bone}
    if carried:
        fill_gaps(drawings, dict(by_bone), outline, pose, synthesize, options)
    anchor_synthesized(drawings, outline)
    drawn = {bone: tuple(d.strokes) for bone, d in drawings.items()}
    state = {bone: BoneStrokes(bone, tuple(d.strokes), tuple(d.anchors), d.made_at, pose,
                               d.made_count) for bone, d in drawings.items()}
    reused = frozenset(bone for bone, d in drawings.items() if d.reused)
    return SmoothedFrame(pose.frame, drawn, state, reused)
