"""Temporal smoothing of synthesized strokes (SheetAnim section 6.1).

Strokes synthesized independently per frame flicker: each frame splits its boundary curves
into other strokes. The paper tracks joint angles instead: a bone's strokes made at frame
``j`` are repeated at later frames "with appropriate rigid transformations" while the bone's
joint angle stays within a threshold (5 degrees); past it the bone's curves are synthesized
anew (section 5.2).

How this module does it, frame ``t`` to ``t + 1``, per bone:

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
from scipy.spatial import cKDTree

from sheetanim.bone_curves import BoneCurve, FrameCurves
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.rigid_fit import rotation_matrix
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


def bone_rigid_motions(reference: FramePose,
                       current: FramePose) -> tuple[np.ndarray, np.ndarray]:
    """Every bone's rigid 2D motion from ``reference`` to ``current`` at once.

    The closed form of :func:`sheetanim.rigid_fit.fit_rigid` per bone, from sums over each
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


_BONE_KEY = 1e6  # tree coordinate per bone, beyond any distance in a frame: see _Outline


class _Outline:
    """A frame's boundary curves, for nearest-point queries and coverage.

    Hand-written point-to-polyline projection: the nearest vertex from a ``cKDTree``, then the
    better of its two segments. One tree answers every query restricted to each point's own
    bone: its third coordinate is the bone times :data:`_BONE_KEY`, so the nearest vertex is
    always one of that bone's.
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
        self.segment = np.where(has, np.linalg.norm(
            self.points[np.maximum(self.next, 0)] - self.points, axis=1), 0.0)
        self.cumulative = np.concatenate([[0.0], np.cumsum(self.segment)])
        self.bone_of = np.repeat(np.array([c.bone for c in curves], np.int64), sizes)
        self.bones = frozenset(int(c.bone) for c in curves)
        self._trees: dict[bool, cKDTree] = {}

    def _tree(self, keyed: bool) -> cKDTree:
        if keyed not in self._trees:
            points = (np.column_stack([self.points, self.bone_of * _BONE_KEY]) if keyed
                      else self.points)
            self._trees[keyed] = cKDTree(points, balanced_tree=False, compact_nodes=False)
        return self._trees[keyed]

    def project(self, query: np.ndarray, bones: np.ndarray | None = None,
                within: float = np.inf) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For points (m, 2): the nearest point of the outline (of each point's own bone's
        curves when ``bones`` (m,) is given) (m, 2), its distance (m,) and where it lies (m,)
        float: index of the segment's first vertex plus the fraction along. Points further
        than ``within`` may be reported at distance inf (the search stops earlier)."""
        # A point within `within` of a segment is within `within + L/2` of one of its ends.
        bound = within + 0.5 * float(self.segment.max(initial=0.0))
        if bones is None:
            i = self._tree(False).query(query, distance_upper_bound=bound)[1]
        else:
            i = self._tree(True).query(np.column_stack([query, bones * _BONE_KEY]),
                                       distance_upper_bound=bound)[1]
        found = i < len(self.points)
        i = np.where(found, i, 0)
        # The nearest vertex's two segments, at once: (2, m).
        a = np.stack([self.prev[i], i])
        ok = a >= 0
        a = np.where(ok, a, 0)
        b = self.next[a]
        ok &= b >= 0
        b = np.where(ok, b, 0)
        p = self.points[a]
        e = self.points[b] - p
        t = np.clip(np.einsum("kmd,kmd->km", query - p, e)
                    / np.maximum(np.einsum("kmd,kmd->km", e, e), 1e-12), 0.0, 1.0)
        foot = p + t[..., None] * e
        off = query - foot
        dist2 = np.where(ok, np.einsum("kmd,kmd->km", off, off), np.inf)
        k = np.argmin(dist2, axis=0)[None]
        m = np.arange(len(query))
        dist = np.where(found, np.sqrt(np.take_along_axis(dist2, k, 0)[0]), np.inf)
        # The far end of a closed curve's last segment is its first vertex.
        at = np.where(t >= 1.0, b, a + t)
        return foot[k[0], m], dist, np.take_along_axis(at, k, 0)[0]

    def at_open_end(self, at: np.ndarray) -> np.ndarray:
        """(m,) bool: positions (from :meth:`project`) at the first or last vertex of an open
        curve."""
        c = self.curve_of[np.minimum(at.astype(np.int64), len(self.points) - 1)]
        return ~self.closed[c] & ((at == self.starts[c]) | (at == self.starts[c] + self.sizes[c]
                                                             - 1))

    def _arc_at(self, at: np.ndarray) -> np.ndarray:
        """Arc length from the first curve's start to global positions ``at``."""
        i = np.minimum(at.astype(np.int64), len(self.points) - 1)
        return self.cumulative[i] + (at - i) * self.segment[i]

    def pair_arcs(self, a0: np.ndarray, a1: np.ndarray) -> tuple[np.ndarray, ...]:
        """Arc between positions ``a0[k]`` and ``a1[k]`` (the shorter way round a closed
        curve; inf when they lie on different curves), and ``(lo, hi, wrap, start, end)``:
        the pair in order, whether the arc runs round through the curve's start, and the
        curve's vertex range."""
        c0 = self.curve_of[a0.astype(np.int64)]
        same = c0 == self.curve_of[a1.astype(np.int64)]
        lo, hi = np.minimum(a0, a1), np.maximum(a0, a1)
        start = self.starts[c0]
        end = start + self.sizes[c0]
        arc_lo, arc_hi = self._arc_at(lo), self._arc_at(hi)
        direct = arc_hi - arc_lo
        around = (arc_lo - self.cumulative[start]) + (self.cumulative[end] - arc_hi)
        wrap = self.closed[c0] & (around < direct)
        return np.where(same, np.where(wrap, around, direct), np.inf), lo, hi, wrap, start, end

    def covered(self, at: np.ndarray, run_id: np.ndarray, spans: np.ndarray) -> np.ndarray:
        """(n,) bool per segment: covered by consecutive anchors of one run (``at`` from
        :meth:`project`) whose arc between them is at most ``spans`` (one per pair), pixels."""
        n = len(self.points)
        if len(at) < 2:
            return np.zeros(n, bool)
        arc, lo, hi, wrap, start, end = self.pair_arcs(at[:-1], at[1:])
        use = (run_id[:-1] == run_id[1:]) & (arc <= spans)
        plain, wrapped = use & ~wrap, use & wrap

        def count(index: np.ndarray) -> np.ndarray:
            return np.bincount(index.astype(np.int64), minlength=n + 1)

        marks = (count(np.floor(lo[plain])) - count(np.ceil(hi[plain]))
                 + count(np.floor(hi[wrapped])) - count(end[wrapped])
                 + count(start[wrapped]) - count(np.ceil(lo[wrapped])))
        return np.cumsum(marks)[:n] > 0

    def uncovered_pieces(self, covered: np.ndarray, bones: frozenset[int], min_gap: float,
                         pad: float) -> list[BoneCurve]:
        """Open curves of ``bones`` along runs of uncovered segments at least ``min_gap`` px
        long, reaching ``pad`` px into the covered outline on both sides (new strokes overlap
        old ones)."""
        open_length = np.bincount(self.curve_of, self.segment * ~covered, len(self.curves))
        out = []
        for c in np.flatnonzero(open_length >= min_gap):
            curve = self.curves[c]
            if int(curve.bone) not in bones:
                continue
            s, n = int(self.starts[c]), int(self.sizes[c])
            segs = n if curve.closed else n - 1
            cov = covered[s:s + segs]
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


