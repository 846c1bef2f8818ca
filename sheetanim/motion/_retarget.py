"""Retarget BVH motion onto the canonical skeleton by matching bone directions.

Each frame, top-down over the canonical hierarchy, every joint gets the world rotation that
points its bone along the source bone (source joint -> next mapped source joint down the
chain) and turns it about that bone so a secondary direction matches: hip-to-hip for the
pelvis, shoulder-to-shoulder for the chest, the source head's own orientation for neck and
head, the bend plane for upper limbs and shins/forearms (so elbows and knees stay hinges), and
the smallest turn from the parent's frame where there is no such direction (clavicles, wrists,
ankles, straight limbs). The template keeps its own bone lengths; the root follows the source
pelvis scaled by the leg-length ratio, and the clip is lifted so the feet stand on the ground.

The up axis and facing come from the posed frames, not the rest pose (Rokoko's rest pose lies
along +X; FAIR and MakeHuman soft1 files are Z-up). Everything is vectorised over frames.
Hand-written: no library retargets by bone directions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import percentile_filter, uniform_filter1d
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData
from sheetanim.motion._bvh_kinematics import (
    forward_kinematics,
    quaternions_continuous,
    rest_world_positions,
)
from sheetanim.motion._joint_names import JointMapping, map_joint_names
from sheetanim.motion._motion import Motion
from sheetanim.skeleton import CANONICAL_JOINTS, Skeleton, canonical_skeleton

#: Canonical joints a source must provide before its motion can be retargeted.
REQUIRED_JOINTS: tuple[str, ...] = (
    "pelvis", "neck", "head",
    "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist",
    "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle",
)
# Bend sine below which a limb counts as straight and its bend plane as unreliable, and above
# which the bend plane is trusted fully; in between the two twists are blended.
_STRAIGHT, _BENT = 0.05, 0.2
# Added to both where the bend normal opposes the untwisted frame's (looks like hyperextension).
_OPPOSED_STRAIGHT, _OPPOSED_BENT = 0.35, 0.5
# Fraction of frames whose lowest foot point may lie below the ground (tracking noise).
_GROUND_PERCENTILE = 5.0
# Span over which the ground level may drift (capture floors drift; jumps are shorter).
_GROUND_WINDOW_S = 1.5
# A rest-pose direction further than this from what the posed frames say (median) is wrong.
_PLAUSIBLE_DEG = 45.0
_LEG_JOINTS = ("left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle")
_AXES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0),
         "+z": (0, 0, 1), "-z": (0, 0, -1)}
_HINGES = {"left_shoulder": "left_elbow", "right_shoulder": "right_elbow",
           "left_elbow": "left_elbow", "right_elbow": "right_elbow",
           "left_hip": "left_knee", "right_hip": "right_knee",
           "left_knee": "left_knee", "right_knee": "right_knee"}


@dataclass(frozen=True, eq=False)
class Retargeted:
    """Source motion carried over to the canonical skeleton.

    Parameters
    ----------
    motion : Motion
        The motion on the template skeleton, with the template's bone lengths.
    mapping : JointMapping
        Which source joint played each canonical joint.
    up_axis : str
        Source file axis found to point up, e.g. ``'+y'`` or ``'+z'``.
    unit_scale_guess : float
        Metres per file unit, guessed by assuming an adult's thigh + shin length.
    source_names : tuple of str
        The source joints, ``J_src`` of them, in file order.
    source_positions : (F, J_src, 3) float64
        Source joint positions in canonical axes (Y up, facing +Z), metres by
        ``unit_scale_guess``, frame 0's pelvis over the origin and feet on ``y = 0``.
    file_to_canonical : (3, 3) float64
        Rotation taking file-axis vectors to canonical axes.
    """

    motion: Motion
    mapping: JointMapping
    up_axis: str
    unit_scale_guess: float
    source_names: tuple[str, ...]
    source_positions: np.ndarray
    file_to_canonical: np.ndarray


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, norm, out=np.zeros_like(v), where=norm > 1e-12)


def _shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(F, 3, 3) rotations taking unit vectors ``a`` onto ``b`` (F, 3), about ``a x b``."""
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=-1)
    cos = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    angle = np.arctan2(sin, cos)
    axis = _unit(axis)
    # Opposite vectors: turn about any axis perpendicular to a.
    opposite = (sin < 1e-9) & (cos < 0)
    if np.any(opposite):
        helper = np.where(np.abs(a[opposite, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        axis[opposite] = _unit(np.cross(a[opposite], helper))
    return Rotation.from_rotvec(axis * angle[:, None]).as_matrix()


def _twist(world: np.ndarray, bone: np.ndarray, rest_secondary: np.ndarray,
           secondary: np.ndarray, bend: np.ndarray | None = None) -> np.ndarray:
    """Turn ``world`` about ``bone`` so its secondary axis meets ``secondary``.

    Turn ``world`` about the unit ``bone`` (F, 3) so its ``rest_secondary`` meets ``secondary``
    projected off the bone.

    With ``bend`` (F,), the sine of a hinge's bend, ``secondary`` is that hinge's bend normal,
    unreliable near straight: the turn is then weighted down to nothing, and more so where the
    normal opposes the untwisted frame's (a knee or elbow passing straight into slight
    hyperextension flips its normal, which must not flip the limb).
    """
    current = np.einsum("fij,j->fi", world, rest_secondary)
    current = _unit(current - np.sum(current * bone, -1, keepdims=True) * bone)
    wanted = secondary - np.sum(secondary * bone, -1, keepdims=True) * bone
    usable = np.linalg.norm(wanted, axis=-1) > 1e-9
    wanted = _unit(wanted)
    cos = np.sum(current * wanted, -1)
    angle = np.where(usable, np.arctan2(np.sum(bone * np.cross(current, wanted), -1), cos), 0.0)
    if bend is not None:
        opposed = (1.0 - cos) / 2.0
        straight = _STRAIGHT + _OPPOSED_STRAIGHT * opposed
        bent = _BENT + _OPPOSED_BENT * opposed
        weight = np.clip((bend - straight) / (bent - straight), 0.0, 1.0)
        angle = _continuous_twist(angle, weight) * weight
    return Rotation.from_rotvec(bone * angle[:, None]).as_matrix() @ world


def _continuous_twist(angle: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Twist angles (F,) unwrapped over time within each run of frames with ``weight > 0``.

    A part-weighted angle jumps where the full angle wraps at +-pi (a bend plane flipping as a
    limb passes straight); unwrapped, it turns smoothly the long way instead. Each run starts
    within +-pi, which costs nothing: the frame before it has zero weight.
    """
    out = angle.copy()
    moving = weight > 0
    if not np.any(moving):
        return out
    run = np.cumsum(~moving)[moving]
    unwrapped = np.unwrap(angle[moving])
    _, first, which = np.unique(run, return_index=True, return_inverse=True)
    out[moving] = unwrapped - 2 * np.pi * np.round(unwrapped[first] / (2 * np.pi))[which]
    return out


def _hinge_normal(skeleton: Skeleton, joint: int) -> np.ndarray:
    """Rest normal of the plane a hinge joint bends in (upper bone x bent lower bone).

    The flexion axis is the local axis with the widest range of motion, turned to its
    larger limit.
    """
    child = int(skeleton.primary_child[joint])
    span = skeleton.upper_limits[joint] - skeleton.lower_limits[joint]
    axis = int(np.argmax(span))
    low, high = skeleton.lower_limits[joint, axis], skeleton.upper_limits[joint, axis]
    angle = high if abs(high) >= abs(low) else low
    rotvec = np.zeros(3)
    rotvec[axis] = angle
    upper = skeleton.offsets[joint]
    lower = Rotation.from_rotvec(rotvec).apply(skeleton.offsets[child])
    return _unit(np.cross(upper, lower))


def _axes(points: dict[str, np.ndarray]) -> tuple[np.ndarray, str]:
    """File-to-canonical rotation and up-axis name from the posed frames.

    Up is the file axis nearest the median pelvis-to-head direction; forward is the median
    over frames of (left minus right hip and shoulder) x up, flattened onto the ground.
    """
    trunk = np.median(_unit(points["head"] - points["pelvis"]), axis=0)
    up_name = max(_AXES, key=lambda k: float(np.dot(_AXES[k], trunk)))
    up = np.array(_AXES[up_name], dtype=np.float64)
    left = _unit(points["left_hip"] - points["right_hip"]) \
        + _unit(points["left_shoulder"] - points["right_shoulder"])
    forward = np.cross(left, up)
    forward = _unit(forward - (forward @ up)[:, None] * up)
    forward = np.median(forward, axis=0)
    forward = forward - (forward @ up) * up
    if np.linalg.norm(forward) < 1e-9:
        raise InputError("cannot tell which way the source faces: its hips and shoulders "
                         "have no consistent left-right direction", argument="source")
    forward = forward / np.linalg.norm(forward)
    return np.stack([np.cross(up, forward), up, forward]), up_name


def _carried(world_rot: np.ndarray, local: np.ndarray) -> np.ndarray:
    """(F, 3) world directions of a fixed joint-local vector (3,) under rotations (F, 3, 3)."""
    return np.einsum("fij,j->fi", world_rot, local)


def _joint_direction(world_rot: np.ndarray, local: np.ndarray, reference: np.ndarray
                     ) -> np.ndarray:
    """A joint-local direction the posed frames agree with.

    ``local`` comes from the rest pose; rigs whose rest offsets disagree with their own
    rotations (Rokoko's head End Site lies along the rest +X while its rotations hold the head
    upright along +Y) give world directions far from the ``reference`` (F, 3) they should
    follow. Then the median of ``reference`` in the joint's local frame is used instead,
    taking the joint to follow its reference on average over the clip.
    """
    carried = _unit(_carried(world_rot, local))
    reference = _unit(reference)
    if np.median(np.sum(carried * reference, -1)) >= np.cos(np.radians(_PLAUSIBLE_DEG)):
        return local
    in_joint = np.einsum("fji,fj->fi", world_rot, reference)
    return _unit(np.median(in_joint, axis=0)) * np.linalg.norm(local)


def _source_points(source: BvhData, mapping: JointMapping, world_rot: np.ndarray,
                   positions: np.ndarray, rest: np.ndarray) -> dict[str, np.ndarray]:
    """(F, 3) source point, file axes and units, of each canonical joint the source has.

    End joints the source lacks come from the End Site of the joint before them, else (hands,
    head top) by continuing that joint's incoming rest bone with its own rotation; either
    is checked against the incoming bone (:func:`_joint_direction`).
    """
    index = {name: j for j, name in enumerate(source.names)}
    points = {k: positions[:, index[v]] for k, v in mapping.mapping.items()}
    for end, before in (("head_top", "head"), ("left_hand", "left_wrist"),
                        ("right_hand", "right_wrist"), ("left_toe", "left_ankle"),
                        ("right_toe", "right_ankle")):
        if end in points or before not in mapping.mapping:
            continue
        j = index[mapping.mapping[before]]
        parent = int(source.parents[j])
        has_end = bool(source.has_end_site[j]) and np.linalg.norm(source.end_sites[j]) > 0
        if end.endswith("toe"):
            if not has_end:
                continue  # no way to guess which way a foot points
            offset = source.end_sites[j]
        elif parent < 0:
            continue
        else:
            offset = source.end_sites[j] if has_end else rest[j] - rest[parent]
            incoming = positions[:, j] - positions[:, parent]
            offset = _joint_direction(world_rot[:, j], offset, incoming)
        points[end] = positions[:, j] + _carried(world_rot[:, j], offset)
    return points


def _legs(rest: np.ndarray, joints: list[int]) -> float:
    """Summed thigh and shin lengths of both legs; ``joints`` in :data:`_LEG_JOINTS` order."""
    hip, knee, ankle = rest[joints[0::3]], rest[joints[1::3]], rest[joints[2::3]]
    return float(np.linalg.norm(knee - hip, axis=1).sum()
                 + np.linalg.norm(ankle - knee, axis=1).sum())


def _chain_target(skeleton: Skeleton, joint: int, points: dict[str, np.ndarray]) -> int | None:
    """The first joint down ``joint``'s primary chain with a source point."""
    child = int(skeleton.primary_child[joint])
    while child >= 0:
        if skeleton.names[child] in points:
            return child
        child = int(skeleton.primary_child[child])
    return None


def _check(source: BvhData, skeleton: Skeleton, mapping: JointMapping) -> None:
    if not isinstance(skeleton, Skeleton) or tuple(skeleton.names) != CANONICAL_JOINTS:
        raise InputError("expected a skeleton with the canonical joints in canonical order",
                         argument="skeleton")
    lacking = [k for k in REQUIRED_JOINTS if k not in mapping.mapping]
    if lacking:
        raise InputError(f"no source joint found for {', '.join(lacking)}; pass a joint mapping "
                         "that names them", argument="mapping", path=source.path)
    unknown = [v for v in mapping.mapping.values() if v not in source.names]
    if unknown:
        raise InputError(f"joints {', '.join(unknown)} are not in the source",
                         argument="mapping", path=source.path)


def world_rotations_from_points(skeleton: Skeleton, points: dict[str, np.ndarray],
                                lateral: dict[str, np.ndarray], frames: int) -> np.ndarray:
    """(F, J, 3, 3) world rotation of each template joint, top-down over the hierarchy.

    ``points`` are the source points (canonical axes) of the canonical joints, ``lateral``
    the left-pointing twist references of the trunk joints.
    """
    n = len(skeleton)
    world = np.empty((frames, n, 3, 3))
    rest = skeleton.rest_positions
    hips = [skeleton.index("left_hip"), skeleton.index("right_hip")]
    hip_centre_rest = rest[hips].mean(axis=0)
    hip_centre = 0.5 * (points["left_hip"] + points["right_hip"])
    x_axis = np.array([1.0, 0.0, 0.0])
    for j, name in enumerate(skeleton.names):
        p = int(skeleton.parents[j])
        parent_world = np.broadcast_to(np.eye(3), (frames, 3, 3)) if p < 0 else world[:, p]
        target = _chain_target(skeleton, j, points)
        if name not in points or target is None:
            world[:, j] = parent_world
            continue
        start_rest, start = rest[j], points[name]
        if p < 0:
            # The pelvis bone runs from the hip centre: where a source keeps its root (MakeHuman
            # puts it at the front of the pelvis) says nothing about how the pelvis tilts.
            start_rest, start = hip_centre_rest, hip_centre
        rest_bone = _unit(rest[target] - start_rest)
        bone = _unit(points[skeleton.names[target]] - start)
        degenerate = np.linalg.norm(bone, axis=-1) < 0.5
        current = np.einsum("fij,j->fi", parent_world, rest_bone)
        bone = np.where(degenerate[:, None], current, bone)
        rot = _shortest_arc(current, bone) @ parent_world
        if name in lateral:
            rot = _twist(rot, bone, x_axis, lateral[name])
        elif name in _HINGES:
            hinge = skeleton.index(_HINGES[name])
            a, b = skeleton.names[hinge], skeleton.names[int(skeleton.primary_child[hinge])]
            grand = skeleton.names[int(skeleton.parents[hinge])]
            if b in points:
                upper = _unit(points[a] - points[grand])
                lower = _unit(points[b] - points[a])
                normal = np.cross(upper, lower)
                rot = _twist(rot, bone, _hinge_normal(skeleton, hinge), normal,
                             np.linalg.norm(normal, axis=-1))
        world[:, j] = rot

    return world


def ground_level(lowest_foot: np.ndarray, fps: float) -> np.ndarray:
    """Height of the ground under the feet per frame, robust to jumps and floor drift.

    A low running percentile over a window longer than any jump follows a floor that drifts
    (Rokoko captures float by tens of centimetres for seconds) while jumps stay in the air;
    a running mean over half the window then removes its steps.

    Parameters
    ----------
    lowest_foot : (F,) float64
        Height of the lowest foot point per frame.
    fps : float

    Returns
    -------
    (F,) float64
    """
    window = max(1, int(round(_GROUND_WINDOW_S * fps)))
    if window >= len(lowest_foot):
        return np.full(len(lowest_foot), np.percentile(lowest_foot, _GROUND_PERCENTILE))
    low = percentile_filter(lowest_foot, _GROUND_PERCENTILE, size=window, mode="nearest")
    return uniform_filter1d(low, size=max(1, window // 2), mode="nearest")


def retarget(
    source: BvhData,
    skeleton: Skeleton | None = None,
    mapping: JointMapping | None = None,
) -> Retargeted:
    """Carry a BVH motion over to the canonical skeleton.

    Parameters
    ----------
    source : BvhData
        Any humanoid BVH motion, any up axis, units and rest pose.
    skeleton : Skeleton, optional
        Template with the canonical joints (default :func:`canonical_skeleton`); its bone
        lengths are kept.
    mapping : JointMapping, optional
        Default: :func:`map_joint_names` on the source hierarchy.

    Returns
    -------
    Retargeted
    """
    if not isinstance(source, BvhData):
        raise InputError(f"expected BvhData, got {type(source).__name__}", argument="source")
    skeleton = canonical_skeleton() if skeleton is None else skeleton
    if mapping is None:
        mapping = map_joint_names(source.names, source.parents, offsets=source.offsets)
    _check(source, skeleton, mapping)
    world_rot, positions = forward_kinematics(source)
    index = {name: j for j, name in enumerate(source.names)}
    rest_src = rest_world_positions(source)
    points = _source_points(source, mapping, world_rot, positions, rest_src)
    axes, up_name = _axes(points)
    points = {k: v @ axes.T for k, v in points.items()}
    frames = source.frames

    hips_left = _unit(points["left_hip"] - points["right_hip"])
    shoulders_left = _unit(points["left_shoulder"] - points["right_shoulder"])
    # The head turns by its own rotation; its left in its own frame comes from the rest pose
    # where that agrees with the posed shoulders.
    head_rot = world_rot[:, index[mapping.mapping["head"]]]
    rest_left = _unit(rest_src[index[mapping.mapping["left_shoulder"]]]
                      - rest_src[index[mapping.mapping["right_shoulder"]]])
    rest_left = _joint_direction(head_rot, rest_left, shoulders_left @ axes)
    head_left = _carried(head_rot, rest_left) @ axes.T
    lateral = {"pelvis": hips_left, "spine": _unit(hips_left + shoulders_left),
               "chest": shoulders_left, "neck": _unit(shoulders_left + _unit(head_left)),
               "head": head_left}

    world = world_rotations_from_points(skeleton, points, lateral, frames)
    n = len(skeleton)
    rest = skeleton.rest_positions
    hips = [skeleton.index("left_hip"), skeleton.index("right_hip")]
    hip_centre_rest = rest[hips].mean(axis=0)
    hip_centre = 0.5 * (points["left_hip"] + points["right_hip"])
    local = world.copy()
    for j in range(1, n):
        local[:, j] = np.swapaxes(world[:, skeleton.parents[j]], -1, -2) @ world[:, j]
    quats = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_quat().reshape(frames, n, 4)
    quats = quaternions_continuous(quats)

    source_legs = _legs(rest_src, [index[mapping.mapping[k]] for k in _LEG_JOINTS])
    template_legs = _legs(rest, [skeleton.index(k) for k in _LEG_JOINTS])
    if source_legs <= 0:
        raise InputError("the source legs have zero length", argument="source", path=source.path)
    scale = template_legs / source_legs
    # The root follows the source hip centre, so the template's hips land on the source's.
    root = hip_centre * scale + np.einsum("fij,j->fi", world[:, 0], rest[0] - hip_centre_rest)
    root[:, [0, 2]] -= root[0, [0, 2]]
    feet = [skeleton.index(k) for k in ("left_ankle", "left_toe", "right_ankle", "right_toe")]
    _, canonical_positions = skeleton.forward_kinematics(quats, root)
    root[:, 1] += rest[feet, 1].min() - ground_level(
        canonical_positions[:, feet, 1].min(axis=1), source.fps)

    # The unit guess takes the source for an adult of the canonical skeleton's build.
    canonical = canonical_skeleton()
    unit = _legs(canonical.rest_positions, [canonical.index(k) for k in _LEG_JOINTS]) / source_legs
    src = (positions @ axes.T) * unit
    src_feet = [index[mapping.mapping[k]] for k in ("left_ankle", "right_ankle")]
    src_feet += [index[mapping.mapping[k]] for k in ("left_toe", "right_toe")
                 if k in mapping.mapping]
    src[..., 1] -= np.percentile(src[:, src_feet, 1].min(axis=1), _GROUND_PERCENTILE)
    src[..., [0, 2]] -= src[0, index[mapping.mapping["pelvis"]], [0, 2]]
    src.setflags(write=False)
    axes.setflags(write=False)
    motion = Motion(skeleton, quats, root, source.fps)
    return Retargeted(motion=motion, mapping=mapping, up_axis=up_name,
                      unit_scale_guess=float(unit), source_names=source.names,
                      source_positions=src,
                      file_to_canonical=axes)
