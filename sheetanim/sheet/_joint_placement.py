"""Place the canonical skeleton's joints on a view of the model sheet, and check placed joints.

Automatic placement works on the view's mask: it thins the mask to a one-pixel medial axis
(OpenCV's Zhang-Suen thinning), turns that into a pixel graph and finds the extremities by
geodesic distance - the head top is the topmost mask point, the feet the lowest branch ends
left and right of the body, the hands the branch ends reaching farthest from the trunk path
(head to crotch). Joints then go along those paths by the template's proportions. Joints a
user or a file already gave are kept, and the canonical joints such sources usually lack
(spine, neck, clavicles, hands, toes, head top) are derived from them and the mask. The
path-following heuristics are hand-written: no library places a humanoid skeleton on a
silhouette.

Conventions: in the front view the character's left is on the image's right. The ``head``
joint is put where people click "head", the middle of the face (as AnimatedDrawings does).
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from sheetanim.errors import InputError
from sheetanim.sheet._views import SheetView, ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS, Skeleton, canonical_skeleton

#: Joints a sheet must give (or placement must find) before a pose can be matched.
REQUIRED_SHEET_JOINTS: tuple[str, ...] = (
    "pelvis", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "head",
)
#: Left/right pairs, by the part after ``left_``/``right_``.
PAIRED_PARTS: tuple[str, ...] = ("clavicle", "shoulder", "elbow", "wrist", "hand", "hip", "knee",
                                 "ankle", "toe")
# Where joints sit along their chains, from the template's proportions (see _fractions).
_WORK_HEIGHT_PX = 640.0  # figure height the mask geometry is computed at, at most
_HEAD_ALONG_HEAD = 0.45   # head joint between the neck and the head top (face centre)
_CLAVICLE_ALONG = 0.17    # clavicle between the trunk axis and the shoulder
_HAND_ALONG_FOREARM = 0.68
# A joint may lie this far outside the mask (fraction of figure height) before a warning.
_OUTSIDE_MASK = 0.05


def left_right_swaps(joints: ViewJoints) -> list[str]:
    """Parts whose left joint lies left of its right joint in a front view.

    Parameters
    ----------
    joints : ViewJoints

    Returns
    -------
    list of str
        ``PAIRED_PARTS`` entries that look swapped (the character's left belongs on the
        image's right); empty for side views.
    """
    if joints.view != "front":
        return []
    out = []
    for part in PAIRED_PARTS:
        left, right = joints.get(f"left_{part}"), joints.get(f"right_{part}")
        if left is not None and right is not None and left[0] < right[0]:
            out.append(part)
    return out


def swap_left_right(joints: ViewJoints, parts: list[str]) -> ViewJoints:
    """The joints with the left and right joint of each of ``parts`` exchanged."""
    pos = joints.positions.copy()
    for part in parts:
        if part not in PAIRED_PARTS:
            raise InputError(f"expected parts among {PAIRED_PARTS}, got {part!r}",
                             argument="parts")
        if f"left_{part}" in joints.names and f"right_{part}" in joints.names:
            i, j = joints.names.index(f"left_{part}"), joints.names.index(f"right_{part}")
            pos[[i, j]] = pos[[j, i]]
    return ViewJoints(joints.view, joints.names, pos)


def validate_joints(joints: ViewJoints, view: SheetView) -> list[str]:
    """Check joints against the view they were placed on.

    Parameters
    ----------
    joints : ViewJoints
    view : SheetView

    Returns
    -------
    list of str
        Warnings: joints well outside the character's mask, left/right swapped (front view).

    Raises
    ------
    InputError
        Joints of another view, outside the image, unknown names or required joints missing.
    """
    where = view.source
    if joints.view != view.name:
        raise InputError(f"joints of view {joints.view!r} given for view {view.name!r}",
                         argument="joints", path=where)
    unknown = [n for n in joints.names if n not in CANONICAL_JOINTS]
    if unknown:
        raise InputError(f"unknown joint names {', '.join(unknown)}; expected "
                         f"{', '.join(CANONICAL_JOINTS)}", argument="joints", path=where)
    missing = [n for n in REQUIRED_SHEET_JOINTS if joints.get(n) is None]
    if missing:
        raise InputError(f"view {view.name!r} lacks required joints {', '.join(missing)}",
                         argument="joints", path=where)
    w, h = (int(v) for v in view.image_size)
    placed = ~np.isnan(joints.positions[:, 0])
    p = joints.positions
    outside = placed & ((p[:, 0] < 0) | (p[:, 0] > w) | (p[:, 1] < 0) | (p[:, 1] > h))
    if np.any(outside):
        names = [f"{n} ({q[0]:.1f}, {q[1]:.1f})" for n, q, o in
                 zip(joints.names, p, outside, strict=True) if o]
        raise InputError(f"joints outside the {w}x{h} image of view {view.name!r}: "
                         f"{', '.join(names)}", argument="joints", path=where)
    warnings = []
    dist = _outside_distance(view)
    far = []
    for name, q, ok in zip(joints.names, p, placed, strict=True):
        if ok:
            col = min(int(q[0]), w - 1)
            row = min(int(q[1]), h - 1)
            if dist[row, col] > _OUTSIDE_MASK * max(view.height_px, 1.0):
                far.append(name)
    if far:
        warnings.append(f"view {view.name!r}: joints well outside the character: "
                        f"{', '.join(far)}")
    swapped = left_right_swaps(joints)
    if swapped:
        warnings.append(f"view {view.name!r}: left and right look swapped for "
                        f"{', '.join(swapped)} (the character's left is on the image's right)")
    return warnings


def _outside_distance(view: SheetView) -> np.ndarray:
    """(H, W) float32: pixel distance from each source pixel to the character's mask."""
    outside = (~view.full_mask).astype(np.uint8)
    return cv2.distanceTransform(outside, cv2.DIST_L2, 5)


# ---------------------------------------------------------------------- mask geometry


class _MaskGeometry:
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


def _path(predecessors: np.ndarray, end: int) -> list[int]:
    """Node indices from the Dijkstra source to ``end``."""
    out = [end]
    while predecessors[out[-1]] >= 0:
        out.append(int(predecessors[out[-1]]))
    return out[::-1]


def _along(points: np.ndarray, fraction: float) -> np.ndarray:
    """Point at ``fraction`` of the arc length of a polyline (n, 2)."""
    if len(points) == 1:
        return points[0].copy()
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.clip(fraction, 0.0, 1.0) * arc[-1]
    return np.array([np.interp(target, arc, points[:, 0]), np.interp(target, arc, points[:, 1])])


def _arc_point(points: np.ndarray, length: float) -> np.ndarray:
    """Point at arc length ``length`` along a polyline, clamped to its ends."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    total = float(seg.sum())
    return _along(points, length / total if total > 0 else 0.0)


# ---------------------------------------------------------------------- automatic placement


def _runs(row: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of each run of True in a boolean row."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def _run_at(geo: _MaskGeometry, y: float, x: float) -> tuple[float, float] | None:
    """The mask run of row ``y`` nearest to ``x``, as (start, stop) box pixels."""
    row = geo.mask[int(np.clip(y, 0, geo.mask.shape[0] - 1))]
    runs = _runs(row)
    if not runs:
        return None
    a, b = min(runs, key=lambda r: 0 if r[0] <= x < r[1] else min(abs(r[0] - x), abs(r[1] - x)))
    return float(a), float(b)


def _auto_major(geo: _MaskGeometry, view_name: str) -> dict[str, np.ndarray]:
    """Major joints (box pixels) found from the mask and its medial-axis paths."""
    out: dict[str, np.ndarray] = {}
    top_cols = np.flatnonzero(geo.mask[geo.top])
    head_top = np.array([np.median(top_cols) + 0.5, geo.top])
    ends = np.flatnonzero(geo.degree == 1)
    centre_x = float(np.nonzero(geo.mask)[1].mean()) + 0.5
    low = ends[geo.points[ends, 1] > geo.top + 0.75 * geo.height]
    feet = {}
    for side, right_of in (("left", True), ("right", False)):
        cand = low[(geo.points[low, 0] >= centre_x) == right_of]
        if cand.size:
            feet[side] = int(cand[np.argmax(geo.points[cand, 1])])
    if view_name == "side" and low.size:
        # Legs overlap in a side view: both follow the leg end nearest the body's centre
        # (the toe tips are ends too).
        one = int(low[np.argmin(np.abs(geo.points[low, 0] - centre_x))])
        feet = {"left": one, "right": one}
    if len(feet) < 2:
        one = int(low[np.argmax(geo.points[low, 1])]) if low.size else geo.nearest_node(
            np.array([centre_x, geo.bottom]))
        feet = {"left": feet.get("left", one), "right": feet.get("right", one)}
    # The crotch: walking up the column between the feet, the first mask pixel.
    gap_x = 0.5 * (geo.points[feet["left"], 0] + geo.points[feet["right"], 0])
    column = geo.mask[:, int(gap_x)]
    below = np.flatnonzero(~column[: geo.bottom])
    crotch_y = geo.bottom - 0.48 * geo.height
    if feet["left"] != feet["right"] and below.size:
        gap_top = below[-1]
        while gap_top > 0 and not column[gap_top - 1]:
            gap_top -= 1
        if gap_top > geo.top + 0.3 * geo.height:
            crotch_y = float(gap_top)
    hip_row = crotch_y + 0.04 * geo.height
    hips = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        run = _run_at(geo, hip_row, gap_x + sign * 0.05 * geo.height)
        x = 0.5 * (run[0] + run[1]) if run and feet["left"] != feet["right"] else gap_x
        hips[side] = np.array([x, crotch_y])
    pelvis = 0.5 * (hips["left"] + hips["right"]) - [0.0, 0.01 * geo.height]
    out["pelvis"] = pelvis
    # The neck: the narrowest run on the line from the pelvis to the head top.
    t = np.linspace(0.45, 0.92, 48)
    line = pelvis + t[:, None] * (head_top - pelvis)
    widths = []
    for p in line:
        run = _run_at(geo, p[1], p[0])
        widths.append(np.inf if run is None else run[1] - run[0])
    neck = line[int(np.argmin(widths))]
    out["head"] = neck + _HEAD_ALONG_HEAD * (head_top - neck)
    chest_guess = pelvis + 0.6 * (neck - pelvis)

    for side in ("left", "right"):
        foot = feet[side]
        dist, pred = dijkstra(geo.graph, indices=foot, return_predecessors=True)
        up = _path(pred, geo.nearest_node(pelvis))[::-1]   # pelvis -> foot
        leg = geo.points[up]
        hip = hips[side]
        leg = np.vstack([hip, leg[np.linalg.norm(leg - hip, axis=1).argmin() + 1:]])
        total = np.sum(np.linalg.norm(np.diff(leg, axis=0), axis=1)) + geo.radius(leg[-1])
        out[f"{side}_hip"] = hip
        out[f"{side}_knee"] = _arc_point(leg, 0.45 * total)
        out[f"{side}_ankle"] = _arc_point(leg, 0.88 * total)

    # Hands: the branch ends reaching farthest out to each side above the crotch.
    chest_node = geo.nearest_node(chest_guess)
    dist, pred = dijkstra(geo.graph, indices=chest_node, return_predecessors=True)
    upper = [e for e in ends if geo.points[e, 1] < crotch_y + 0.1 * geo.height
             and np.isfinite(dist[e]) and np.linalg.norm(geo.points[e] - head_top) > 0.1 *
             geo.height]
    shoulders_y = []
    for side, sign in (("left", 1.0), ("right", -1.0)):
        mine = [e for e in upper if sign * (geo.points[e, 0] - chest_guess[0]) > 0.2 * geo.height]
        if mine and view_name == "front":
            hand_end = max(mine, key=lambda e: sign * geo.points[e, 0])
            arm = geo.points[_path(pred, hand_end)]
            shoulder = _arc_point(arm, 0.8 * geo.radius(arm[0]))
            rest = np.vstack([shoulder, arm[np.linalg.norm(arm - shoulder, axis=1).argmin():]])
            out[f"{side}_shoulder"] = shoulder
            out[f"{side}_elbow"] = _along(rest, 0.42)
            out[f"{side}_wrist"] = _along(rest, 0.8)
        else:
            # Arms drawn against the body: hang them down the torso's edge.
            y = chest_guess[1] + 0.5 * (neck[1] - chest_guess[1])
            run = _run_at(geo, y, chest_guess[0])
            edge = (run[1] if sign > 0 else run[0]) if run else chest_guess[0]
            x = chest_guess[0] if view_name != "front" else edge - sign * 0.25 * abs(
                edge - chest_guess[0])
            out[f"{side}_shoulder"] = np.array([x, y])
            out[f"{side}_elbow"] = np.array([x, y + 0.17 * geo.height])
            out[f"{side}_wrist"] = np.array([x, y + 0.32 * geo.height])
        shoulders_y.append(out[f"{side}_shoulder"][1])
    if view_name == "front" and out["left_shoulder"][0] < out["right_shoulder"][0]:
        # Thin arms can route both arm paths across the chest: keep the front convention.
        out["left_shoulder"], out["right_shoulder"] = out["right_shoulder"], out["left_shoulder"]
    # The chest joint sits on the trunk axis level with the shoulders (as AnimatedDrawings'
    # torso joint does), kept between the pelvis and the neck.
    t = np.clip((pelvis[1] - np.mean(shoulders_y)) / max(pelvis[1] - neck[1], 1.0), 0.3, 0.95)
    out["chest"] = pelvis + t * (neck - pelvis)
    return out


# ---------------------------------------------------------------------- derived joints


def _facing(geo: _MaskGeometry, joints: dict[str, np.ndarray]) -> float:
    """+1 when a side view faces image-right, -1 image-left (the foot blob's bias)."""
    band = geo.mask[max(geo.bottom - int(0.06 * geo.height) - 1, 0):geo.bottom]
    cols = np.nonzero(band)[1]
    ankle_x = np.mean([joints["left_ankle"][0], joints["right_ankle"][0]])
    return 1.0 if cols.size and cols.mean() + 0.5 >= ankle_x else -1.0


def _derive(geo: _MaskGeometry, j: dict[str, np.ndarray], view_name: str) -> None:
    """Fill the spine, neck, head top, clavicles, hands and toes in ``j`` (box pixels)."""
    pelvis, chest, head = j["pelvis"], j.get("chest"), j["head"]
    if chest is None:
        chest = pelvis + 0.6 * (head - pelvis) * 0.75
        j["chest"] = chest
    j.setdefault("spine", pelvis + 0.4 * (chest - pelvis))
    if "neck" not in j:
        # The neck is the narrowest spot between chest and head.
        t = np.linspace(0.3, 0.95, 40)
        samples = chest + t[:, None] * (head - chest)
        radii = [geo.radius(p) if geo.inside(p) else np.inf for p in samples]
        j["neck"] = samples[int(np.argmin(radii))] if np.isfinite(min(radii)) else (
            chest + 0.67 * (head - chest))
    neck = j["neck"]
    if "head_top" not in j:
        j["head_top"] = geo.exit_point(head, head - neck)
    axis = neck - chest
    for side in ("left", "right"):
        shoulder = j[f"{side}_shoulder"]
        if f"{side}_clavicle" not in j:
            # Foot of the shoulder on the trunk axis, then part way out to the shoulder.
            t = np.dot(shoulder - chest, axis) / max(np.dot(axis, axis), 1e-9)
            base = chest + t * axis
            j[f"{side}_clavicle"] = base + _CLAVICLE_ALONG * (shoulder - base)
        elbow, wrist = j[f"{side}_elbow"], j[f"{side}_wrist"]
        if f"{side}_hand" not in j:
            forearm = wrist - elbow
            length = float(np.linalg.norm(forearm))
            reach = float(np.linalg.norm(geo.exit_point(wrist, forearm) - wrist))
            step = min(_HAND_ALONG_FOREARM * length, 0.75 * reach) if reach > 0.1 * length \
                else 0.5 * _HAND_ALONG_FOREARM * length
            j[f"{side}_hand"] = wrist + step * forearm / max(length, 1e-9)
    left, right = j["left_clavicle"], j["right_clavicle"]
    if view_name == "front" and left[0] < right[0]:
        # Shoulders drawn near the trunk axis: the clavicles meet on it rather than cross.
        j["left_clavicle"] = j["right_clavicle"] = 0.5 * (left + right)
    facing = _facing(geo, j) if view_name == "side" else 0.0
    for side in ("left", "right"):
        if f"{side}_toe" in j:
            continue
        ankle = j[f"{side}_ankle"]
        r = max(geo.radius(ankle), 0.02 * geo.height)
        rows = slice(int(max(ankle[1], 0)), geo.bottom)
        if facing == 0.0:
            cols = slice(int(max(ankle[0] - r, 0)), int(ankle[0] + r) + 1)
            sub = geo.mask[rows, cols]
            ys, xs = np.nonzero(sub)
            if ys.size:
                k = np.argmax(ys)
                j[f"{side}_toe"] = np.array([xs[k] + cols.start + 0.5,
                                             ys[k] + rows.start + 0.5 - 0.01 * geo.height])
            else:
                j[f"{side}_toe"] = ankle + [0.0, 0.04 * geo.height]
        else:
            toe = geo.exit_point(ankle + [0.0, 0.5 * (geo.bottom - ankle[1])], [facing, 0.0])
            j[f"{side}_toe"] = toe - [facing * 0.02 * geo.height, 0.0]


def place_joints(view: SheetView, skeleton: Skeleton | None = None,
                 known: ViewJoints | None = None) -> ViewJoints:
    """The canonical joints on one view, found from its mask around any joints already known.

    Parameters
    ----------
    view : SheetView
    skeleton : Skeleton, optional
        Must have the canonical joints (default :func:`canonical_skeleton`).
    known : ViewJoints, optional
        Joints to keep (e.g. from a joints file); NaN rows are placed.

    Returns
    -------
    ViewJoints
        Every canonical joint, source-image pixels.
    """
    skeleton = canonical_skeleton() if skeleton is None else skeleton
    if not isinstance(view, SheetView):
        raise InputError(f"expected a SheetView, got {type(view).__name__}", argument="view")
    if tuple(skeleton.names) != CANONICAL_JOINTS:
        raise InputError("expected a skeleton with the canonical joints", argument="skeleton")
    if known is not None and (not isinstance(known, ViewJoints) or known.view != view.name):
        raise InputError(f"expected ViewJoints of view {view.name!r}", argument="known")
    geo = _MaskGeometry(view)
    given = {} if known is None else {n: geo.to_box(p) for n in CANONICAL_JOINTS
                                      if (p := known.get(n)) is not None}
    joints = dict(given)
    if any(n not in given for n in REQUIRED_SHEET_JOINTS):
        for name, p in _auto_major(geo, view.name).items():
            joints.setdefault(name, p)
    _derive(geo, joints, view.name)
    positions = np.array([geo.to_source(joints[n]) for n in CANONICAL_JOINTS])
    return ViewJoints(view.name, CANONICAL_JOINTS, positions)
