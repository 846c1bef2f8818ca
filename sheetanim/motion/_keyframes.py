"""Key poses and their smooth interpolation into a motion.

A key pose gives joint angles as intrinsic 'XYZ' Euler angles in degrees (the convention of the
skeleton's ranges of motion) and a root offset. Angles are interpolated with cubic splines,
periodic for loops, so cycles join without a kink at the seam.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.motion._motion import Motion
from sheetanim.skeleton import Skeleton


@dataclass(frozen=True)
class KeyPose:
    """One key pose.

    Parameters
    ----------
    time : float
        Seconds from the start of the clip.
    angles : mapping of str to (3,) float
        Joint name -> intrinsic 'XYZ' Euler angles, degrees. Joints not named keep the rest
        orientation at this key.
    root_offset : (3,) float
        Root displacement from its rest position, metres (x, y, z).
    """

    time: float
    angles: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    root_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


def mirror_angles(angles: Mapping[str, Sequence[float]]) -> dict[str, tuple[float, float, float]]:
    """Swap left and right, mirroring angles across the character's sagittal (YZ) plane.

    A reflection x -> -x keeps rotations about X and negates those about Y and Z.
    """
    out = {}
    for name, (x, y, z) in angles.items():
        if name.startswith("left_"):
            name = "right_" + name[5:]
        elif name.startswith("right_"):
            name = "left_" + name[6:]
        out[name] = (x, -y, -z)
    return out


def interpolate_keyframes(
    skeleton: Skeleton,
    keys: Sequence[KeyPose],
    *,
    fps: float,
    duration: float,
    loop: bool,
) -> Motion:
    """Sample key poses at ``fps`` with cubic-spline interpolation.

    Parameters
    ----------
    skeleton : Skeleton
    keys : sequence of KeyPose
        At least two, at strictly increasing times in ``[0, duration)`` (``[0, duration]``
        when not looping).
    fps : float
    duration : float
        Clip length in seconds. A loop's frame ``duration * fps`` would equal frame 0, so it
        is not emitted.
    loop : bool
        Periodic interpolation (the pose at ``duration`` equals the pose at 0).

    Returns
    -------
    Motion
        ``round(duration * fps)`` frames (one more when not looping).
    """
    if len(keys) < 2:
        raise InputError("expected at least two key poses", argument="keys")
    times = np.array([k.time for k in keys], dtype=np.float64)
    if np.any(np.diff(times) <= 0) or times[0] < 0 or times[-1] > duration:
        raise InputError("expected strictly increasing key times within the clip", argument="keys")
    if loop and times[-1] >= duration:
        raise InputError("a loop's last key must come before its duration", argument="keys")
    for key in keys:
        for name in key.angles:
            skeleton.index(name)
    names = skeleton.names
    angle_keys = np.zeros((len(keys), len(names), 3))
    for i, key in enumerate(keys):
        for name, value in key.angles.items():
            angle_keys[i, names.index(name)] = value
    root_keys = np.array([k.root_offset for k in keys], dtype=np.float64)
    frames = int(round(duration * fps)) + (0 if loop else 1)
    t = np.arange(frames) / fps
    if loop:
        # The periodic spline needs the first key repeated one period later.
        times = np.append(times, times[0] + duration)
        angle_keys = np.concatenate([angle_keys, angle_keys[:1]])
        root_keys = np.concatenate([root_keys, root_keys[:1]])
        t = times[0] + np.mod(t - times[0], duration)
        bc = "periodic"
    else:
        t = np.clip(t, times[0], times[-1])
        bc = "clamped"
    # Here, not at the top: scipy.interpolate (and the scipy.optimize it loads) takes 0.2-0.4 s
    # to import, and a render of a BVH file builds no spline.
    from scipy.interpolate import CubicSpline

    angles = CubicSpline(times, angle_keys.reshape(len(times), -1), bc_type=bc)(t)
    root = CubicSpline(times, root_keys, bc_type=bc)(t)
    quats = Rotation.from_euler("XYZ", angles.reshape(-1, 3), degrees=True).as_quat()
    return Motion(skeleton, quats.reshape(frames, len(names), 4),
                  skeleton.rest_positions[0] + root, fps)
