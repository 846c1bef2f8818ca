"""Temporal smoothing of synthesized strokes (SheetAnim section 6.1).

Strokes synthesized independently per frame flicker: each frame splits its boundary curves
into other strokes. The paper tracks joint angles instead: a bone's strokes made at frame
``j`` are repeated at later frames "with appropriate rigid transformations" while the bone's
joint angle stays within a threshold (5 degrees); past it the bone's curves are synthesized
anew (section 5.2).

How this module does it, frame ``t`` to ``t + 1``, per bone:

1. **Threshold.** The joint angle change (:func:`joint_angle_change`) is measured from the
   frame of the bone's last synthesis (the issue's reading, ``since='strokes'``, default) or
   from the frame before (``since='previous'``: the paper's wording, "if the change in joint
   angle from frame j+1 to j+2 is less than 5 degrees, again the same strokes from frame j
   are repeated"). Past the threshold the bone is synthesized anew.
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
  and each new synthesis of a bone flickers like unsmoothed strokes; ``since='previous'``
  re-synthesizes a bone only when it moves fast.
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
from sheetanim.rigid_fit import fit_rigid, rotation_matrix
from sheetanim.strokes import Stroke

DEFAULT_THRESHOLD_DEG = 5.0
"""The paper's empirical threshold on a bone's joint angle change."""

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
    push_weight : float
        ``w_b`` of equation (8) when carried strokes are re-fitted to the current outline;
        1 keeps each stroke's own offset from the outline, less lets the offsets drift by the
        rest of the body-motion error every frame.
    reach_px : float
        A carried sample further than this from the bone's current outline has lost its
        part of the outline (hidden, or past a joint seam) and is cut away, pixels.
    since : str
        ``'strokes'``: the change is measured from the frame the strokes were made for;
        ``'previous'``: from the frame before (the paper's wording), which lets strokes ride
        along a steady motion for as long as the guards accept them.
    """

    threshold_deg: float = DEFAULT_THRESHOLD_DEG
    min_fidelity: float = 0.9
    min_coverage: float = 0.9
    tolerance_px: float = 2.0
    push_weight: float = 1.0
    reach_px: float = 6.0
    since: str = "strokes"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.threshold_deg) and self.threshold_deg >= 0):
            raise InputError(f"expected a threshold >= 0 degrees, got {self.threshold_deg!r}",
                             argument="threshold_deg")
        for name in ("min_fidelity", "min_coverage"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"expected a share in [0, 1], got {getattr(self, name)!r}",
                                 argument=name)
        for name in ("tolerance_px", "reach_px"):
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
    """

    bone: int
    strokes: tuple[Stroke, ...]
    anchors: tuple[np.ndarray, ...]
    made_at: FramePose
    last_seen: FramePose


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


class _Outline:
    """One bone's curves in one frame, for nearest-point queries and coverage.

    Hand-written point-to-polyline projection: the nearest vertex from a ``cKDTree``, then the
    better of its two segments.
    """

    def __init__(self, curves: Sequence[BoneCurve]) -> None:
        curves = [c for c in curves if len(c.points) >= (3 if c.closed else 2)]
        self.curves = curves
        sizes = np.array([len(c.points) for c in curves], np.int64)
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.sizes = sizes
        self.closed = np.array([c.closed for c in curves], bool)
        self.points = np.vstack([c.points for c in curves])
        n = len(self.points)
        self.curve_of = np.repeat(np.arange(len(curves)), sizes)
        local = np.arange(n) - self.starts[self.curve_of]
        last = local == sizes[self.curve_of] - 1
        self.next = np.where(last, np.where(self.closed[self.curve_of], self.starts[self.curve_of],
                                            -1), np.arange(n) + 1)
        self.prev = np.full(n, -1, np.int64)
        has = self.next >= 0
        self.prev[self.next[has]] = np.flatnonzero(has)
        seg = np.where(has, np.linalg.norm(self.points[np.maximum(self.next, 0)] - self.points,
                                           axis=1), 0.0)
        self.segment = seg
        self.bone_of = np.repeat(np.array([c.bone for c in curves], np.int64), sizes)
        self._trees: dict[int | None, tuple[cKDTree, np.ndarray]] = {}

    def _tree(self, bone: int | None) -> tuple[cKDTree, np.ndarray]:
        if bone not in self._trees:
            ids = np.arange(len(self.points)) if bone is None else np.flatnonzero(
                self.bone_of == bone)
            self._trees[bone] = (cKDTree(self.points[ids]), ids)
        return self._trees[bone]

    def has(self, bone: int) -> bool:
        return bool(np.any(self.bone_of == bone))

    @property
    def length(self) -> float:
        return float(self.segment.sum())

    def project(self, query: np.ndarray, bone: int | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For points (m, 2): the nearest point of the outline (of one bone's curves when
        ``bone`` is given) (m, 2), its distance (m,) and where it lies (m,) float: index of the
        segment's first vertex plus the fraction along."""
        tree, ids = self._tree(bone)
        i = ids[tree.query(query)[1]]
        best_foot = self.points[i].copy()
        best_dist = np.linalg.norm(query - best_foot, axis=1)
        best_at = i.astype(np.float64)
        for a in (self.prev[i], i):
            ok = a >= 0
            a = np.where(ok, a, 0)
            b = self.next[a]
            ok &= b >= 0
            b = np.where(ok, b, 0)
            p, e = self.points[a], self.points[b] - self.points[a]
            t = np.clip(np.einsum("nd,nd->n", query - p, e)
                        / np.maximum(np.einsum("nd,nd->n", e, e), 1e-12), 0.0, 1.0)
            foot = p + t[:, None] * e
            dist = np.linalg.norm(query - foot, axis=1)
            better = ok & (dist < best_dist)
            best_foot[better], best_dist[better] = foot[better], dist[better]
            best_at[better] = a[better] + t[better]
        return best_foot, best_dist, best_at

    def at_open_end(self, at: np.ndarray) -> np.ndarray:
        """(m,) bool: positions (from :meth:`project`) at the first or last vertex of an open
        curve."""
        c = self.curve_of[np.minimum(at.astype(np.int64), len(self.points) - 1)]
        return ~self.closed[c] & ((at == self.starts[c]) | (at == self.starts[c] + self.sizes[c]
                                                             - 1))

    def covered(self, at: np.ndarray, run_id: np.ndarray, spans: np.ndarray) -> np.ndarray:
        """(n,) bool per segment: covered by consecutive anchors of one run (``at`` from
        :meth:`project`) whose arc between them is at most ``spans`` (one per pair), pixels."""
        n = len(self.points)
        marks = np.zeros(n + 1, np.int64)
        if len(at) >= 2:
            a0, a1 = at[:-1], at[1:]
            c0, c1 = self.curve_of[a0.astype(np.int64)], self.curve_of[a1.astype(np.int64)]
            pair = (run_id[:-1] == run_id[1:]) & (c0 == c1)
            lo, hi = np.minimum(a0, a1), np.maximum(a0, a1)
            start = self.starts[c0]
            size = self.sizes[c0]
            direct = self._arc(lo, hi)
            wrap = self.closed[c0] & (self._arc(start, lo) + self._arc(hi, start + size)
                                      < direct)
            arc = np.where(wrap, self._arc(start, lo) + self._arc(hi, start + size), direct)
            use = pair & (arc <= spans)
            plain = use & ~wrap
            np.add.at(marks, np.floor(lo[plain]).astype(np.int64), 1)
            np.add.at(marks, np.ceil(hi[plain]).astype(np.int64), -1)
            wrapped = use & wrap
            np.add.at(marks, np.floor(hi[wrapped]).astype(np.int64), 1)
            np.add.at(marks, (start + size)[wrapped], -1)
            np.add.at(marks, start[wrapped], 1)
            np.add.at(marks, np.ceil(lo[wrapped]).astype(np.int64), -1)
        return np.cumsum(marks)[:n] > 0

    def _arc(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Arc length between global positions ``lo <= hi`` on one curve."""
        cum = np.concatenate([[0.0], np.cumsum(self.segment)])
        return np.interp(hi, np.arange(len(cum)), cum) - np.interp(lo, np.arange(len(cum)),
                                                                   cum)

    def uncovered_pieces(self, covered: np.ndarray, min_gap: float,
                         pad: float) -> list[BoneCurve]:
        """Open curves along runs of uncovered segments at least ``min_gap`` px long, reaching
        ``pad`` px into the covered outline on both sides (new strokes overlap old ones)."""
        out = []
        for c, curve in enumerate(self.curves):
            s, n = int(self.starts[c]), int(self.sizes[c])
            segs = n if curve.closed else n - 1
            cov = covered[s:s + segs]
            if cov.all():
                continue
            seg = self.segment[s:s + segs]
            if curve.closed and not cov.any():
                out.append(BoneCurve(curve.bone, curve.kind, curve.points, True))
                continue
            shift = int(np.argmax(cov)) if curve.closed else 0  # start covered: no run wraps
            order = (np.arange(segs) + shift) % segs
            cov, seg = cov[order], seg[order]
            edges = np.diff(np.concatenate([[0], (~cov).astype(np.int8), [0]]))
            pts = curve.points[np.concatenate([order, [(order[-1] + 1) % n]])]
            cum = np.concatenate([[0.0], np.cumsum(seg)])
            for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1),
                            strict=True):
                if cum[b] - cum[a] < min_gap:
                    continue
                a = int(np.searchsorted(cum, cum[a] - pad, side="right")) - 1
                b = int(np.searchsorted(cum, cum[b] + pad, side="left"))
                out.append(BoneCurve(curve.bone, curve.kind, pts[max(a, 0):min(b, segs) + 1],
                                     False))
        return out


def _anchored(strokes: Sequence[Stroke], outline: _Outline,
              bone: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each stroke sample's nearest point of the bone's outline, and where it lies on it."""
    if not strokes:
        return [], []
    foot, _, at = outline.project(np.vstack([s.points for s in strokes]), bone)
    cut = np.cumsum([len(s.points) for s in strokes])[:-1]
    return np.split(foot, cut), np.split(at, cut)


@dataclass
class _Drawing:
    """One bone's strokes while the frame is being made."""

    strokes: list[Stroke]
    anchors: list[np.ndarray]
    positions: list[np.ndarray]  # where each anchor lies on the frame's outline
    made_at: FramePose
    reused: bool


def _synthesized(bone: int, bone_curves: Sequence[BoneCurve], outline: _Outline | None,
                 pose: FramePose, synthesize: BoneSynthesis) -> _Drawing:
    strokes = list(synthesize(bone_curves))
    if outline is not None and outline.has(bone):
        anchors, positions = _anchored(strokes, outline, bone)
    else:  # nothing to anchor to: no outline to cover either
        anchors, positions = [s.points for s in strokes], []
    return _Drawing(strokes, anchors, positions, pose, False)


def smooth_frame(curves: FrameCurves, pose: FramePose, previous: Mapping[int, BoneStrokes] | None,
                 synthesize: BoneSynthesis, options: SmoothingOptions | None = None
                 ) -> SmoothedFrame:
    """Strokes for one frame, carrying each bone's strokes on where the pose allows.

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
    outline = _Outline(usable) if usable else None
    change: dict[int, np.ndarray] = {}
    drawings: dict[int, _Drawing] = {}
    for bone, bone_curves in by_bone:
        before = previous.get(bone)
        drawing = None
        if (before is not None and before.strokes and outline is not None
                and outline.has(bone)):
            reference = before.last_seen if options.since == "previous" else before.made_at
            key = id(reference)
            if key not in change:
                change[key] = joint_angle_change(reference, pose)
            if change[key][bone] <= options.threshold_deg:
                drawing = _carried(before, pose, outline, options)
        drawings[bone] = drawing or _synthesized(bone, bone_curves, outline, pose, synthesize)
    if outline is not None and any(d.reused for d in drawings.values()):
        _fill_gaps(drawings, dict(by_bone), outline, pose, synthesize, options)
    drawn = {bone: tuple(d.strokes) for bone, d in drawings.items()}
    state = {bone: BoneStrokes(bone, tuple(d.strokes), tuple(d.anchors), d.made_at, pose)
             for bone, d in drawings.items()}
    reused = frozenset(bone for bone, d in drawings.items() if d.reused)
    return SmoothedFrame(pose.frame, drawn, state, reused)


def _carried(before: BoneStrokes, pose: FramePose, outline: _Outline,
             options: SmoothingOptions) -> _Drawing | None:
    """The bone's strokes moved from the frame they were drawn in onto this one and re-fitted
    to the current outline; None when they no longer lie on it."""
    bone, tol, reach = before.bone, options.tolerance_px, options.reach_px
    rotation, translation = bone_rigid_motion(before.last_seen, pose, bone)
    sizes = np.array([len(s.points) for s in before.strokes])
    points = np.vstack([s.points for s in before.strokes]) @ rotation.T + translation
    anchors = np.vstack(before.anchors) @ rotation.T + translation
    foot, dist, at = outline.project(anchors, bone)
    # Past an end of the bone's outline (a joint seam that moved) a sample may follow the
    # outline on into the neighbouring bone's curve; else it is cut rather than heaped onto
    # the end point.
    past = outline.at_open_end(at) & (dist > tol)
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
    points, anchors = points + shift, anchors + shift
    # Distance to the outline, bounded by the distance to the sample's own outline point.
    off = np.linalg.norm(points - foot, axis=1)
    if np.mean(off[valid] <= tol) < options.min_fidelity if valid.any() else True:
        return None
    kept: list[Stroke] = []
    kept_anchors: list[np.ndarray] = []
    kept_at: list[np.ndarray] = []
    cut = np.cumsum(sizes)[:-1]
    for stroke, pts, anc, pos, ok in zip(before.strokes, np.split(points, cut),
                                         np.split(anchors, cut), np.split(at, cut),
                                         np.split(valid, cut), strict=True):
        if ok.mean() < _KEEP_STROKE_ON_CURVE:
            continue  # its part of the outline is hidden or gone
        edges = np.diff(np.concatenate([[0], ok.astype(np.int8), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
            if b - a >= 2:
                kept.append(Stroke(pts[a:b], stroke.pressure[a:b], stroke.width,
                                   stroke.colour))
                kept_anchors.append(anc[a:b])
                kept_at.append(pos[a:b])
    if not kept:
        return None
    return _Drawing(kept, kept_anchors, kept_at, before.made_at, True)


def _covered(drawings: Mapping[int, _Drawing], outline: _Outline,
             tolerance_px: float) -> np.ndarray:
    """(n,) bool per outline segment: drawn by some stroke. Consecutive samples cover the
    outline between their anchors when that arc is not much longer than the stroke between
    them."""
    strokes = [s for d in drawings.values() if d.positions for s in d.strokes]
    positions = [p for d in drawings.values() for p in d.positions]
    if not strokes:
        return np.zeros(len(outline.points), bool)
    sizes = np.array([len(s.points) for s in strokes])
    run_id = np.repeat(np.arange(len(sizes)), sizes)
    points = np.vstack([s.points for s in strokes])
    at = np.concatenate(positions)
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return outline.covered(at, run_id, step + 2.0 * tolerance_px)


def _fill_gaps(drawings: dict[int, _Drawing], by_bone: Mapping[int, Sequence[BoneCurve]],
               outline: _Outline, pose: FramePose, synthesize: BoneSynthesis,
               options: SmoothingOptions) -> None:
    """Stretches of a reused bone's outline that no stroke draws (an outline that grew at a
    joint seam or came into view) get strokes of their own; a reused bone whose outline stays
    too little covered is synthesized anew."""
    covered = _covered(drawings, outline, options.tolerance_px)
    filled = set()
    for piece in outline.uncovered_pieces(covered, _MIN_GAP_PX, _GAP_PAD_PX):
        drawing = drawings[piece.bone]
        if drawing.reused:
            added = list(synthesize([piece]))
            anchors, positions = _anchored(added, outline, piece.bone)
            drawing.strokes.extend(added)
            drawing.anchors.extend(anchors)
            drawing.positions.extend(positions)
            filled.add(piece.bone)
    if filled:
        covered = _covered(drawings, outline, options.tolerance_px)
    for bone, drawing in drawings.items():
        mask = outline.bone_of == bone
        length = float(outline.segment[mask].sum())
        if (drawing.reused and length > 0
                and float(outline.segment[mask & covered].sum()) / length
                < options.min_coverage):
            drawings[bone] = _synthesized(bone, by_bone[bone], outline, pose, synthesize)
