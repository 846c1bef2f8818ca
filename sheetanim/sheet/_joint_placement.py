"""Place the canonical skeleton's joints on a view of the model sheet, and check placed joints.

Automatic placement reads the figure's own structure, whatever its proportions
(:mod:`sheetanim.sheet._figure_parts`: medial-axis ends for the limb tips and the head, the gap
between the legs, the narrowest cross-sections for the neck, wrists and ankles) and gives each
joint a confidence; joints a user or a file already gave are kept (confidence 1), and the
canonical joints such sources usually lack (spine, neck, clavicles, hands, toes, head top) are
derived from them and the mask.

Conventions: in the front view the character's left is on the image's right. The ``head``
joint is put where people click "head", the middle of the face (as AnimatedDrawings does).
"""

from __future__ import annotations

import cv2
import numpy as np

from sheetanim.errors import InputError
from sheetanim.sheet._figure_parts import CONFIDENT, chest_joint, find_major_joints
from sheetanim.sheet._mask_geometry import MaskGeometry, run_at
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
_HEAD_ALONG_HEAD = 0.45   # head joint between the neck and the head top (face centre)
_CLAVICLE_ALONG = 0.17    # clavicle between the trunk axis and the shoulder
_HAND_ALONG_FOREARM = 0.68
# A joint may lie this far outside the mask (fraction of figure height) before a warning.
_OUTSIDE_MASK = 0.05
# Side-view joints that may take their height from the front view's.
_FROM_FRONT = ("pelvis", "left_hip", "right_hip", "left_knee", "right_knee", "left_shoulder",
               "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist")
# The joints each derived joint is placed from (paired ones by their part), for its confidence.
_DERIVED_FROM = {"spine": ("pelvis", "chest"), "chest": ("pelvis", "head"), "neck": ("head",),
                 "head_top": ("head",), "clavicle": ("shoulder",), "hand": ("wrist",),
                 "toe": ("ankle",)}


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
    conf = None if joints.confidence is None else joints.confidence.copy()
    for part in parts:
        if part not in PAIRED_PARTS:
            raise InputError(f"expected parts among {PAIRED_PARTS}, got {part!r}",
                             argument="parts")
        if f"left_{part}" in joints.names and f"right_{part}" in joints.names:
            i, j = joints.names.index(f"left_{part}"), joints.names.index(f"right_{part}")
            pos[[i, j]] = pos[[j, i]]
            if conf is not None:
                conf[[i, j]] = conf[[j, i]]
    return ViewJoints(joints.view, joints.names, pos, confidence=conf)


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


# ---------------------------------------------------------------------- derived joints


def _facing(geo: MaskGeometry, joints: dict[str, np.ndarray]) -> float:
    """+1 when a side view faces image-right, -1 image-left (the foot blob's bias)."""
    band = geo.mask[max(geo.bottom - int(0.06 * geo.height) - 1, 0):geo.bottom]
    cols = np.nonzero(band)[1]
    ankle_x = np.mean([joints["left_ankle"][0], joints["right_ankle"][0]])
    return 1.0 if cols.size and cols.mean() + 0.5 >= ankle_x else -1.0


def _derive(geo: MaskGeometry, j: dict[str, np.ndarray], view_name: str) -> None:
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


def _heights_from_front(geo: MaskGeometry, found: dict[str, np.ndarray],
                        sure: dict[str, float], front: ViewJoints) -> None:
    """Move the side view's unsure joints to the heights of the front view's surer ones.

    Heights are mapped between the views by the head top and the ankles (the same body
    points in both); the joint keeps the middle of the side's mask run at its new height.
    """
    conf = dict(zip(front.names, front.confidence, strict=True)) \
        if front.confidence is not None else {}
    ref = [front.get(n) for n in ("head_top", "left_ankle", "right_ankle")]
    if any(p is None for p in ref):
        return
    f_top, f_low = ref[0][1], 0.5 * (ref[1][1] + ref[2][1])
    s_top = found["head_top"][1]
    s_low = 0.5 * (found["left_ankle"][1] + found["right_ankle"][1])
    if f_low - f_top < 1.0 or s_low - s_top < 1.0:
        return
    for name in _FROM_FRONT:
        p, c = front.get(name), conf.get(name, 0.0)
        if p is None or name not in found or sure[name] >= CONFIDENT or c <= sure[name]:
            continue
        y = s_top + (p[1] - f_top) / (f_low - f_top) * (s_low - s_top)
        run = run_at(geo, y, found[name][0])
        x = 0.5 * (run[0] + run[1]) if run else found[name][0]
        found[name] = np.array([x, y])
        sure[name] = min(c, CONFIDENT)


