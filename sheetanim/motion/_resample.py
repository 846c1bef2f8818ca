"""A motion at another frame rate: joint rotations slerped, the root moved linearly.

Animators work at 24 (12 on twos), 25 or 30 frames a second, game engines at 30 or 60;
motion capture comes at 60, 100 or 120. :func:`resample` samples a motion at a new rate over
the same duration (a clip of ``F`` frames at rate ``r`` lasts ``F / r`` seconds, each frame
shown for ``1 / r``), and :func:`common_rate` picks the usual rate nearest a BVH's.
"""

from __future__ import annotations

import numpy as np

from sheetanim.errors import InputError
from sheetanim.motion._motion import Motion

#: Output rates of film (24), PAL video (25), NTSC video (30) and games (60).
COMMON_RATES = (24.0, 25.0, 30.0, 60.0)
#: Rates this close (relative) count as equal: a BVH's frame time written as 0.0333333 is
#: 30 fps, relabelled rather than interpolated.
SAME_RATE = 1e-3


def common_rate(fps: float) -> float:
    """The rate of :data:`COMMON_RATES` nearest ``fps`` (by ratio: 120 -> 60, 29.99997 -> 30)."""
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"expected a positive frame rate, got {fps!r}", argument="fps")
    rates = np.asarray(COMMON_RATES)
    return float(rates[np.argmin(np.abs(np.log(rates / fps)))])


def slerp(q0: np.ndarray, q1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit quaternions, the shorter way round.

    Parameters
    ----------
    q0, q1 : (..., 4) float64
        Unit quaternions (any component order; both the same).
    t : (...) float64
        0 gives ``q0``, 1 gives ``q1``; broadcast against the quaternions' leading axes.

    Returns
    -------
    (..., 4) float64
        Unit quaternions.
    """
    t = np.asarray(t, np.float64)[..., None]
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0.0, -q1, q1)  # q and -q are one rotation: take the short arc
    dot = np.clip(np.abs(dot), 0.0, 1.0)
    angle = np.arccos(dot)
    sin = np.sin(angle)
    near = sin < 1e-6  # nearly equal: linear is exact to rounding there
    safe = np.where(near, 1.0, sin)
    w0 = np.where(near, 1.0 - t, np.sin((1.0 - t) * angle) / safe)
    w1 = np.where(near, t, np.sin(t * angle) / safe)
    out = w0 * q0 + w1 * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def resample(motion: Motion, fps: float) -> Motion:
    """``motion`` sampled at ``fps`` over the same duration.

    Frame ``k`` of the result is the pose at ``k / fps`` seconds: joint rotations slerped
    between the two nearest source frames, the root position interpolated linearly; times
    past the last source frame hold it. ``round(F * fps / motion.fps)`` frames (at least
    one). A rate within :data:`SAME_RATE` of the motion's relabels it without
    interpolating.

    Parameters
    ----------
    motion : Motion
    fps : float
        Output frames per second.

    Returns
    -------
    Motion
        At ``fps``.
    """
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"expected a positive frame rate, got {fps!r}", argument="--fps")
    fps = float(fps)
    if abs(fps - motion.fps) <= SAME_RATE * fps:
        return Motion(motion.skeleton, motion.rotations, motion.root_positions, fps)
    count = max(1, int(round(motion.frames * fps / motion.fps)))
    source = np.arange(count) * (motion.fps / fps)  # output frames in source frames
    source = np.minimum(source, motion.frames - 1)
    i0 = np.floor(source).astype(np.int64)
    i1 = np.minimum(i0 + 1, motion.frames - 1)
    t = source - i0
    rotations = slerp(motion.rotations[i0], motion.rotations[i1], t[:, None])
    root = (motion.root_positions[i0] * (1.0 - t[:, None])
            + motion.root_positions[i1] * t[:, None])
    return Motion(motion.skeleton, rotations, root, fps)
