"""The mask geometry joint placement works on, and helpers to walk paths along it.

The view's mask at a working size, its distance transform and its medial axis as a pixel graph.

The medial axis is OpenCV's Zhang-Suen thinning (``cv2.ximgproc.thinning``); geodesic paths
along it are scipy's Dijkstra.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from sheetanim.errors import InputError
from sheetanim.sheet._views import SheetView

_WORK_HEIGHT_PX = 400.0  # figure height the mask geometry is computed at, at most


class MaskGeometry:
    """The view's mask, its distance transform and its medial-axis pixel graph (box pixels)."""

    def __init__(self, view: SheetView) -> None:
        mask = np.ascontiguousarray(view.mask, dtype=np.uint8)
        if not mask.any():
            raise InputError(f"view {view.name!r} has an empty mask", argument="view",
                             path=view.source)
        # Every rule here is relative to the figure's height, so a big sheet is worked on at
        # a reduced size: thinning and the medial-axis graph grow with the pixel count.
        self.scale = min(1.0, _WORK_HEIGHT_PX / max(view.height_px, 1.0))
        if self.scale < 1.0:
            size = (max(1, round(mask.shape[1] * self.scale)),
                    max(1, round(mask.shape[0] * self.scale)))
            mask = (cv2.resize(mask * 255, size, interpolation=cv2.INTER_AREA) >= 128).astype(
                np.uint8)
        self.mask = mask.astype(bool)
        self.offset = np.array(view.box[:2], dtype=np.float64)
        self.dt = cv2.distanceTransform(np.pad(mask, 1), cv2.DIST_L2, 5)[1:-1, 1:-1]
        rows = np.flatnonzero(self.mask.any(axis=1))
        self.top, self.bottom = int(rows[0]), int(rows[-1]) + 1
        self.height = float(self.bottom - self.top)
        thin = cv2.ximgproc.thinning(mask * 255) > 0
        ys, xs = np.nonzero(thin)
        index = -np.ones(mask.shape, np.int64)
        index[ys, xs] = np.arange(len(ys))
        rows_i, cols_i, weights = [], [], []
        for dy, dx in ((0, 1), (1, -1), (1, 0), (1, 1)):
            y2, x2 = ys + dy, xs + dx
            ok = (y2 < mask.shape[0]) & (x2 >= 0) & (x2 < mask.shape[1])
            j = np.full(len(ys), -1)
            j[ok] = index[y2[ok], x2[ok]]
            ok = j >= 0
            rows_i.append(np.flatnonzero(ok))
            cols_i.append(j[ok])
            weights.append(np.full(ok.sum(), np.hypot(dy, dx)))
        r, c, wt = (np.concatenate(a) for a in (rows_i, cols_i, weights))
        graph = coo_matrix((wt, (r, c)), shape=(len(ys), len(ys))).tocsr()
        graph = graph + graph.T
        _, labels = connected_components(graph, directed=False)
        keep = np.flatnonzero(labels == np.bincount(labels).argmax())
        self.graph = graph[keep][:, keep]
        self.points = np.column_stack([xs[keep], ys[keep]]).astype(np.float64) + 0.5
        self.degree = np.diff(self.graph.indptr)

    def to_source(self, points: np.ndarray) -> np.ndarray:
        return np.asarray(points, dtype=np.float64) / self.scale + self.offset

    def to_box(self, points: np.ndarray) -> np.ndarray:
        return (np.asarray(points, dtype=np.float64) - self.offset) * self.scale

    def inside(self, point: np.ndarray) -> bool:
        col, row = int(np.floor(point[0])), int(np.floor(point[1]))
        return (0 <= row < self.mask.shape[0] and 0 <= col < self.mask.shape[1]
                and bool(self.mask[row, col]))

    def radius(self, point: np.ndarray) -> float:
        col = int(np.clip(point[0], 0, self.mask.shape[1] - 1))
        row = int(np.clip(point[1], 0, self.mask.shape[0] - 1))
        return float(self.dt[row, col])

    def exit_point(self, start: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """Last mask point marching from ``start`` along ``direction`` (box pixels)."""
        norm = np.linalg.norm(direction)
        if norm < 1e-9:
            return start.copy()
        step = direction / norm * 0.5
        p = start.copy()
        for _ in range(int(4 * (self.mask.shape[0] + self.mask.shape[1]))):
            q = p + step
            if not self.inside(q):
                break
            p = q
        return p

    def nearest_node(self, point: np.ndarray) -> int:
        return int(np.argmin(np.sum((self.points - point) ** 2, axis=1)))


def graph_path(predecessors: np.ndarray, end: int) -> list[int]:
    """Node indices from the Dijkstra source to ``end``."""
    out = [end]
    while predecessors[out[-1]] >= 0:
        out.append(int(predecessors[out[-1]]))
    return out[::-1]


def along(points: np.ndarray, fraction: float) -> np.ndarray:
    """Point at ``fraction`` of the arc length of a polyline (n, 2)."""
    if len(points) == 1:
        return points[0].copy()
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.clip(fraction, 0.0, 1.0) * arc[-1]
    return np.array([np.interp(target, arc, points[:, 0]), np.interp(target, arc, points[:, 1])])


def arc_point(points: np.ndarray, length: float) -> np.ndarray:
    """Point at arc length ``length`` along a polyline, clamped to its ends."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    total = float(seg.sum())
    return along(points, length / total if total > 0 else 0.0)


def row_runs(row: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of each run of True in a boolean row."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def run_at(geo: MaskGeometry, y: float, x: float) -> tuple[float, float] | None:
    """The mask run of row ``y`` nearest to ``x``, as (start, stop) box pixels."""
    row = geo.mask[int(np.clip(y, 0, geo.mask.shape[0] - 1))]
    runs = row_runs(row)
    if not runs:
        return None
    a, b = min(runs, key=lambda r: 0 if r[0] <= x < r[1] else min(abs(r[0] - x), abs(r[1] - x)))
    return float(a), float(b)
