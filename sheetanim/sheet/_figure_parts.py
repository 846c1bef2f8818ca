"""Find a figure's major joints from its silhouette's own structure, for any proportions.

No fixed fractions of a human height: the feet are the lowest medial-axis ends, the crotch the
top of the gap between the legs (legs together: where the leg column widens into the body),
the head the end in the top third whose branch runs through the widest blob (a
distance-transform maximum), the neck the first valley of the medial radius below it, the arms
the branches reaching beyond the body's radius out of the trunk path (shoulder where the
branch, walking out of the body, narrows to the arm; wrist just inside a hand blob wider than
the wrist), knees and ankles along the leg, the ankle a foot's height above its sole. Where the
drawing hides a cue a few loose priors stand in, named as constants below: legs at least 0.7
of the torso (clothes hiding the hips), a foot about 5.5% of the height tall. A side view
(facing image-left) tells its legs apart by the side of the gap they stand on and its arms by
which swings forward; a standing one shares one branch for both.

Each joint gets a confidence in [0, 1] saying how clearly its cue was found (a gap between the
legs, a clear neck, an arm branch of its own); joints placed by a fallback get less than
:data:`CONFIDENT`. Box pixels of :class:`MaskGeometry` throughout; y grows downwards.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter1d
from scipy.sparse.csgraph import dijkstra

from sheetanim.sheet._mask_geometry import MaskGeometry, along, arc_point, graph_path, run_at

#: Joints placed with less confidence than this are worth a look by the user.
CONFIDENT = 0.5
# Ends this low (share of the height from the top) may be feet.
_FOOT_ZONE = 0.7
# A branch sticking out of the trunk path by less than this share of the height is no arm.
_ARM_MIN = 0.08
# The shoulder where an arm branch, walking in from the tip, widens past this many times the
# arm's radius (the joint sits inside the body's outline: 1.3-2 on the data).
_SHOULDER_WIDENING = 1.6
# Where the knee sits between the hip and the ankle, along the leg (0.49-0.61 on the data).
_KNEE_ALONG = 0.54
# The wrist this share of the way from the shoulder to the tip where no hand blob shows.
_WRIST_ALONG = 0.85
# The ankle above the sole, share of the figure's height (0.03-0.08 on the data: the feet
# vary less with the build than the legs do).
_FOOT_HEIGHT = 0.055
# Legs (hip to sole) at least this share of the torso (neck to hip): chibi characters have
# about 0.7, adults 1.5 or more.
_LEGS_PER_TORSO = 0.7
# The hip joints above the top of the gap between the legs, in leg widths (the top of the
# thigh: a rigged body's hip sits about one width up, drawings are annotated lower).
_HIP_ABOVE_GAP = 0.4


def _ends(geo: MaskGeometry) -> np.ndarray:
    """(n,) int: the medial axis' end nodes."""
    return np.flatnonzero(geo.degree == 1)


def _feet(geo: MaskGeometry, ends: np.ndarray, view_name: str) -> dict[str, int]:
    """The lowest medial-axis end on each side of the figure's centre.

    One end for both when one side has none. The character's left is on the image's right in
    a front view and, the camera being on the character's left, the image-left leg of a side
    view (facing image-left).
    """
    centre_x = float(np.nonzero(geo.mask)[1].mean()) + 0.5
    low = ends[geo.points[ends, 1] > geo.top + _FOOT_ZONE * geo.height]
    feet = {}
    left_right_of = view_name == "front"
    for side, right_of in (("left", left_right_of), ("right", not left_right_of)):
        cand = low[(geo.points[low, 0] >= centre_x) == right_of]
        if cand.size:
            feet[side] = int(cand[np.argmax(geo.points[cand, 1])])
    if len(feet) < 2:
        one = int(low[np.argmax(geo.points[low, 1])]) if low.size else geo.nearest_node(
            np.array([centre_x, geo.bottom]))
        feet = {"left": one, "right": one}
    return feet