def _anchored(strokes: Sequence[Stroke], bones: Sequence[int],
              outline: _Outline) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per stroke (drawn for ``bones[k]``), its samples' nearest points of that bone's
    outline and where they lie on it: one query for all."""
    if not strokes:
        return [], []
    sizes = [len(s.points) for s in strokes]
    foot, _, at = outline.project(np.concatenate([s.points for s in strokes]),
                                  np.repeat(np.asarray(bones, np.int64), sizes))
    cut = np.cumsum(sizes)[:-1]
    return np.split(foot, cut), np.split(at, cut)


@dataclass
class _Drawing:
    """One bone's strokes while the frame is being made."""

    strokes: list[Stroke]
    anchors: list[np.ndarray]
    positions: list[np.ndarray]  # where carried and gap strokes' anchors lie on the outline
    made_at: FramePose
    reused: bool
    made_count: int


def _synthesized(bone_curves: Sequence[BoneCurve], pose: FramePose,
                 synthesize: BoneSynthesis) -> _Drawing:
    strokes = list(synthesize(bone_curves))
    return _Drawing(strokes, [], [], pose, False, len(strokes))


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
    outline = _Outline(usable) if usable else None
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
    carried = _carried(candidates, pose, outline, options) if candidates else {}
    drawings = {bone: carried.get(bone) or _synthesized(c, pose, synthesize)
                for bone, c in by_bone}
    if carried:
        _fill_gaps(drawings, dict(by_bone), outline, pose, synthesize, options)
    _anchor_synthesized(drawings, outline)
    drawn = {bone: tuple(d.strokes) for bone, d in drawings.items()}
    state = {bone: BoneStrokes(bone, tuple(d.strokes), tuple(d.anchors), d.made_at, pose,
                               d.made_count) for bone, d in drawings.items()}
    reused = frozenset(bone for bone, d in drawings.items() if d.reused)
    return SmoothedFrame(pose.frame, drawn, state, reused)


