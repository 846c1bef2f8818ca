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

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.registration._pose_refinement import refine_poses
from sheetanim.registration._segment_posing import (
    DEPTH_EPS,
    RIGID_PAIRS,
    choose_signs,
    fit_girdles,
    pose_segments,
    solve_segments,
    violation,
)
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
# Without a side view, only a segment drawn shorter than this fraction of the template's
# (scaled to the drawing) counts as foreshortened: cartoon limbs are often just short.
_FORESHORTENED = 0.8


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


def _fit_camera(positions: np.ndarray, pixels: np.ndarray, azimuth: float,
                size: tuple[int, int]) -> Camera:
    """Orthographic camera at ``azimuth`` fitted to the drawn joints.

    Orthographic camera at ``azimuth`` whose projection of ``positions`` (J, 3) best meets
    ``pixels`` (J, 2, NaN = unplaced): scale and translation by linear least squares.
    """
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
    drawn = _front_drawing(skeleton, fpx)
    if spx is None:
        cues = _front_only_cues(skeleton, drawn)
    else:
        cues = _side_cues(skeleton, drawn, spx, side_azimuth_deg, disagreement_threshold)
    template = np.linalg.norm(skeleton.offsets, axis=1)
    lengths_px = np.where(drawn.present, cues.lengths_px, drawn.k2d * template)
    lengths_px[0] = 0.0
    k = _chain_length(skeleton, lengths_px) / _chain_length(skeleton, template)
    bone_scale = _bone_scale(lengths_px / k, template, np.ones(len(skeleton)))
    segments, lengths_m = _segments_3d(skeleton, drawn, cues, lengths_px, k, bone_scale)
    bone_scale = _bone_scale(lengths_m, template, bone_scale)
    shaped = skeleton.with_bone_scale(bone_scale)
    views = _view_poses(shaped, drawn, cues, spx, segments, (lengths_m, k), sizes)
    if refine:
        views, bone_scale = _refined(skeleton, bone_scale, views,
                                     {"front": fpx, "side": spx}, cues.separate)
    return PoseMatch(views=views, separate_poses=cues.separate,
                     bone_disagreement=frozen_array(cues.disagreement),
                     bone_scale=frozen_array(bone_scale),
                     warnings=cues.notes)


@dataclass(frozen=True, eq=False)
class _FrontDrawing:
    """What the front view's joints give before any depth, per joint ``J`` of the skeleton.

    Parameters
    ----------
    pixels : (J, 2) float64
        Front-view joints, pixels; NaN rows for joints not drawn.
    present : (J,) bool
        The joint is drawn.
    planar : (J, 2) float64
        Drawn offset of each joint from its parent, pixels (0 where either is not drawn).
    lengths : (J,) float64
        Drawn length of each offset, pixels.
    height_px : float
        Figure height (:data:`_SPAN_JOINTS`' rows), pixels.
    k2d : float
        Front pixels per template metre, from the 2D chain (a lower bound: bones foreshorten).
    mirror : (J,) int64
        Each joint's left/right counterpart (itself on the midline).
    """

    pixels: np.ndarray
    present: np.ndarray
    planar: np.ndarray
    lengths: np.ndarray
    height_px: float
    k2d: float
    mirror: np.ndarray


@dataclass(frozen=True, eq=False)
class _DepthCues:
    """What the side view (or, without one, the template) says about each offset's depth.

    Parameters
    ----------
    lengths_px : (J,) float64
        Each offset's length in front pixels as the views suggest (drawn joints only).
    depth : (J,) float64
        Depth of each offset, front pixels, where the side view agrees; 0 elsewhere.
    free : (J,) bool
        Drawn non-root offsets whose depth no view gives (magnitude from the length, sign
        from the joint limits).
    disagreement : (J,) float64
        As :attr:`PoseMatch.bone_disagreement`.
    separate : bool
        The side view is drawn in another pose.
    zsign : int
        Sign of depth in the side view's columns (-1: azimuth 90, +1: -90, 0: no side view).
    side_planar : (J, 2) float64 or None
        The side view's (y, z) of each offset in front pixels.
    notes : tuple of str
        Warnings for :attr:`PoseMatch.warnings`.
    """

    lengths_px: np.ndarray
    depth: np.ndarray
    free: np.ndarray
    disagreement: np.ndarray
    separate: bool
    zsign: int
    side_planar: np.ndarray | None
    notes: tuple[str, ...]


