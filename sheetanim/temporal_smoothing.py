"""Temporal smoothing of synthesized strokes (SheetAnim section 6.1).

Strokes synthesized independently per frame flicker: each frame splits its boundary curves
into other strokes. The paper tracks joint angles instead: the strokes of a bone's boundary
curves made at frame ``j`` are reused at later frames, moved by the bone's rigid 2D motion,
for as long as the bone's joint angle stays within a threshold (5 degrees) of its angle at
``j``; past it the bone's curves are synthesized anew and the new frame becomes the
reference.

Interpretations (the paper leaves them open):

* The change is measured from the frame the strokes were made for, not frame to frame
  (strokes made at ``j`` are repeated while frames ``j+1``, ``j+2``, ... stay close to ``j``).
* "Joint angle change" is the larger of (a) the rotation angle between the bone's local
  joint rotations (the paper's measure: it drives the skin's bend at the joint) and (b) the
  out-of-plane part of the bone's orientation as the camera sees it (swing away from the view
  axis). A turn of the whole body or a moving camera leaves every local angle unchanged but
  shows a different outline; an in-plane rotation is exactly what the 2D rigid motion
  reproduces, so only the swing counts.
* The bone's rigid 2D motion is the least-squares rigid fit
  (:func:`sheetanim.rigid_fit.fit_rigid`) of the projected vertices the bone drives most,
  reference frame to current frame.
* Two guards keep reused strokes on the body, which the angle alone cannot: the moved strokes
  must lie on the bone's current curves (fidelity) and cover them (coverage), both measured by
  :mod:`sheetanim.stroke_metrics`; a bone whose outline changed otherwise (an arm passing in
  front opens a new occluding contour) is synthesized anew.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from sheetanim.bone_curves import BoneCurve, FrameCurves
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.polyline_sampling import resample_polyline, resample_stroke
from sheetanim.rigid_fit import fit_rigid, rotation_matrix
from sheetanim.stroke_metrics import coverage, fidelity
from sheetanim.strokes import Stroke

DEFAULT_THRESHOLD_DEG = 5.0
"""The paper's empirical threshold on a bone's joint angle change."""

_DENSE_PX = 0.5  # sampling of curves and strokes for the guards' distances
_KEEP_STROKE_ON_CURVE = 0.5  # a moved stroke with less of its length on the curves is dropped
_MIN_GAP_PX = 6.0  # uncovered stretches shorter than this are left (coverage tolerates them)
_GAP_PAD_PX = 3.0  # new strokes reach this far into the covered outline on both sides


@dataclass(frozen=True)
class SmoothingOptions:
    """When a bone's strokes may be reused.

    Parameters
    ----------
    threshold_deg : float
        Largest joint angle change since the strokes were made, degrees.
    min_fidelity : float
        Share of the moved strokes' length that must lie on the bone's current curves.
    min_coverage : float
        Share of the bone's current curves the moved strokes must cover.
    tolerance_px : float
        Distance counted as "on the curve" by both guards, pixels.
    since : str
        ``'strokes'``: the change is measured from the frame the strokes were made for;
        ``'previous'``: from the frame before (the paper's wording), which lets strokes ride
        along a steady motion for as long as the guards accept them.
    """

    threshold_deg: float = DEFAULT_THRESHOLD_DEG
    min_fidelity: float = 0.9
    min_coverage: float = 0.9
    tolerance_px: float = 2.0
    since: str = "strokes"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.threshold_deg) and self.threshold_deg >= 0):
            raise InputError(f"expected a threshold >= 0 degrees, got {self.threshold_deg!r}",
                             argument="threshold_deg")
        for name in ("min_fidelity", "min_coverage"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"expected a share in [0, 1], got {getattr(self, name)!r}",
                                 argument=name)
        if not (np.isfinite(self.tolerance_px) and self.tolerance_px > 0):
            raise InputError(f"expected a positive tolerance, got {self.tolerance_px!r}",
                             argument="tolerance_px")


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

    The larger of the local rotation's angle change and the swing of the bone's view-space
    orientation off the image plane.
    """
    q0, q1 = reference.local_rotations, current.local_rotations
    if q0.shape != q1.shape:
        raise InputError("expected two poses of one skeleton", argument="current")
    dot = np.abs(np.sum(q0 * q1, axis=1)) / np.maximum(
        np.linalg.norm(q0, axis=1) * np.linalg.norm(q1, axis=1), 1e-12)
    local = 2.0 * np.degrees(np.arccos(np.clip(dot, -1.0, 1.0)))
    # Relative rotation in camera space; its (2, 2) entry is the cosine of the view axis' swing.
    relative = np.einsum("jab,jcb->jac", current.view_rotations, reference.view_rotations)
    swing = np.degrees(np.arccos(np.clip(relative[:, 2, 2], -1.0, 1.0)))
    return np.maximum(local, swing)


def bone_rigid_motion(reference: FramePose, current: FramePose,
                      bone: int) -> tuple[np.ndarray, np.ndarray]:
    """The bone's rigid 2D motion from ``reference`` to ``current``.

    Returns
    -------
    rotation : (2, 2) float64
    translation : (2,) float64
        ``p_current ~ rotation @ p_reference + translation``; identity for a bone driving no
        vertex.
    """
    idx = reference.bone_vertices.get(int(bone))
    if idx is None or not len(idx):
        return np.eye(2), np.zeros(2)
    fit = fit_rigid(reference.vertex_pixels[idx], current.vertex_pixels[idx])
    return rotation_matrix(fit.angle), np.asarray(fit.translation, np.float64)


@dataclass(frozen=True, eq=False)
class BoneStrokes:
    """One bone's strokes and the pose of the frame they were synthesized for.

    Parameters
    ----------
    bone : int
    strokes : tuple of Stroke
        As synthesized, in that frame's pixels.
    made_at : FramePose
    """

    bone: int
    strokes: tuple[Stroke, ...]
    made_at: FramePose
    last_seen: FramePose | None = None


@dataclass(frozen=True, eq=False)
class SmoothedFrame:
    """The strokes of one frame, per bone, and what the next frame may reuse.

    Parameters
    ----------
    frame : int
    strokes_by_bone : dict of int to tuple of Stroke
        Strokes drawn this frame, in this frame's pixels, in bone order.
    state : dict of int to BoneStrokes
        The reference strokes per bone, for the next frame.
    reused : frozenset of int
        Bones drawn with moved strokes from an earlier frame.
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
    """Strokes for one frame, reusing each bone's earlier strokes where the pose allows.

    Parameters
    ----------
    curves : FrameCurves
        The frame's boundary curves.
    pose : FramePose
        The frame's pose.
    previous : mapping of int to BoneStrokes, or None
        :attr:`SmoothedFrame.state` of the frame before (None: synthesize every bone).
    synthesize : callable
        ``synthesize(bone_curves) -> strokes`` for one bone.
    options : SmoothingOptions, optional
        None: smoothing off, every bone synthesized anew.

    Returns
    -------
    SmoothedFrame
    """
    if not isinstance(curves, FrameCurves):
        raise InputError(f"expected FrameCurves, got {type(curves).__name__}",
                         argument="curves")
    previous = {} if previous is None or options is None else previous
    change: dict[int, np.ndarray] = {}
    drawn: dict[int, tuple[Stroke, ...]] = {}
    state: dict[int, BoneStrokes] = {}
    reused = set()
    for bone, bone_curves in sorted(curves.by_bone().items()):
        before = previous.get(bone)
        moved = None
        if before is not None:
            reference = before.made_at
            if options.since == "previous" and before.last_seen is not None:
                reference = before.last_seen
            key = id(reference)
            if key not in change:
                change[key] = joint_angle_change(reference, pose)
            if change[key][bone] <= options.threshold_deg:
                moved = _moved(before, pose, bone_curves, synthesize, options)
        if moved is not None:
            drawn[bone], state[bone] = moved
            reused.add(bone)
        else:
            strokes = tuple(synthesize(bone_curves))
            drawn[bone] = strokes
            state[bone] = BoneStrokes(bone, strokes, pose, pose)
    return SmoothedFrame(pose.frame, drawn, state, frozenset(reused))


def _inverse(rotation: np.ndarray, translation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return rotation.T, -rotation.T @ translation


def _uncovered_runs(points: np.ndarray, closed: bool, covered: np.ndarray, min_run: int,
                    pad: int) -> list[np.ndarray]:
    """Point runs of one densely sampled curve that no stroke covers, padded by ``pad``
    samples into the covered parts on both sides (so new strokes overlap old ones)."""
    n = len(points)
    if covered.all():
        return []
    if closed:
        if not covered.any():
            return [np.vstack([points, points[:1]])]
        shift = int(np.argmax(covered))  # start on a covered sample: no run wraps
        points, covered = np.roll(points, -shift, axis=0), np.roll(covered, -shift)
    edges = np.diff(np.concatenate([[0], (~covered).astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [points[max(a - pad, 0):min(b + pad, n)] for a, b in zip(starts, stops, strict=True)
            if b - a >= min_run]


def _moved(before: BoneStrokes, pose: FramePose, bone_curves: Sequence[BoneCurve],
           synthesize: BoneSynthesis, options: SmoothingOptions
           ) -> tuple[tuple[Stroke, ...], BoneStrokes] | None:
    """The reference strokes moved onto this frame and repaired, or None when they no longer
    draw the bone's curves.

    Repair (beyond the paper): a moved stroke lying mostly off the current curves (its part
    of the outline is now hidden) is dropped, and stretches of the curves no moved stroke
    covers (an outline that grew at a joint seam or came into view) are synthesized on their
    own and kept with the bone's strokes. Only what changed changes.
    """
    if not before.strokes:
        return None
    rotation, translation = bone_rigid_motion(before.made_at, pose, before.bone)
    tol = options.tolerance_px
    dense = [(resample_polyline(c.points, _DENSE_PX, closed=c.closed), c) for c in bone_curves
             if len(c.points) >= (3 if c.closed else 2)]
    if not dense:
        return None
    curve_tree = cKDTree(np.vstack([d for d, _ in dense]))
    kept_ref, kept = [], []
    for stroke in before.strokes:
        moved = stroke.transformed(rotation, translation)
        samples = resample_stroke(moved, _DENSE_PX).points
        near, _ = curve_tree.query(samples, distance_upper_bound=tol + 1.0)
        if np.mean(near <= tol) >= _KEEP_STROKE_ON_CURVE:
            kept_ref.append(stroke)
            kept.append(moved)
    if not kept:
        return None
    stroke_tree = cKDTree(np.vstack([resample_stroke(s, _DENSE_PX).points for s in kept]))
    added: list[Stroke] = []
    min_run = int(np.ceil(_MIN_GAP_PX / _DENSE_PX))
    pad = int(np.ceil(_GAP_PAD_PX / _DENSE_PX))
    for points, curve in dense:
        near, _ = stroke_tree.query(points, distance_upper_bound=tol + 1.0)
        for run in _uncovered_runs(points, curve.closed, near <= tol, min_run, pad):
            if len(run) >= 2:
                added.extend(synthesize([BoneCurve(curve.bone, curve.kind, run, False)]))
    strokes = tuple(kept + added)
    if fidelity(strokes, bone_curves, tolerance_px=tol) < options.min_fidelity:
        return None
    if coverage(strokes, bone_curves, tolerance_px=tol) < options.min_coverage:
        return None
    back = _inverse(rotation, translation)
    reference = tuple(kept_ref) + tuple(s.transformed(*back) for s in added)
    return strokes, BoneStrokes(before.bone, reference, before.made_at, pose)
