"""Lifted key poses into a motion of the canonical skeleton (Mao et al., section 5).

Each key pose's joint rotations come from its 3D joint points as a BVH's would
(:func:`~sheetanim.motion._retarget.world_rotations_from_points`) and are interpolated by a
smooth cubic spline of rotations (scipy's ``RotationSpline``) or by slerp. Timing is one
*progress* curve from 0 (first key) to 1 (last key): key ``k`` of ``K`` sits at progress
``k / (K - 1)`` and the root runs along the motion path (when there is one) at the same
progress, so drawing the path slowly where the figure should move slowly (acting it out)
times both. Progress comes from the key times (by default one key a second), the path's
drawing time stamps, or a drawn timing curve. Without a path the root follows the pelvis as
drawn. Keys whose feet end within a tolerance above the ground (the lowest foot of all keys)
are snapped down onto it.

World frame: the drawing's camera frame, metres, y up, z toward the viewer.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline

from sheetanim.errors import InputError
from sheetanim.motion._bvh_kinematics import quaternions_continuous
from sheetanim.motion._motion import Motion
from sheetanim.motion._resample import slerp
from sheetanim.motion._stick_lifting import LiftedPose
from sheetanim.motion._stick_ranges import stick_world_rotations
from sheetanim.skeleton import CANONICAL_JOINTS, Skeleton, canonical_skeleton

#: Feet within this height above the ground, metres, are snapped onto it.
GROUND_TOLERANCE = 0.05
_FEET = ("left_ankle", "left_toe", "right_ankle", "right_toe")
_INTERPOLATIONS = ("spline", "slerp")


def _curve(points: object, argument: str, columns: int = 2) -> np.ndarray:
    array = np.asarray(points, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != columns or len(array) < 2 \
            or not np.all(np.isfinite(array)):
        raise InputError(f"expected (m >= 2, {columns}) finite values, got shape "
                         f"{array.shape}", argument=argument)
    return array


def _arc_fraction(path: np.ndarray) -> np.ndarray:
    """(P,) arc length along ``path`` (P, 2) as a share of its whole."""
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    total = steps.sum()
    if total <= 0:
        raise InputError("the motion path has no length", argument="path")
    return np.concatenate([[0.0], np.cumsum(steps)]) / total


def progress_from_drawing(path: np.ndarray, stamps: np.ndarray) -> np.ndarray:
    """(P, 2) timing curve (seconds, progress) of a path drawn with time stamps.

    Parameters
    ----------
    path : (P, 2) float64
        The path's points, any units.
    stamps : (P,) float64
        When each point was drawn, seconds, non-decreasing.

    Returns
    -------
    (P, 2) float64
        Time from the first point, and the share of the path's length drawn by then.
    """
    path = _curve(path, "path")
    stamps = np.asarray(stamps, dtype=np.float64)
    if stamps.shape != (len(path),) or not np.all(np.isfinite(stamps)) \
            or np.any(np.diff(stamps) < 0) or stamps[-1] <= stamps[0]:
        raise InputError(f"expected {len(path)} non-decreasing time stamps spanning some time",
                         argument="path_stamps")
    return np.column_stack([stamps - stamps[0], _arc_fraction(path)])


def key_times(count: int, *, times: Sequence[float] | None = None, keys_every: float = 1.0,
              timing: np.ndarray | None = None) -> np.ndarray:
    """(count,) seconds of each key: given, from a timing curve, or every ``keys_every``.

    Parameters
    ----------
    count : int
        Number of keys.
    times : sequence of float, optional
        The times themselves, strictly increasing from 0 or later.
    keys_every : float
        Seconds between keys when neither ``times`` nor ``timing`` is given.
    timing : (m, 2) float64, optional
        A timing curve (seconds, progress 0 to 1), non-decreasing in both; key ``k`` is at
        the first time progress reaches ``k / (count - 1)``.
    """
    if times is not None:
        out = np.asarray(times, dtype=np.float64)
        if out.shape != (count,) or not np.all(np.isfinite(out)) or out[0] < 0 \
                or np.any(np.diff(out) <= 0):
            raise InputError(f"expected {count} strictly increasing times from 0",
                             argument="times")
        return out
    if timing is not None:
        curve = _timing(timing)
        wanted = np.linspace(0.0, 1.0, count) if count > 1 else np.zeros(1)
        out = np.array([curve[np.searchsorted(curve[:, 1], w - 1e-12), 0] for w in wanted])
        if count > 1 and np.any(np.diff(out) <= 0):
            raise InputError("the timing curve reaches two keys at one time; draw it over "
                             "more time", argument="timing")
        return out
    if not (np.isfinite(keys_every) and keys_every > 0):
        raise InputError(f"expected a positive key spacing, got {keys_every!r}",
                         argument="keys_every")
    return np.arange(count) * float(keys_every)


def _timing(timing: np.ndarray) -> np.ndarray:
    curve = _curve(timing, "timing").copy()
    if np.any(np.diff(curve, axis=0) < 0) or curve[-1, 1] <= curve[0, 1]:
        raise InputError("expected a timing curve non-decreasing in time and progress",
                         argument="timing")
    curve[:, 1] = (curve[:, 1] - curve[0, 1]) / (curve[-1, 1] - curve[0, 1])
    curve[:, 0] -= curve[0, 0]
    return curve


def _key_rotations(skeleton: Skeleton, poses: Sequence[LiftedPose]) -> np.ndarray:
    """(K, J, 4) local rotations of each key pose's joints."""
    names = poses[0].names
    if any(p.names != names for p in poses):
        raise InputError("expected key poses drawing the same joints", argument="poses")
    points = {n: np.stack([p.positions[i] for p in poses]) for i, n in enumerate(names)}
    world = stick_world_rotations(skeleton, points)
    local = world.copy()
    for j in range(1, len(skeleton)):
        local[:, j] = np.swapaxes(world[:, skeleton.parents[j]], -1, -2) @ world[:, j]
    quats = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_quat()
    return quaternions_continuous(quats.reshape(len(poses), len(skeleton), 4))