def _front_drawing(skeleton: Skeleton, fpx: np.ndarray) -> _FrontDrawing:
    """The front view's offsets, figure height and scale (InputError when it is flat)."""
    present = ~np.isnan(fpx[:, 0])
    planar = np.nan_to_num(_segments(skeleton, fpx))
    flen = np.linalg.norm(planar, axis=1)
    template = np.linalg.norm(skeleton.offsets, axis=1)
    span = [skeleton.index(nm) for nm in _SPAN_JOINTS if present[skeleton.index(nm)]]
    height_px = float(np.ptp(fpx[span, 1]))
    if height_px <= 0:
        raise InputError("the front joints have no height", argument="front")
    k2d = _chain_length(skeleton, flen) / _chain_length(skeleton, template)
    mirror = np.array([skeleton.index(nm.replace("left_", "right_")) if nm.startswith("left_")
                       else skeleton.index(nm.replace("right_", "left_"))
                       if nm.startswith("right_") else j for j, nm in enumerate(skeleton.names)])
    return _FrontDrawing(fpx, present, planar, flen, height_px, k2d, mirror)


def _free_offsets(drawn: _FrontDrawing) -> np.ndarray:
    free = drawn.present.copy()
    free[0] = False
    return free


def _front_only_cues(skeleton: Skeleton, drawn: _FrontDrawing) -> _DepthCues:
    """Lengths without a side view.

    The template's (scaled) or the longer drawing of either side of the body; the rest of the length
    is depth.
    """
    flen, mirror = drawn.lengths, drawn.mirror
    template = np.linalg.norm(skeleton.offsets, axis=1)
    guess = np.maximum.reduce([_FORESHORTENED * drawn.k2d * template, flen, flen[mirror]])
    # Hips and clavicles hang off rigid girdles whose turn the front cannot show: no depth.
    girdle = [j for pair in RIGID_PAIRS for j in pair]
    guess[girdle] = np.maximum(flen, flen[mirror])[girdle]
    n = len(skeleton)
    return _DepthCues(guess, np.zeros(n), _free_offsets(drawn), np.zeros(n), False, 0, None,
                      ("front view only: depths from the template's bone lengths and the "
                       "joint limits",))


def _side_cues(skeleton: Skeleton, drawn: _FrontDrawing, spx: np.ndarray,
               side_azimuth_deg: float | None, threshold: float) -> _DepthCues:
    """Depths and lengths from the side view where its segments agree with the front's."""
    n, present, planar, flen = len(skeleton), drawn.present, drawn.planar, drawn.lengths
    notes = []
    ratio = _scale_ratio(drawn.pixels, spx)
    zsign, how = _side_sign(drawn.pixels, spx, side_azimuth_deg)
    sseg = _segments(skeleton, spx) / ratio
    both = present & ~np.isnan(spx[:, 0])
    both[1:] &= both[skeleton.parents[1:]]
    seg_dis = np.where(both, np.abs(np.nan_to_num(sseg[:, 1]) - planar[:, 1]) / drawn.height_px,
                       np.nan)
    seg_dis[0] = np.nan
    agree = both & (np.nan_to_num(seg_dis, nan=np.inf) <= threshold)
    disagreement = _bone_disagreement(skeleton, seg_dis)
    separate = bool(np.any(both[1:] & ~agree[1:]))
    if zsign == 0:
        zsign = _facing_by_limits(skeleton, drawn, sseg, both)
    notes.append(f"side view azimuth {90 if zsign < 0 else -90} ({how})")
    side_dz = zsign * np.nan_to_num(sseg[:, 0])
    side_planar = np.column_stack([np.nan_to_num(sseg[:, 1]), side_dz])  # (y, z)
    depth = np.where(agree, side_dz, 0.0)
    side2d = np.linalg.norm(side_planar, axis=1)
    measured = np.sqrt(flen ** 2 + depth ** 2)
    partner = np.where(agree[drawn.mirror], measured[drawn.mirror], 0.0)
    guess = np.where(agree, measured, np.maximum.reduce([flen, np.where(both, side2d, 0),
                                                         partner]))
    if separate:
        bad = [skeleton.names[j] for j in range(1, n) if both[j] and not agree[j]]
        notes.append("the side view is drawn in another pose (segments into "
                     f"{', '.join(bad)} disagree); each view is posed on its own")
    return _DepthCues(guess, depth, _free_offsets(drawn) & ~agree, disagreement, separate,
                      zsign, side_planar, tuple(notes))


def _facing_by_limits(skeleton: Skeleton, drawn: _FrontDrawing, sseg: np.ndarray,
                      both: np.ndarray) -> int:
    """Facing unknown: the depth sign whose pose breaks fewer joint limits."""
    costs = []
    for sign in (-1, 1):
        dz = np.where(both, sign * np.nan_to_num(sseg[:, 0]), 0.0)
        dirs = np.concatenate([drawn.planar, dz[:, None]], 1)[None]
        dirs /= np.maximum(np.linalg.norm(dirs, axis=-1, keepdims=True), 1e-12)
        _, local, _ = solve_segments(skeleton, dirs, np.maximum(drawn.lengths, 1.0), drawn.present)
        costs.append(violation(skeleton, local, list(range(len(skeleton))))[0])
    return -1 if costs[0] <= costs[1] else 1