def _automatic(geo: MaskGeometry, view_name: str, given: dict[str, np.ndarray],
               front: ViewJoints | None) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The major joints found from the mask around the given ones, with confidences.

    Box pixels. A side view takes unsure heights from ``front``; the chest and head are put
    from the given joints where there are some.
    """
    found, sure = find_major_joints(geo, view_name)
    if front is not None and view_name == "side":
        _heights_from_front(geo, found, sure, front)
    merged = {**found, **given}
    found["chest"], sure["chest"] = chest_joint(merged), min(sure["neck"], sure["pelvis"])
    if "head" in given:
        # A given head derives its own neck and head top.
        del found["neck"], found["head_top"]
    else:
        neck, top = merged["neck"], merged["head_top"]
        found["head"] = neck + _HEAD_ALONG_HEAD * (top - neck)
    return found, sure


def place_joints(view: SheetView, skeleton: Skeleton | None = None,
                 known: ViewJoints | None = None, *,
                 front: ViewJoints | None = None) -> ViewJoints:
    """The canonical joints on one view, found from its mask around any joints already known.

    Parameters
    ----------
    view : SheetView
    skeleton : Skeleton, optional
        Must have the canonical joints (default :func:`canonical_skeleton`).
    known : ViewJoints, optional
        Joints to keep (e.g. from a joints file), with their confidences when they carry
        some; NaN rows are placed.
    front : ViewJoints, optional
        For a side view: the joints of the same sheet's front view, with confidences. Views of
        a model sheet are drawn to the same heights, so a side-view joint the side's outline
        leaves unsure (legs together, arms seen end on) takes its height from the front's
        where the front is surer of it.

    Returns
    -------
    ViewJoints
        Every canonical joint, source-image pixels, with a confidence per joint (the known
        ones' own, or 1; see :func:`unsure_joints`).
    """
    skeleton = canonical_skeleton() if skeleton is None else skeleton
    if not isinstance(view, SheetView):
        raise InputError(f"expected a SheetView, got {type(view).__name__}", argument="view")
    if tuple(skeleton.names) != CANONICAL_JOINTS:
        raise InputError("expected a skeleton with the canonical joints", argument="skeleton")
    if known is not None and (not isinstance(known, ViewJoints) or known.view != view.name):
        raise InputError(f"expected ViewJoints of view {view.name!r}", argument="known")
    if front is not None and (not isinstance(front, ViewJoints) or front.view != "front"):
        raise InputError("expected the front view's ViewJoints", argument="front")
    geo = MaskGeometry(view)
    given = {} if known is None else {n: geo.to_box(p) for n in CANONICAL_JOINTS
                                      if (p := known.get(n)) is not None}
    joints = dict(given)
    # Known joints keep the confidence they carry (a project's placement), 1 when none.
    confidence = {n: 1.0 if known.confidence is None else float(
        known.confidence[known.names.index(n)]) for n in given}
    if any(n not in given for n in REQUIRED_SHEET_JOINTS):
        found, sure = _automatic(geo, view.name, given, front)
        for name, p in found.items():
            if name not in joints:
                joints[name] = p
                confidence[name] = sure[name]
    _derive(geo, joints, view.name)
    for name in CANONICAL_JOINTS:
        if name not in confidence:
            # A derived joint is as sure as the joints it was derived from.
            side = name[: name.index("_") + 1] if name.startswith(("left_", "right_")) else ""
            confidence[name] = min(confidence.get(side + n, confidence.get(n, 1.0))
                                   for n in _DERIVED_FROM[name[len(side):]])
    # Known joints exactly as given (not through the working scale and back).
    positions = np.array([known.get(n) if n in given else geo.to_source(joints[n])
                          for n in CANONICAL_JOINTS])
    return ViewJoints(view.name, CANONICAL_JOINTS, positions,
                      confidence=np.array([confidence[n] for n in CANONICAL_JOINTS]))


def unsure_joints(joints: ViewJoints, threshold: float = CONFIDENT) -> list[str]:
    """Names of the joints placed with a confidence under ``threshold``, in canonical order.

    The ones a user should check first; none when the joints carry no confidences.
    """
    if joints.confidence is None:
        return []
    return [n for n, c in zip(joints.names, joints.confidence, strict=True) if c < threshold]
