"""Pose the template skeleton like the character drawn on a model sheet (SheetAnim, 4.1).

Each view is a weak-perspective (orthographic) projection: the front view sees
``(u, v) = s1 (X, -Y) + t1`` and a side view ``s2 (-+Z, -Y) + t2`` (azimuth +90 sees the
character's left side and shows it facing image-left, -90 the other way). Both views see the
same heights, so the ratio of their scales follows from the vertical extent of corresponding
joints (a least-squares fit of the side's rows on the front's, falling back to the spans of
the trunk, head and ankles where the poses differ). Working in front-view pixels, each
segment parent -> joint then gets ``x, y`` from the front view and its depth from the side
view scaled by ``s1 / s2``: the direction cosines of the paper's equation (2), and with them
the segment's length in the drawing. Walking the hierarchy from the pelvis with those lengths
gives the 3D joints.

The skeleton takes the drawing's proportions: ``bone_scale`` (one factor per joint's offset
from its parent, the argument of :meth:`Skeleton.with_bone_scale`) is the drawn length over
the template's. The one free unit, metres per pixel, is fixed so that the head-top-to-ankle
chain (head, neck, spine and the mean leg, summed along the bones) keeps the template's
length: a big-headed, short-legged character is as tall as the template in its rest pose.

Joint rotations point each bone of the reproportioned template along its found direction,
twisted so hip-to-hip, shoulder-to-shoulder and the bend planes of elbows and knees match
(:mod:`sheetanim.motion._retarget` does the same for motion capture; its solver is
reused). Cameras are fitted in closed form (scale and translation by linear least squares)
to the posed joints.

A side view drawn in another pose is found by the per-segment disagreement of vertical
extents between the views; then each view is posed on its own: the front from its joints
with depth from the side where the segment agrees, the side from its joints with lateral
offsets from the front. Depths no view gives (front-only sheets, disagreeing segments) come
from the segment's length - the template's scaled to the drawing, or what either view
shows - and their sign from the joint limits (knees bend backward, elbows forward), ties
going forward for arms. The sign search over each limb's segments is hand-written.

Last, a least-squares refinement (:mod:`sheetanim.registration._pose_refinement`) moves the
rotations, roots
and bone lengths, and frees the direction of the girdles' offsets (pelvis -> hips, chest ->
clavicles), so that every drawn joint is met, the hips and clavicles too, within the joint
limits.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.motion import world_rotations_from_points
from sheetanim.registration._pose_refinement import refine_poses
from sheetanim.registration._view_pose import ViewPose
from sheetanim.sheet import REQUIRED_SHEET_JOINTS, ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS, Skeleton, canonical_skeleton

#: Vertical-extent disagreement (fraction of the figure's height) above which a segment
#: counts as drawn in another pose in the side view.
DISAGREEMENT_THRESHOLD = 0.05
# Joints whose offsets make up the height chain that keeps the template's length.
_TRUNK_CHAIN = ("spine", "chest", "neck", "head", "head_top")
_LEG_CHAIN = ("hip", "knee", "ankle")
# Joints whose vertical positions give the figure's height (side/front scale ratio).
_SPAN_JOINTS = ("head_top", "head", "neck", "chest", "spine", "pelvis", "left_ankle",
                "right_ankle")
# Limb chains whose unknown depth signs are searched together, and the sign each segment
# prefers when the joint limits allow both (+1 forward, 0 none).
_CHAINS: tuple[tuple[tuple[str, int], ...], ...] = (
    (("spine", 0), ("chest", 0), ("neck", 0), ("head", 0), ("head_top", 1)),
    (("left_hip", 0), ("right_hip", 0), ("left_clavicle", 0), ("right_clavicle", 0)),
    (("left_shoulder", 0), ("left_elbow", 1), ("left_wrist", 1), ("left_hand", 1)),
    (("right_shoulder", 0), ("right_elbow", 1), ("right_wrist", 1), ("right_hand", 1)),
    (("left_knee", 1), ("left_ankle", -1), ("left_toe", 1)),
    (("right_knee", 1), ("right_ankle", -1), ("right_toe", 1)),
)
# Without a side view, only a segment drawn shorter than this fraction of the template's
# (scaled to the drawing) counts as foreshortened: cartoon limbs are often just short.
_FORESHORTENED = 0.8
_PREFERENCE_COST = 1e-3   # radians of limit violation one unpreferred sign is worth
_DEPTH_EPS = 1e-6


@dataclass(frozen=True, eq=False)
class PoseMatch:
    """The template posed like the drawing in each view.

    Parameters
    ----------
    views : dict of str to ViewPose
        ``'front'`` and, with a side view, ``'side'``; both share one pose unless
        ``separate_poses``. All share one reproportioned skeleton.
    separate_poses : bool
        The side view was drawn in another pose, so each view has its own.
    bone_disagreement : (J,) float64
        Per joint's bone (the joint's offsets to its children), the largest disagreement of
        vertical extent between the views as a fraction of the figure's height; 0 without a
        side view.
    bone_scale : (J,) float64
        Drawn length over template length of each joint's offset from its parent (root 1).
        Without refinement ``skeleton.with_bone_scale(bone_scale)`` is the views' skeleton;
        with it the girdle offsets (hips, clavicles) may also have turned.
    warnings : tuple of str
    """

    views: dict[str, ViewPose]
    separate_poses: bool
    bone_disagreement: np.ndarray
    bone_scale: np.ndarray
    warnings: tuple[str, ...]


def _pixels(joints: ViewJoints | None, view: str, argument: str) -> np.ndarray | None:
    """(J, 2) pixel positions in canonical order, NaN where unplaced."""
    if joints is None:
        return None
    if not isinstance(joints, ViewJoints) or joints.view != view:
        raise InputError(f"expected ViewJoints of the {view} view", argument=argument)
    unknown = [n for n in joints.names if n not in CANONICAL_JOINTS]
    if unknown:
        raise InputError(f"unknown joints {', '.join(unknown)}", argument=argument)
    missing = [n for n in REQUIRED_SHEET_JOINTS if joints.get(n) is None]
    if missing:
        raise InputError(f"the {view} view lacks required joints {', '.join(missing)}",
                         argument=argument)
    out = np.full((len(CANONICAL_JOINTS), 2), np.nan)
    for j, name in enumerate(CANONICAL_JOINTS):
        p = joints.get(name)
        if p is not None:
            out[j] = p
    return out


def _image_size(image_sizes: Mapping[str, tuple[int, int]], view: str) -> tuple[int, int]:
    try:
        w, h = image_sizes[view]
    except (KeyError, TypeError, ValueError):
        raise InputError(f"expected image_sizes[{view!r}] = (width, height)",
                         argument="image_sizes") from None
    return int(w), int(h)


def _scale_ratio(front: np.ndarray, side: np.ndarray) -> float:
    """Side pixels per front pixel, from the rows of joints both views show.

    A least-squares fit of the side's rows on the front's, refitted without the joints it
    misses by more than 1% of the height (drawn in another pose); the spans of the trunk,
    head and ankles where too few joints are left.
    """
    both = ~np.isnan(front[:, 1]) & ~np.isnan(side[:, 1])
    span = [j for j in (CANONICAL_JOINTS.index(n) for n in _SPAN_JOINTS) if both[j]]
    ratio = float(np.ptp(side[span, 1]) / max(np.ptp(front[span, 1]), 1e-9))
    keep = both.copy()
    tolerance = 0.01 * np.ptp(side[both, 1])
    for _ in range(4):
        if keep.sum() < 6:
            return ratio
        vf, vs = front[keep, 1], side[keep, 1]
        a = np.column_stack([vf, np.ones_like(vf)])
        (fit, offset), *_ = np.linalg.lstsq(a, vs, rcond=None)
        residual = np.abs(fit * front[:, 1] + offset - side[:, 1])
        new_keep = both & (residual <= max(tolerance, 2.5 * np.median(residual[keep])))
        if np.array_equal(new_keep, keep):
            break
        keep = new_keep
    return float(fit) if fit > 0 and np.max(residual[keep]) <= 2 * tolerance else ratio


def _side_sign(front: np.ndarray, side: np.ndarray, given: float | None) -> tuple[int, str]:
    """Depth sign of the side view's image x (Z = sign * u / ratio) and how it was found."""
    if given is not None:
        if not np.isclose(abs(given), 90.0):
            raise InputError(f"expected a side azimuth of 90 or -90, got {given}",
                             argument="side_azimuth_deg")
        return (-1 if given > 0 else 1), "given"
    steps = []
    for side_name in ("left", "right"):
        toe, ankle = (CANONICAL_JOINTS.index(f"{side_name}_{k}") for k in ("toe", "ankle"))
        if not np.isnan(side[toe, 0]) and not np.isnan(side[ankle, 0]):
            steps.append(side[toe, 0] - side[ankle, 0])
    if steps and abs(np.mean(steps)) > 1e-6:
        # Toes point forward (+Z): toes image-left of the ankles means azimuth +90.
        return (-1 if np.mean(steps) < 0 else 1), "toes"
    return 0, "limits"