def _interpolate_rotations(times: np.ndarray, keys: np.ndarray, t: np.ndarray,
                           interpolation: str) -> np.ndarray:
    """(F, J, 4) rotations at ``t`` (F,) between key rotations (K, J, 4) at ``times``."""
    if len(times) == 1:
        return np.broadcast_to(keys[0], (len(t),) + keys.shape[1:]).copy()
    t = np.clip(t, times[0], times[-1])
    if interpolation == "slerp":
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        u = (t - times[i]) / (times[i + 1] - times[i])
        return slerp(keys[i], keys[i + 1], np.broadcast_to(u[:, None], (len(t), keys.shape[1])))
    out = np.empty((len(t),) + keys.shape[1:])
    for j in range(keys.shape[1]):
        out[:, j] = RotationSpline(times, Rotation.from_quat(keys[:, j]))(t).as_quat()
    return out


def _root_track(poses: Sequence[LiftedPose], times: np.ndarray, t: np.ndarray,
                path: np.ndarray | None, progress: np.ndarray) -> np.ndarray:
    """(F, 3) root offsets in the drawing plane: along the path, else the drawn pelvis."""
    scale = poses[0].pixels_per_metre
    if path is not None:
        fraction = _arc_fraction(path)
        xy = np.column_stack([np.interp(progress, fraction, path[:, c]) for c in (0, 1)])
        xy = (xy - path[0]) / scale
    else:
        drawn = np.stack([(p.origin - poses[0].origin) / scale for p in poses])
        if len(poses) == 1:
            xy = np.broadcast_to(drawn[0], (len(t), 2))
        else:
            from scipy.interpolate import CubicSpline  # 0.2-0.4 s to import: only here

            xy = CubicSpline(times, drawn, bc_type="clamped")(np.clip(t, times[0], times[-1]))
    return np.column_stack([xy[:, 0], -xy[:, 1], np.zeros(len(t))])


def _progress(times: np.ndarray, t: np.ndarray, timing: np.ndarray | None) -> np.ndarray:
    """(F,) share of the way from the first key to the last at each time ``t``."""
    if timing is not None:
        curve = _timing(timing)
        return np.interp(t, curve[:, 0], curve[:, 1])
    if len(times) == 1:
        return np.zeros(len(t))
    return np.interp(t, times, np.linspace(0.0, 1.0, len(times)))