def _gap_crotch(geo: MaskGeometry, feet: dict[str, int]) -> np.ndarray | None:
    """Top of the background gap that opens between the two feet onto the ground, or None."""
    xl, xr = sorted(geo.points[[feet["left"], feet["right"]], 0])
    if xr - xl < 0.04 * geo.height:
        return None
    # Each column's gap top: the row below its lowest filled pixel, where the ground is open.
    tops = {}
    for col in range(int(xl), int(xr) + 1):
        column = geo.mask[: geo.bottom, col]
        filled = np.flatnonzero(column)
        if not column[-1] and filled.size:
            tops[col] = float(filled[-1] + 1)
    if not tops:
        return None
    top = min(tops.values())
    if geo.bottom - top < 0.02 * geo.height:
        return None
    # The middle of the columns the gap reaches its top in.
    cols = [c for c, t in tops.items() if t <= top + 1]
    return np.array([np.mean(cols) + 0.5, top])


def _widening_crotch(geo: MaskGeometry, foot: int) -> np.ndarray:
    """Where the leg column above the foot widens into the body (legs together).

    Walking up from the narrowest row of the lower leg: a side view, a robe.
    """
    x = geo.points[foot, 0]
    rows = np.arange(geo.bottom - 1, int(geo.top + 0.3 * geo.height), -1)
    widths, centres = [], []
    for y in rows:
        run = run_at(geo, y, x)
        if run is None:
            widths.append(np.inf)
            centres.append(x)
            continue
        widths.append(run[1] - run[0])
        centres.append(0.5 * (run[0] + run[1]))
        x = centres[-1]
    widths = np.array(widths)
    lower = (rows > geo.bottom - 0.4 * geo.height) & (rows < geo.bottom - 0.03 * geo.height)
    narrow = int(np.flatnonzero(lower)[np.argmin(widths[lower])]) if lower.any() else 0
    leg = widths[narrow]
    above = np.flatnonzero(widths[narrow:] > 2.2 * leg)
    k = narrow + (int(above[0]) if above.size else len(rows) - 1 - narrow)
    return np.array([centres[k], float(rows[k])])


def _head_end(geo: MaskGeometry, ends: np.ndarray, crotch_node: int,
              crotch_y: float) -> tuple[int, np.ndarray]:
    """The head's end and the trunk path (nodes) from the crotch up to it.

    The head's end is the one whose branch runs through the widest blob above the crotch.
    """
    dist, pred = dijkstra(geo.graph, indices=crotch_node, return_predecessors=True)
    # The head is the top blob: its end lies in the top third above the crotch (a fat body's
    # side branches run through a wider blob).
    cand = [e for e in ends if geo.points[e, 1] < geo.top + 0.3 * (crotch_y - geo.top)
            and np.isfinite(dist[e])]
    if not cand:
        top = geo.nearest_node(np.array([geo.points[crotch_node, 0], geo.top]))
        return top, np.array(graph_path(pred, top))
    best, best_path, best_score = cand[0], None, -np.inf
    for e in cand:
        path = np.array(graph_path(pred, e))
        # The outer 40% of the path from the crotch: the head blob, or a hand and forearm.
        arc = dist[path]
        outer = path[arc >= 0.6 * arc[-1]]
        score = float(geo.dt[geo.points[outer, 1].astype(int), geo.points[outer, 0].astype(int)]
                      .max())
        if score > best_score + 1e-9:
            best, best_path, best_score = e, path, score
    return best, best_path