def _segments(skeleton: Skeleton, pixels: np.ndarray) -> np.ndarray:
    """(J, 2) parent -> joint pixel offsets with y up (NaN where either end is missing)."""
    out = np.full((len(skeleton), 2), np.nan)
    for j in range(1, len(skeleton)):
        d = pixels[j] - pixels[skeleton.parents[j]]
        out[j] = d[0], -d[1]
    return out


def _chain_length(skeleton: Skeleton, lengths: np.ndarray) -> float:
    """Summed trunk + mean leg chain of per-offset ``lengths`` (J,)."""
    trunk = sum(lengths[skeleton.index(n)] for n in _TRUNK_CHAIN)
    legs = np.mean([sum(lengths[skeleton.index(f"{s}_{n}")] for n in _LEG_CHAIN)
                    for s in ("left", "right")])
    return float(trunk + legs)


def _violation(skeleton: Skeleton, local: np.ndarray, joints: list[int]) -> np.ndarray:
    """(F,) summed radians by which the local rotations (F, J, 3, 3) leave the limits."""
    flat = local[:, joints].reshape(-1, 3, 3)
    euler = Rotation.from_matrix(flat).as_euler("XYZ").reshape(len(local), len(joints), 3)
    lo, hi = skeleton.lower_limits[joints], skeleton.upper_limits[joints]
    return np.sum(np.maximum(lo - euler, 0) + np.maximum(euler - hi, 0), axis=(1, 2))