def _carried(befores: Sequence[BoneStrokes], pose: FramePose, outline: _Outline,
             options: SmoothingOptions) -> dict[int, _Drawing]:
    """The bones' strokes moved from the frame they were drawn in onto this one and re-fitted
    to the current outline, all samples at once; bones whose strokes no longer lie on it are
    absent."""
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
    out: dict[int, _Drawing] = {}
    for a, b in zip(starts[long_enough].tolist(), ends[long_enough].tolist(), strict=True):
        before = befores[owner[a]]
        drawing = out.get(before.bone)
        if drawing is None:
            drawing = out[before.bone] = _Drawing([], [], [], before.made_at, True,
                                                  before.made_count)
        drawing.strokes.append(_moved(strokes[stroke_of[a]], points[a:b], pressure[a:b]))
        drawing.anchors.append(anchors[a:b])
        drawing.positions.append(at[a:b])
    return out


_STROKE_CACHES = tuple(name for name, value in vars(Stroke).items()
                       if isinstance(value, cached_property))


def _moved(source: Stroke, points: np.ndarray, pressure: np.ndarray) -> Stroke:
    """``source`` with new samples, without :class:`Stroke`'s checks: the points are moved
    finite points and the pressures a slice of checked ones, and a carried frame builds some
    60 strokes, where the checks would cost about 1 ms."""
    stroke = object.__new__(Stroke)
    fields = vars(stroke)
    fields.update(vars(source))
    for name in _STROKE_CACHES:
        fields.pop(name, None)  # derived from the old samples
    for name, value in (("points", points), ("pressure", pressure)):
        value.setflags(write=False)  # views of this frame's arrays, which nothing else keeps
        fields[name] = value
    return stroke


def _covered(drawings: Mapping[int, _Drawing], outline: _Outline,
             tolerance_px: float) -> np.ndarray:
    """(n,) bool per outline segment: drawn by some carried or gap stroke. Consecutive samples
    cover the outline between their anchors when that arc is not much longer than the stroke
    between them."""
    strokes = [s for d in drawings.values() if d.positions for s in d.strokes]
    positions = [p for d in drawings.values() for p in d.positions]
    if not strokes:
        return np.zeros(len(outline.points), bool)
    sizes = np.array([len(s.points) for s in strokes])
    run_id = np.repeat(np.arange(len(sizes)), sizes)
    points = np.concatenate([s.points for s in strokes])
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return outline.covered(np.concatenate(positions), run_id, step + 2.0 * tolerance_px)


def _fill_gaps(drawings: dict[int, _Drawing], by_bone: Mapping[int, Sequence[BoneCurve]],
               outline: _Outline, pose: FramePose, synthesize: BoneSynthesis,
               options: SmoothingOptions) -> None:
    """Stretches of a reused bone's outline that no stroke draws (an outline that grew at a
    joint seam or came into view) get strokes of their own; a reused bone whose outline stays
    too little covered is synthesized anew."""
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
            drawings[bone] = _synthesized(by_bone[bone], pose, synthesize)


def _anchor_synthesized(drawings: Mapping[int, _Drawing], outline: _Outline | None) -> None:
    """Anchors for every bone synthesized anew this frame, in one query: the points of its
    outline its samples follow (their own points where the bone has no outline)."""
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
