"""A frame's boundary curves as one outline, for nearest-point queries and coverage.

Part of the temporal smoothing of SheetAnim section 6.1
(:mod:`sheetanim.strokes._temporal_smoothing`):
carried strokes are re-fitted to the current frame's outline by the push of equation (8),
which needs each sample's nearest point of its own bone's curves (:meth:`FrameOutline.project`),
arc lengths between such points (:meth:`FrameOutline.pair_arcs`), the stretches of the outline
the strokes draw (:meth:`FrameOutline.covered`) and the stretches they leave undrawn
(:meth:`FrameOutline.uncovered_pieces`). How the smoothing uses these is in
:mod:`sheetanim.strokes._carrying`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from sheetanim.render import BoneCurve

_BONE_KEY = 1e6  # tree coordinate per bone, beyond any distance in a frame: see FrameOutline


class FrameOutline:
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
        """Each point's nearest point of the outline, its distance and position.

        For points (m, 2): the nearest point of the outline (of each point's own bone's curves when
        ``bones`` (m,) is given) (m, 2), its distance (m,) and where it lies (m,) float: index of
        the segment's first vertex plus the fraction along. Points further than ``within`` may be
        reported at distance inf (the search stops earlier).
        """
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
        """Which positions lie at the first or last vertex of an open curve.

        (m,) bool: positions (from :meth:`project`) at the first or last vertex of an open curve.
        """
        c = self.curve_of[np.minimum(at.astype(np.int64), len(self.points) - 1)]
        return ~self.closed[c] & ((at == self.starts[c]) | (at == self.starts[c] + self.sizes[c]
                                                             - 1))

    def _arc_at(self, at: np.ndarray) -> np.ndarray:
        """Arc length from the first curve's start to global positions ``at``."""
        i = np.minimum(at.astype(np.int64), len(self.points) - 1)
        return self.cumulative[i] + (at - i) * self.segment[i]

    def pair_arcs(self, a0: np.ndarray, a1: np.ndarray) -> tuple[np.ndarray, ...]:
        """Arc lengths between pairs of outline positions.

        Arc between positions ``a0[k]`` and ``a1[k]`` (the shorter way round a closed curve; inf
        when they lie on different curves), and ``(lo, hi, wrap, start, end)``: the pair in order,
        whether the arc runs round through the curve's start, and the curve's vertex range.
        """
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
        """Which segments consecutive anchors of one run cover.

        (n,) bool per segment: covered by consecutive anchors of one run (``at`` from
        :meth:`project`) whose arc between them is at most ``spans`` (one per pair), pixels.
        """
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
        """Open curves along the uncovered runs of the outline.

        Open curves of ``bones`` along runs of uncovered segments at least ``min_gap`` px long,
        reaching ``pad`` px into the covered outline on both sides (new strokes overlap old ones).
        """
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