def _solve(skeleton: Skeleton, directions: np.ndarray, lengths: np.ndarray,
           present: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local rotations (F, J, 4), world rotations and positions (F, J, 3) of posed joints.

    ``directions`` (F, J, 3) are unit parent -> joint directions, ``lengths`` (J,) metres;
    joints not ``present`` (J,) keep their parent's frame.
    """
    frames = len(directions)
    n = len(skeleton)
    pos = np.zeros((frames, n, 3))
    for j in range(1, n):
        pos[:, j] = pos[:, skeleton.parents[j]] + lengths[j] * directions[:, j]
    points = {skeleton.names[j]: pos[:, j] for j in range(n) if present[j]}

    def unit(v: np.ndarray) -> np.ndarray:
        return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)

    hips = unit(points["left_hip"] - points["right_hip"])
    shoulders = unit(points["left_shoulder"] - points["right_shoulder"])
    lateral = {"pelvis": hips, "spine": unit(hips + shoulders), "chest": shoulders,
               "neck": shoulders, "head": shoulders}
    world = world_rotations_from_points(skeleton, points, lateral, frames)
    local = world.copy()
    for j in range(1, n):
        local[:, j] = np.swapaxes(world[:, skeleton.parents[j]], -1, -2) @ world[:, j]
    quats = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_quat().reshape(frames, n, 4)
    return quats, local, pos


_RIGID_PAIRS = tuple((CANONICAL_JOINTS.index(f"left_{p}"), CANONICAL_JOINTS.index(f"right_{p}"))
                     for p in ("hip", "clavicle"))


def _choose_signs(skeleton: Skeleton, planar: np.ndarray, depth: np.ndarray,
                  free: np.ndarray, lengths: np.ndarray, present: np.ndarray) -> np.ndarray:
    """Depths (J,) with the sign of each ``free`` one chosen by the joint limits.

    ``planar`` (J, 2) holds each segment's x, y; ``depth`` (J,) its z, magnitude only where
    ``free``. Chains are searched one after another, every sign combination at once.
    """
    depth = depth.copy()
    for chain in _CHAINS:
        idx = [skeleton.index(n) for n, _ in chain]
        prefer = dict(chain)
        open_ = [j for j in idx if free[j] and abs(depth[j]) > _DEPTH_EPS]
        if not open_:
            continue
        combos = np.array(list(itertools.product((1.0, -1.0), repeat=len(open_))))
        for a, b in _RIGID_PAIRS:
            if a in open_ and b in open_:
                # Both ends of a rigid pelvis or shoulder girdle: opposite depths (a turn).
                ia, ib = open_.index(a), open_.index(b)
                combos = combos[combos[:, ia] != combos[:, ib]]
        dz = np.repeat(depth[None], len(combos), axis=0)
        dz[:, open_] = np.abs(depth[open_]) * combos
        dirs = np.concatenate([np.repeat(planar[None], len(combos), 0), dz[..., None]], -1)
        dirs /= np.maximum(np.linalg.norm(dirs, axis=-1, keepdims=True), 1e-12)
        _, local, _ = _solve(skeleton, dirs, lengths, present)
        judged = sorted({int(skeleton.parents[j]) for j in idx} | set(idx))
        cost = _violation(skeleton, local, judged)
        for k, j in enumerate(open_):
            want = prefer[skeleton.names[j]]
            if want:
                cost += _PREFERENCE_COST * (combos[:, k] != want)
        depth[open_] = dz[int(np.argmin(cost)), open_]
    return depth


def _fit_camera(positions: np.ndarray, pixels: np.ndarray, azimuth: float,
                size: tuple[int, int]) -> Camera:
    """Orthographic camera at ``azimuth`` whose projection of ``positions`` (J, 3) best meets
    ``pixels`` (J, 2, NaN = unplaced): scale and translation by linear least squares."""
    across = {0.0: np.array([1.0, 0, 0]), 90.0: np.array([0, 0, -1.0]),
              -90.0: np.array([0, 0, 1.0])}[azimuth]
    view_axis = {0.0: 2, 90.0: 0, -90.0: 0}[azimuth]
    ok = ~np.isnan(pixels[:, 0])
    h_coord, y_coord = positions[ok] @ across, positions[ok, 1]
    m = len(h_coord)
    a = np.zeros((2 * m, 3))
    a[:m, 0], a[:m, 1] = h_coord, 1.0
    a[m:, 0], a[m:, 2] = -y_coord, 1.0
    b = np.concatenate([pixels[ok, 0], pixels[ok, 1]])
    (s, tu, tv), *_ = np.linalg.lstsq(a, b, rcond=None)
    if not s > 0:
        raise InputError("the joints give no usable scale (all at one point?)",
                         argument="front/side")
    w, h = size
    centre = across * (w / 2 - tu) / s
    centre[1] = (tv - h / 2) / s
    centre[view_axis] = positions[:, view_axis].mean()
    extent = float(np.ptp(positions, axis=0).max())
    return Camera.orthographic_view(centre, h / (2 * s), azimuth, 0.0, w, h,
                                    depth_range=max(10.0, 4 * extent))


def _bone_disagreement(skeleton: Skeleton, segment: np.ndarray) -> np.ndarray:
    """(J,) per bone: the largest of its child segments' disagreement (J,), NaN -> 0."""
    out = np.zeros(len(skeleton))
    for j in range(1, len(skeleton)):
        if np.isfinite(segment[j]):
            p = skeleton.parents[j]
            out[p] = max(out[p], segment[j])
    return out


def _fit_girdles(skeleton: Skeleton, planar: np.ndarray, depth: np.ndarray,
                 lengths: np.ndarray, present: np.ndarray) -> np.ndarray:
    """(J, 3) parent -> joint segments (metres) the rig can hold exactly.

    The pelvis and chest are rigid: the rig puts the hips and clavicles where the template's
    offsets say, which is rarely where a drawing puts them (AnimatedDrawings' hip joint is the
    hips' midpoint, the template's pelvis sits above it). The pelvis moves so the rig's hip
    centre meets the drawn one, the hips and clavicles stay where the rig puts them, and the
    segments to their children (thighs, upper-arm chains' first bones) and to the spine take
    up the difference, so every other drawn joint is met.
    """
    dirs = np.concatenate([planar, depth[:, None]], axis=1)
    dirs /= np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), 1e-12)
    dirs[~present] = 0.0
    quats, _, walked = _solve(skeleton, dirs[None], lengths, present)
    walked = walked[0]
    _, rig = skeleton.forward_kinematics(quats[0], walked[0])
    hips = [skeleton.index("left_hip"), skeleton.index("right_hip")]
    girdle = hips + [skeleton.index("left_clavicle"), skeleton.index("right_clavicle")]
    target = walked.copy()
    shift = walked[hips].mean(axis=0) - rig[hips].mean(axis=0)
    target[0] += shift
    target[hips] = rig[hips] + shift
    target[girdle[2:]] = rig[girdle[2:]]
    segments = np.zeros_like(target)
    segments[1:] = target[1:] - target[skeleton.parents[1:]]
    segments[~present] = 0.0
    return segments