def _bone_scale(lengths_m: np.ndarray, template: np.ndarray, base: np.ndarray) -> np.ndarray:
    """``base`` with each non-zero offset's scale set to its length over the template's."""
    out = base.copy()
    nonzero = template > 1e-9
    out[nonzero] = np.maximum(lengths_m[nonzero], 1e-6) / template[nonzero]
    out[0] = 1.0
    return out


def _segments_3d(skeleton: Skeleton, drawn: _FrontDrawing, cues: _DepthCues,
                 lengths_px: np.ndarray, k: float, bone_scale: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The offsets in 3D with their depths' signs chosen and the girdles fitted.

    (J, 3) offsets in metres with their depths' signs chosen and the girdles fitted, and (J,) their
    lengths (the suggested ones for joints not drawn).
    """
    present, planar = drawn.present, drawn.planar
    template = np.linalg.norm(skeleton.offsets, axis=1)
    shaped = skeleton.with_bone_scale(bone_scale)
    magnitude = np.sqrt(np.maximum(lengths_px ** 2 - drawn.lengths ** 2, 0.0))
    depth = np.where(cues.free, magnitude, cues.depth)
    depth = choose_signs(shaped, planar, depth, cues.free, lengths_px, present)
    walk_px = lengths_px.copy()
    lengths_px = lengths_px.copy()
    for a, b in RIGID_PAIRS[:1]:
        # The rig's pelvis is as wide as the drawn one (its hip offsets also drop or rise;
        # not so the clavicles, whose offsets mostly rise).
        if present[a] and present[b]:
            across = np.linalg.norm(np.append(planar[a] - planar[b], depth[a] - depth[b]))
            for j in (a, b):
                lengths_px[j] = 0.5 * across * template[j] / max(abs(skeleton.offsets[j, 0]),
                                                                 1e-9)
    shaped = skeleton.with_bone_scale(_bone_scale(lengths_px / k, template, bone_scale))
    segments = fit_girdles(shaped, planar, depth, walk_px / k, present)
    lengths_m = np.linalg.norm(segments, axis=1)
    lengths_m[~present] = (lengths_px / k)[~present]
    return segments, lengths_m


def _view_poses(shaped: Skeleton, drawn: _FrontDrawing, cues: _DepthCues,
                spx: np.ndarray | None, segments: np.ndarray,
                lengths: tuple[np.ndarray, float],
                sizes: dict[str, tuple[int, int]]) -> dict[str, ViewPose]:
    """The analytic pose of each view, with its fitted camera.

    The analytic front pose and, with a side view, the side's (its own when drawn in another pose),
    each with its fitted camera; ``lengths`` are the (J,) offsets' lengths in metres and the front
    pixels per metre.
    """
    rot, root = pose_segments(shaped, segments, drawn.present)
    views = {"front": ViewPose("front", shaped, rot, root,
                               _camera(shaped, rot, root, drawn.pixels, 0.0, sizes["front"]))}
    if spx is None:
        return views
    if cues.separate:
        s_rot, s_root = _side_pose(shaped, drawn, cues, spx, *lengths)
    else:
        s_rot, s_root = rot, root
    azimuth = 90.0 if cues.zsign < 0 else -90.0
    views["side"] = ViewPose("side", shaped, s_rot, s_root,
                             _camera(shaped, s_rot, s_root, spx, azimuth, sizes["side"]))
    return views


def _side_pose(shaped: Skeleton, drawn: _FrontDrawing, cues: _DepthCues, spx: np.ndarray,
               lengths_m: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
    """Rotations and root of a side view drawn in another pose."""
    planar, side_planar = drawn.planar, cues.side_planar
    lengths_px = lengths_m * k
    side_present = drawn.present & ~np.isnan(spx[:, 0])
    lateral_mag = np.sqrt(np.maximum(lengths_px ** 2 - side_planar[:, 0] ** 2
                                     - side_planar[:, 1] ** 2, 0.0))
    sign_x = np.where(np.abs(planar[:, 0]) > DEPTH_EPS, np.sign(planar[:, 0]),
                      np.sign(shaped.offsets[:, 0]))
    # The side's own heights and depths, the length the drawing gives, and the rest
    # across (so agreeing segments keep the front's x).
    lateral_x = sign_x * lateral_mag
    s_planar = np.column_stack([lateral_x, side_planar[:, 0]])
    s_dirs = np.column_stack([s_planar, side_planar[:, 1]])
    s_dirs /= np.maximum(np.linalg.norm(s_dirs, axis=1, keepdims=True), 1e-12)
    return pose_segments(shaped, s_dirs * lengths_m[:, None], side_present)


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