def _neck(geo: MaskGeometry, path: np.ndarray, limit: float
          ) -> tuple[np.ndarray | None, np.ndarray, float]:
    """The neck, the head top and the neck's confidence, from the trunk path's radii.

    Walking down the medial axis from the head's end, the radius grows to the head's widest,
    falls to the neck and grows again into the body: the neck is the first such valley (at
    most 0.8 of the radius above it and the body at least 1.15 times wider below, or at most
    0.65 above and 1.1 below: a big head on a narrow body). None where
    there is no neck (a head that widens into the body). The head top lies straight above the
    widest point of the head.
    """
    nodes = path[::-1]
    nodes = nodes[geo.points[nodes, 1] < limit - 0.05 * geo.height]
    if nodes.size == 0:
        nodes = path[::-1][:1]
    pts = geo.points[nodes]
    window = max(3, int(0.02 * geo.height))
    r = uniform_filter1d(geo.dt[pts[:, 1].astype(int), pts[:, 0].astype(int)], window,
                         mode="nearest")
    peak = low = 0
    neck = None
    for i in range(len(r)):
        if (r[low] <= 0.8 * r[peak] and r[i] >= 1.15 * r[low]) or (
                r[low] <= 0.65 * r[peak] and r[i] >= 1.1 * r[low]):
            neck = low
            break
        if r[i] >= r[peak]:
            peak = low = i
        elif r[i] < r[low]:
            low = i
    col = int(np.clip(pts[peak, 0], 0, geo.mask.shape[1] - 1))
    top_rows = np.flatnonzero(geo.mask[:, col])
    head_top = np.array([pts[peak, 0], float(top_rows[0]) if top_rows.size else pts[0, 1]])
    if neck is None:
        return None, head_top, 0.3
    confidence = float(np.clip(0.5 + 2.0 * (0.8 - r[neck] / r[peak]), 0.5, 1.0))
    return pts[neck].copy(), head_top, confidence