def _pose_segments(skeleton: Skeleton, segments: np.ndarray,
                   present: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (J, 4) and root (3,) posing ``skeleton`` along ``segments`` (J, 3)."""
    lengths = np.linalg.norm(segments, axis=1)
    dirs = segments / np.maximum(lengths, 1e-12)[:, None]
    quats, _, _ = _solve(skeleton, dirs[None], lengths, present)
    # Stand the figure with its lowest joint where the rest pose's lowest joint is.
    _, fk = skeleton.forward_kinematics(quats[0], np.zeros(3))
    root = np.array([0.0, skeleton.rest_positions[:, 1].min() - fk[:, 1].min(), 0.0])
    return quats[0], root


def match_pose(front: ViewJoints, side: ViewJoints | None = None, *,
               image_sizes: Mapping[str, tuple[int, int]], skeleton: Skeleton | None = None,
               side_azimuth_deg: float | None = None,
               disagreement_threshold: float = DISAGREEMENT_THRESHOLD,
               refine: bool = True) -> PoseMatch:
    """Pose and reproportion the template so it projects onto the drawn joints.

    Parameters
    ----------
    front : ViewJoints
        Front-view joints (source-image pixels); needs :data:`REQUIRED_SHEET_JOINTS`, and
        uses every other canonical joint placed (see :func:`place_joints`).
    side : ViewJoints, optional
        Side-view joints, the same requirement.
    image_sizes : mapping of view name to (width, height)
        Source image size of each given view (the cameras' image size).
    skeleton : Skeleton, optional
        Template with the canonical joints (default :func:`canonical_skeleton`).
    side_azimuth_deg : float, optional
        90 (the side view shows the character's left, facing image-left) or -90; found from
        the toes, else from the joint limits, when omitted.
    disagreement_threshold : float
        Fraction of the figure's height by which a segment's vertical extent may differ
        between the views before the side counts as another pose.
    refine : bool
        Refine the analytic poses and bone scales by least squares on all drawn joints
        (:func:`sheetanim.registration._pose_refinement.refine_poses`), so the rigid girdles' hips
        and
        clavicles meet the drawing too.

    Returns
    -------
    PoseMatch
    """
    skeleton = canonical_skeleton() if skeleton is None else skeleton
    if not isinstance(skeleton, Skeleton) or tuple(skeleton.names) != CANONICAL_JOINTS:
        raise InputError("expected a skeleton with the canonical joints in canonical order",
                         argument="skeleton")
    fpx = _pixels(front, "front", "front")
    spx = _pixels(side, "side", "side")
    sizes = {"front": _image_size(image_sizes, "front")}
    if spx is not None:
        sizes["side"] = _image_size(image_sizes, "side")
    n = len(skeleton)
    notes: list[str] = []
    present = ~np.isnan(fpx[:, 0])
    planar = np.nan_to_num(_segments(skeleton, fpx))
    flen = np.linalg.norm(planar, axis=1)
    template = np.linalg.norm(skeleton.offsets, axis=1)
    span = [skeleton.index(nm) for nm in _SPAN_JOINTS if present[skeleton.index(nm)]]
    height_px = float(np.ptp(fpx[span, 1]))
    if height_px <= 0:
        raise InputError("the front joints have no height", argument="front")

    # Front pixels per template metre, from the 2D chain (a lower bound: bones foreshorten).
    k2d = _chain_length(skeleton, flen) / _chain_length(skeleton, template)
    mirror = np.array([skeleton.index(nm.replace("left_", "right_")) if nm.startswith("left_")
                       else skeleton.index(nm.replace("right_", "left_"))
                       if nm.startswith("right_") else j for j, nm in enumerate(skeleton.names)])
    # Without a side view a segment is as long as the template's (scaled) or its mirror
    # image's drawing, whichever is longer; the rest of its length is depth.
    guess = np.maximum.reduce([_FORESHORTENED * k2d * template, flen, flen[mirror]])
    # Hips and clavicles hang off rigid girdles whose turn the front cannot show: no depth.
    girdle = [j for pair in _RIGID_PAIRS for j in pair]
    guess[girdle] = np.maximum(flen, flen[mirror])[girdle]

    disagreement = np.zeros(n)
    depth = np.zeros(n)
    free = present.copy()
    free[0] = False
    side_planar = None
    separate = False
    zsign = 0
    if spx is not None:
        ratio = _scale_ratio(fpx, spx)
        zsign, how = _side_sign(fpx, spx, side_azimuth_deg)
        sseg = _segments(skeleton, spx) / ratio
        both = present & ~np.isnan(spx[:, 0])
        both[1:] &= both[skeleton.parents[1:]]
        seg_dis = np.where(both, np.abs(np.nan_to_num(sseg[:, 1]) - planar[:, 1]) / height_px,
                           np.nan)
        seg_dis[0] = np.nan
        agree = both & (np.nan_to_num(seg_dis, nan=np.inf) <= disagreement_threshold)
        disagreement = _bone_disagreement(skeleton, seg_dis)
        separate = bool(np.any(both[1:] & ~agree[1:]))
        if zsign == 0:
            # Facing unknown: take the side whose depths break fewer joint limits.
            costs = []
            for sign in (-1, 1):
                dz = np.where(both, sign * np.nan_to_num(sseg[:, 0]), 0.0)
                dirs = np.concatenate([planar, dz[:, None]], 1)[None]
                dirs /= np.maximum(np.linalg.norm(dirs, axis=-1, keepdims=True), 1e-12)
                _, local, _ = _solve(skeleton, dirs, np.maximum(flen, 1.0), present)
                costs.append(_violation(skeleton, local, list(range(n)))[0])
            zsign = -1 if costs[0] <= costs[1] else 1
        notes.append(f"side view azimuth {90 if zsign < 0 else -90} ({how})")
        side_dz = zsign * np.nan_to_num(sseg[:, 0])
        side_planar = np.column_stack([np.nan_to_num(sseg[:, 1]), side_dz])  # (y, z)
        depth = np.where(agree, side_dz, 0.0)
        free &= ~agree
        side2d = np.linalg.norm(side_planar, axis=1)
        measured = np.sqrt(flen ** 2 + depth ** 2)
        partner = np.where(agree[mirror], measured[mirror], 0.0)
        guess = np.where(agree, measured, np.maximum.reduce([flen, np.where(both, side2d, 0),
                                                             partner]))
        if separate:
            bad = [skeleton.names[j] for j in range(1, n) if both[j] and not agree[j]]
            notes.append("the side view is drawn in another pose (segments into "
                         f"{', '.join(bad)} disagree); each view is posed on its own")
    else:
        notes.append("front view only: depths from the template's bone lengths and the joint "
                     "limits")
    lengths_px = np.where(present, guess, k2d * template)
    lengths_px[0] = 0.0
    k = _chain_length(skeleton, lengths_px) / _chain_length(skeleton, template)
    bone_scale = np.ones(n)
    nonzero = template > 1e-9
    bone_scale[nonzero] = np.maximum(lengths_px[nonzero] / k, 1e-6) / template[nonzero]
    bone_scale[0] = 1.0
    shaped = skeleton.with_bone_scale(bone_scale)

    magnitude = np.sqrt(np.maximum(lengths_px ** 2 - flen ** 2, 0.0))
    depth = np.where(free, magnitude, depth)
    depth = _choose_signs(shaped, planar, depth, free, lengths_px, present)
    walk_px = lengths_px.copy()
    for a, b in _RIGID_PAIRS[:1]:
        # The rig's pelvis is as wide as the drawn one (its hip offsets also drop or rise;
        # not so the clavicles, whose offsets mostly rise).
        if present[a] and present[b]:
            across = np.linalg.norm(np.append(planar[a] - planar[b], depth[a] - depth[b]))
            for j in (a, b):
                lengths_px[j] = 0.5 * across * template[j] / max(abs(skeleton.offsets[j, 0]),
                                                                 1e-9)
    girdle_scale = bone_scale.copy()
    girdle_scale[nonzero] = np.maximum(lengths_px[nonzero] / k, 1e-6) / template[nonzero]
    girdle_scale[0] = 1.0
    shaped = skeleton.with_bone_scale(girdle_scale)
    segments = _fit_girdles(shaped, planar, depth, walk_px / k, present)
    lengths_m = np.linalg.norm(segments, axis=1)
    lengths_m[~present] = (lengths_px / k)[~present]
    lengths_px = lengths_m * k
    bone_scale[nonzero] = np.maximum(lengths_m[nonzero], 1e-6) / template[nonzero]
    bone_scale[0] = 1.0
    shaped = skeleton.with_bone_scale(bone_scale)
    rot, root = _pose_segments(shaped, segments, present)
    views = {}
    front_pose = ViewPose("front", shaped, rot, root, _camera(shaped, rot, root, fpx, 0.0,
                                                              sizes["front"]))
    views["front"] = front_pose
    if spx is not None:
        azimuth = 90.0 if zsign < 0 else -90.0
        if separate:
            side_present = present & ~np.isnan(spx[:, 0])
            lateral_mag = np.sqrt(np.maximum(lengths_px ** 2 - side_planar[:, 0] ** 2
                                             - side_planar[:, 1] ** 2, 0.0))
            sign_x = np.where(np.abs(planar[:, 0]) > _DEPTH_EPS, np.sign(planar[:, 0]),
                              np.sign(shaped.offsets[:, 0]))
            # The side's own heights and depths, the length the drawing gives, and the rest
            # across (so agreeing segments keep the front's x).
            lateral_x = sign_x * lateral_mag
            s_planar = np.column_stack([lateral_x, side_planar[:, 0]])
            s_dirs = np.column_stack([s_planar, side_planar[:, 1]])
            s_dirs /= np.maximum(np.linalg.norm(s_dirs, axis=1, keepdims=True), 1e-12)
            s_rot, s_root = _pose_segments(shaped, s_dirs * lengths_m[:, None], side_present)
        else:
            s_rot, s_root = rot, root
        views["side"] = ViewPose("side", shaped, s_rot, s_root,
                                 _camera(shaped, s_rot, s_root, spx, azimuth, sizes["side"]))
    if refine:
        views, bone_scale = _refined(skeleton, bone_scale, views,
                                     {"front": fpx, "side": spx}, separate)
    return PoseMatch(views=views, separate_poses=separate,
                     bone_disagreement=frozen_array(disagreement),
                     bone_scale=frozen_array(bone_scale),
                     warnings=tuple(notes))


def _refined(template: Skeleton, bone_scale: np.ndarray, views: dict[str, ViewPose],
             pixels: dict[str, np.ndarray | None], separate: bool
             ) -> tuple[dict[str, ViewPose], np.ndarray]:
    """Views and bone scales after :func:`refine_poses`, in the analytic solution's units.

    The refinement keeps the cameras, so the figure's size in metres may drift a little; all
    lengths, roots and cameras are then scaled back so the head-to-ankle chain keeps the
    template's length (the projections do not change).
    """
    fit = refine_poses(template, bone_scale, views, {v: pixels[v] for v in views},
                       shared_pose=not separate)
    template_lengths = np.linalg.norm(template.offsets, axis=1)
    unit = (_chain_length(template, template_lengths * fit.bone_scale)
            / _chain_length(template, template_lengths))
    rest = fit.skeleton.rest_positions
    shaped = fit.skeleton.with_rest_positions(rest[0] + (rest - rest[0]) / unit)
    scale = fit.bone_scale / unit
    scale[0] = 1.0
    out = {}
    for name, view in views.items():
        cam = view.camera
        pose = cam.pose.copy()
        pose[:3, 3] /= unit
        camera = Camera(pose, cam.width, cam.height, cam.znear, cam.zfar,
                        xmag=cam.xmag / unit, ymag=cam.ymag / unit)
        out[name] = ViewPose(name, shaped, fit.rotations[name],
                             fit.root_positions[name] / unit, camera)
    return out, scale


def _camera(skeleton: Skeleton, rot: np.ndarray, root: np.ndarray, pixels: np.ndarray,
            azimuth: float, size: tuple[int, int]) -> Camera:
    positions = skeleton.forward_kinematics(rot, root)[1]
    return _fit_camera(positions, pixels, azimuth, size)