def _grounded(skeleton: Skeleton, rotations: np.ndarray, root: np.ndarray,
              key_frames: np.ndarray, tolerance: float) -> np.ndarray:
    """``root`` (F, 3) raised so the lowest key foot stands on the ground, keys near it snapped.

    Each key's snap (its foot's height above the ground, where within ``tolerance``) is
    spread over the frames between keys by linear interpolation.
    """
    feet = [skeleton.index(n) for n in _FEET if n in skeleton.names]
    _, positions = skeleton.forward_kinematics(rotations[key_frames], root[key_frames])
    lowest = positions[:, feet, 1].min(axis=1)
    ground = skeleton.rest_positions[feet, 1].min()
    lift = ground - lowest.min()
    above = lowest + lift - ground
    snap = np.where(above <= tolerance, above, 0.0)
    frames = np.arange(len(root))
    out = root.copy()
    out[:, 1] += lift - np.interp(frames, key_frames, snap)
    return out


def key_poses_motion(
    poses: Sequence[LiftedPose],
    times: Sequence[float] | None = None,
    *,
    keys_every: float = 1.0,
    fps: float = 30.0,
    path: np.ndarray | None = None,
    path_stamps: np.ndarray | None = None,
    timing: np.ndarray | None = None,
    ground_tolerance: float = GROUND_TOLERANCE,
    interpolation: str = "spline",
    skeleton: Skeleton | None = None,
) -> Motion:
    """An animation through key poses.

    Parameters
    ----------
    poses : sequence of LiftedPose
        The key poses in time order, all drawing the same joints.
    times : sequence of float, optional
        Seconds of each key (strictly increasing from 0 or later).
    keys_every : float
        Seconds between keys when no other timing is given.
    fps : float
        Frames per second of the motion.
    path : (P, 2) float64, optional
        The motion path in the drawing, pixels (x right, y down): the root moves along it,
        from its first point, at the motion's progress.
    path_stamps : (P,) float64, optional
        When each path point was drawn, seconds: the timing acted out
        (:func:`progress_from_drawing`), used unless ``times`` or ``timing`` is given.
    timing : (m, 2) float64, optional
        A timing curve (seconds, progress 0 to 1) for the keys and the path.
    ground_tolerance : float
        Keys whose lowest foot is within this height above the ground are snapped onto it.
    interpolation : {'spline', 'slerp'}
        Rotations by a smooth cubic rotation spline or by piecewise slerp.
    skeleton : Skeleton, optional
        A skeleton with the canonical joints (default :func:`canonical_skeleton`).

    Returns
    -------
    Motion
        From time 0 to the last key, ``round(last * fps) + 1`` frames; the root is the
        pelvis, feet on the ground at the template's rest foot height.
    """
    poses = tuple(poses)
    if not poses or not all(isinstance(p, LiftedPose) for p in poses):
        raise InputError("expected at least one LiftedPose", argument="poses")
    if interpolation not in _INTERPOLATIONS:
        raise InputError(f"expected one of {_INTERPOLATIONS}, got {interpolation!r}",
                         argument="interpolation")
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"expected a positive frame rate, got {fps!r}", argument="fps")
    skeleton = canonical_skeleton() if skeleton is None else skeleton
    if tuple(skeleton.names) != CANONICAL_JOINTS:
        raise InputError("expected a skeleton with the canonical joints", argument="skeleton")
    path = None if path is None else _curve(path, "path")
    if path_stamps is not None and path is None:
        raise InputError("time stamps need the path they time", argument="path_stamps")
    if path_stamps is not None and times is None and timing is None:
        timing = progress_from_drawing(path, path_stamps)
    times_k = key_times(len(poses), times=times, keys_every=keys_every, timing=timing)
    frames = int(round(times_k[-1] * fps)) + 1
    t = np.arange(frames) / fps
    keys = _key_rotations(skeleton, poses)
    rotations = _interpolate_rotations(times_k, keys, t, interpolation)
    root = _root_track(poses, times_k, t, path, _progress(times_k, t, timing))
    root += skeleton.rest_positions[0] * [0.0, 1.0, 0.0]
    key_frames = np.minimum(np.round(times_k * fps).astype(np.int64), frames - 1)
    root = _grounded(skeleton, rotations, root, key_frames, ground_tolerance)
    return Motion(skeleton, quaternions_continuous(rotations), root, fps)