def _leg(geo: MaskGeometry, foot: int, hip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knee and ankle along the medial path from the hip down to the sole."""
    _, pred = dijkstra(geo.graph, indices=foot, return_predecessors=True)
    leg = geo.points[graph_path(pred, geo.nearest_node(hip))[::-1]]   # hip -> foot
    below = leg[:, 1] > hip[1]
    leg = np.vstack([hip, leg[below] if below.any() else leg[-1:]])
    # The ankle where the leg path is a foot's height above the sole (at the foot's end when
    # the path ends higher, in a big shoe); the sole under the foot's end (a foot lifted off
    # the ground in a stride).
    sole = min(float(geo.bottom), leg[-1, 1] + geo.radius(leg[-1]) + 0.01 * geo.height)
    ankle_y = max(sole - _FOOT_HEIGHT * geo.height, hip[1] + 0.5 * (sole - hip[1]))
    low = np.flatnonzero(leg[:, 1] >= ankle_y)
    k = int(low[0]) if low.size else len(leg) - 1
    return along(leg[: k + 1], _KNEE_ALONG), leg[k].copy()


def _hips(geo: MaskGeometry, gap: np.ndarray | None, feet: dict[str, int],
          neck: np.ndarray, view_name: str) -> tuple[dict[str, np.ndarray], float]:
    """Hip joints and their confidence.

    Half a leg's width above the top of the gap between the legs, centred on each leg below
    it; with no gap (legs together, a robe), where the leg column widens into the body. Never
    lower than the legs allow: clothes (a tunic, a skirt, a robe) hide the top of the legs,
    which are taken to be at least :data:`_LEGS_PER_TORSO` of the torso.
    """
    cap = geo.bottom - _LEGS_PER_TORSO / (1.0 + _LEGS_PER_TORSO) * (geo.bottom - neck[1])
    xs, widths = {}, []
    if gap is not None:
        below = gap[1] + 0.03 * geo.height
        for side in ("left", "right"):
            foot_x = geo.points[feet[side], 0]
            sign = 1.0 if foot_x >= gap[0] else -1.0
            run = run_at(geo, below, 0.5 * (gap[0] + foot_x))
            width = (run[1] - run[0]) if run else 0.08 * geo.height
            widths.append(width)
            xs[side] = 0.5 * (run[0] + run[1]) if run else gap[0] + sign * 0.05 * geo.height
            if sign * (xs[side] - gap[0]) <= 0:
                xs[side] = gap[0] + sign * 0.25 * width
        # A side view's gap is a stride's, whose crotch drops below the hips.
        y = gap[1] - _HIP_ABOVE_GAP * min(np.mean(widths), 0.12 * geo.height)
        confidence = 0.85 if view_name == "front" else 0.45
    else:
        crotch = _widening_crotch(geo, feet["left"])
        y, confidence = crotch[1], 0.35
    if y > cap:
        y, confidence = cap, min(confidence, 0.45)
    for side in ("left", "right"):
        if side not in xs:
            # Legs together: both hips on the middle of the body there.
            run = run_at(geo, y, geo.points[feet[side], 0])
            xs[side] = 0.5 * (run[0] + run[1]) if run else geo.points[feet[side], 0]
    return {side: np.array([xs[side], y]) for side in ("left", "right")}, confidence


def _arm_ends(geo: MaskGeometry, ends: np.ndarray, trunk: np.ndarray, exclude: set[int],
              neck_y: float, crotch_y: float, view_name: str) -> tuple[list[int], tuple]:
    """The ends of the branches sticking out of the trunk path as arms.

    Also returns the multi-source Dijkstra result they were found with (distances,
    predecessors, trunk node reached). An arm leaves the trunk below the neck (not a hat's
    brim, a hair bun) and well above the crotch, and its tip lies above the feet and, in a
    front view, out to the side (not a second tip of the head), in a side view below the neck
    (a bun, a beard or a hat's brim sticks out there).
    """
    dist, pred, source = dijkstra(geo.graph, indices=trunk, min_only=True,
                                  return_predecessors=True)
    attach = geo.points[np.maximum(source, 0)]
    attach_y = attach[:, 1]
    # How far a branch reaches out of the body: beyond the body's radius where it leaves the
    # trunk (a fat body's medial axis has short side spurs that reach no farther).
    body_r = geo.dt[attach[:, 1].astype(int), attach[:, 0].astype(int)]
    arms = [int(e) for e in ends if int(e) not in exclude and np.isfinite(dist[e])
            and dist[e] - body_r[e] > _ARM_MIN * geo.height
            and neck_y - 0.02 * geo.height < attach_y[e] < crotch_y - 0.1 * geo.height
            and geo.points[e, 1] < crotch_y + 0.5 * (geo.bottom - crotch_y)
            and (abs(geo.points[e, 0] - attach[e, 0]) > _ARM_MIN * geo.height
                 if view_name == "front" else geo.points[e, 1] > neck_y + 0.05 * geo.height)]
    return arms, (dist, pred, source)


def _neck_over_arms(geo: MaskGeometry, trunk: np.ndarray, arm_ends: list[int], reach: tuple,
                    head_top: np.ndarray) -> np.ndarray:
    """A neck for a figure without one (a head that widens into the body).

    On the trunk a little above the highest shoulder, or a third of the way down the trunk
    without arms.
    """
    pts = geo.points[trunk]
    if arm_ends:
        shoulders = [_arm(geo, np.array(graph_path(reach[1], e)))[0]["shoulder"][1]
                     for e in arm_ends]
        y = min(shoulders) - 0.05 * geo.height
    else:
        y = head_top[1] + 0.35 * (pts[:, 1].max() - head_top[1])
    return pts[np.argmin(np.abs(pts[:, 1] - y))].copy()


def _side_arm_ends(geo: MaskGeometry, arm_ends: list[int], stride: bool
                   ) -> dict[str, list[int]]:
    """The arm branches of a side view (facing image-left) told apart.

    Standing, both arms take the one branch (they overlap). In a stride the arm swinging
    forward is the one opposite the forward (left, image-left) leg: the forward branch is the
    right arm, a branch reaching behind it the left one; an arm with no branch of its own
    hangs against the body.
    """
    if not stride or not arm_ends:
        return {"left": arm_ends, "right": arm_ends}
    ahead = min(arm_ends, key=lambda e: geo.points[e, 0])
    behind = [e for e in arm_ends
              if geo.points[e, 0] - geo.points[ahead, 0] > 2 * _ARM_MIN * geo.height]
    return {"left": behind, "right": [ahead]}


def _arms(geo: MaskGeometry, arm_ends: list[int], reach: tuple, neck: np.ndarray,
          pelvis: np.ndarray, view_name: str, stride: bool
          ) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """Shoulders, elbows and wrists, with their confidences.

    Along the arm branch reaching farthest on each side (a side view: see
    :func:`_side_arm_ends`), hung down the torso where there is none.
    """
    dist, pred, _ = reach
    out, conf = {}, {}
    side_ends = _side_arm_ends(geo, arm_ends, stride) if view_name == "side" else {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        mine = side_ends[side] if view_name == "side" else [
            e for e in arm_ends if sign * (geo.points[e, 0] - neck[0]) > 0]
        if mine:
            tip = max(mine, key=lambda e: dist[e])
            arm, wrist_conf = _arm(geo, np.array(graph_path(pred, tip)))
            # A side view's branch may be a cape or a beard, and its two arms overlap.
            base = 0.8 if view_name == "front" else 0.45
            conf.update({f"{side}_shoulder": base, f"{side}_elbow": base - 0.1,
                         f"{side}_wrist": min(base, wrist_conf)})
        else:
            arm = _hanging_arms(geo, neck, pelvis, view_name, side)
            conf.update({f"{side}_shoulder": 0.4, f"{side}_elbow": 0.3, f"{side}_wrist": 0.3})
        out.update({f"{side}_{part}": p for part, p in arm.items()})
    if view_name == "front" and out["left_shoulder"][0] < out["right_shoulder"][0]:
        # Thin arms can route both arm paths across the chest: keep the front convention.
        out["left_shoulder"], out["right_shoulder"] = out["right_shoulder"], out["left_shoulder"]
    return out, conf


def _arm(geo: MaskGeometry, path: np.ndarray) -> tuple[dict[str, np.ndarray], float]:
    """Shoulder, elbow and wrist along one arm path (trunk to tip), and the wrist's confidence.

    The shoulder is where, walking in from the tip, the branch widens into the body; the wrist
    a little inside the middle of the hand where the arm ends in a blob wider than the forearm
    (more sure), otherwise a fixed share of the way from the shoulder to the tip.
    """
    pts = geo.points[path]
    radii = uniform_filter1d(geo.dt[pts[:, 1].astype(int), pts[:, 0].astype(int)],
                             max(3, int(0.02 * geo.height)), mode="nearest")
    seg = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    total = max(seg[-1], 1e-9)
    middle = (seg > 0.4 * total) & (seg < 0.8 * total)
    arm_r = float(np.median(radii[middle])) if middle.any() else float(np.median(radii))
    arm = np.flatnonzero(radii <= _SHOULDER_WIDENING * arm_r)
    s_at = seg[arm[0]] if arm.size else 0.0
    shoulder = arc_point(pts, s_at)
    rel = (seg - s_at) / max(total - s_at, 1e-9)
    wrist_at, confidence = s_at + _WRIST_ALONG * (total - s_at), 0.6
    outer = np.flatnonzero((rel > 0.4) & (seg < total - 0.5 * arm_r))
    if outer.size:
        k = int(outer[np.argmax(radii[outer])])
        narrowest = radii[(rel > 0.3) & (seg < seg[k])].min(initial=radii[k])
        if radii[k] > 1.18 * narrowest and radii[k] > arm_r:
            # Half the hand's radius in from its middle: rigs put the wrist at the middle of
            # a mitten, drawings where the hand meets the arm.
            wrist_at, confidence = max(seg[k] - 0.5 * radii[k], s_at), 0.85
    wrist = arc_point(pts, wrist_at)
    upper = np.vstack([shoulder, pts[(seg > s_at) & (seg < wrist_at)], wrist])
    return {"shoulder": shoulder, "elbow": along(upper, 0.5), "wrist": wrist}, confidence


def _hanging_arms(geo: MaskGeometry, neck: np.ndarray, pelvis: np.ndarray, view_name: str,
                  side: str) -> dict[str, np.ndarray]:
    """Arms drawn against the body (or seen end on).

    Hung down the torso's edge from a shoulder a little below the neck.
    """
    sign = 1.0 if side == "left" else -1.0
    y = neck[1] + 0.14 * (pelvis[1] - neck[1])
    run = run_at(geo, y, neck[0])
    centre = 0.5 * (run[0] + run[1]) if run else neck[0]
    edge = (run[1] if sign > 0 else run[0]) if run else neck[0]
    x = centre if view_name != "front" else edge - sign * 0.25 * abs(edge - centre)
    reach = pelvis[1] - y
    return {"shoulder": np.array([x, y]), "elbow": np.array([x, y + 0.45 * reach]),
            "wrist": np.array([x, y + 0.85 * reach])}


def find_major_joints(geo: MaskGeometry, view_name: str
                      ) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """Major joints of the figure (box pixels) and a confidence per joint.

    Parameters
    ----------
    geo : MaskGeometry
    view_name : str
        ``'front'`` or ``'side'``.

    Returns
    -------
    joints : dict of str to (2,) float64
        pelvis, neck, head_top and the left/right hip, knee, ankle, shoulder, elbow and wrist
        (the chest: :func:`chest_joint`).
    confidence : dict of str to float
        Per joint in ``joints``, in [0, 1].
    """
    ends = _ends(geo)
    feet = _feet(geo, ends, view_name)
    gap = _gap_crotch(geo, feet) if feet["left"] != feet["right"] else None
    start = geo.nearest_node(gap) if gap is not None else feet["left"]
    limit = gap[1] if gap is not None else geo.bottom - 0.1 * geo.height
    head_end, trunk = _head_end(geo, ends, start, limit)
    neck, head_top, neck_conf = _neck(geo, trunk, limit)
    arm_ends, reach = _arm_ends(geo, ends, trunk, {head_end, feet["left"], feet["right"]},
                                head_top[1] + 0.1 * geo.height if neck is None else neck[1],
                                limit, view_name)
    if neck is None:
        neck = _neck_over_arms(geo, trunk, arm_ends, reach, head_top)
    out: dict[str, np.ndarray] = {"neck": neck, "head_top": head_top}
    conf = {"neck": neck_conf, "head_top": neck_conf, "head": neck_conf}
    hips, leg_conf = _hips(geo, gap, feet, neck, view_name)
    for side in ("left", "right"):
        knee, ankle = _leg(geo, feet[side], hips[side])
        out.update({f"{side}_hip": hips[side], f"{side}_knee": knee, f"{side}_ankle": ankle})
        conf.update({f"{side}_hip": leg_conf, f"{side}_knee": leg_conf,
                     f"{side}_ankle": max(leg_conf, 0.6)})
    pelvis = 0.5 * (hips["left"] + hips["right"])
    out["pelvis"], conf["pelvis"] = pelvis, leg_conf
    arms, arm_conf = _arms(geo, arm_ends, reach, neck, pelvis, view_name, gap is not None)
    out.update(arms)
    conf.update(arm_conf)
    return out, conf


def chest_joint(joints: dict[str, np.ndarray]) -> np.ndarray:
    """The chest joint, on the trunk axis level with the shoulders.

    As AnimatedDrawings' torso joint is; kept between the pelvis and the neck.
    """
    pelvis, neck = joints["pelvis"], joints["neck"]
    shoulder_y = 0.5 * (joints["left_shoulder"][1] + joints["right_shoulder"][1])
    t = np.clip((pelvis[1] - shoulder_y) / max(pelvis[1] - neck[1], 1.0), 0.3, 0.95)
    return pelvis + t * (neck - pelvis)
