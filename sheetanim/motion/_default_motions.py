"""The bundled motions: walk, run, jump and dance cycles keyframed on the canonical skeleton.

These make every feature work on a fresh clone with no external data. Each is a loop: its last
frame leads smoothly into its first. Feet are planted by construction: the root height follows
the lowest foot, and the root advances by exactly what the stance foot moves back, so feet do
not slide.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sheetanim.errors import InputError
from sheetanim.motion._keyframes import KeyPose, interpolate_keyframes, mirror_angles
from sheetanim.motion._motion import Motion
from sheetanim.skeleton import Skeleton, canonical_skeleton

_FOOT_JOINTS = ("left_ankle", "left_toe", "right_ankle", "right_toe")


def _plant_feet(motion: Motion, *, flight: np.ndarray | None = None,
                travel: bool = True) -> Motion:
    """Put the lowest foot on the ground each frame and cancel stance-foot sliding.

    Parameters
    ----------
    motion : Motion
    flight : (F,) float64, optional
        Extra height above the ground per frame (airborne phases), metres.
    travel : bool
        Move the root forward by what the stance foot travels backward.
    """
    sk = motion.skeleton
    feet = [sk.index(n) for n in _FOOT_JOINTS]
    pos = motion.positions[:, feet]
    lift = pos[..., 1] - sk.rest_positions[feet, 1]  # (F, 4) height of each sole point
    root = np.array(motion.root_positions)
    lowest = np.argmin(lift, axis=1)
    root[:, 1] -= lift[np.arange(motion.frames), lowest]
    if flight is not None:
        root[:, 1] += flight
    if travel:
        rel_z = pos[..., 2] - motion.root_positions[:, None, 2]
        stance = lowest[:-1]
        step = rel_z[np.arange(1, motion.frames), stance] - rel_z[np.arange(motion.frames - 1),
                                                                 stance]
        root[1:, 2] += -np.cumsum(step)
    return Motion(sk, motion.rotations, root, motion.fps)


def _gait(skeleton: Skeleton, leg_keys: list[tuple[float, float, float, float]],
          arm_swing: float, elbow: float, lean: float, period: float, fps: float,
          twist: float) -> Motion:
    """A symmetric gait from the left leg's (phase, hip, knee, ankle) flexion keys."""
    table = np.array(sorted(leg_keys), dtype=np.float64)  # (k, 4)
    # The right leg runs half a cycle behind: key both legs at the union of their phases.
    phases = sorted(set(table[:, 0]) | {(p + 0.5) % 1.0 for p in table[:, 0]})
    wrapped_phase = np.concatenate([table[:, 0] - 1, table[:, 0], table[:, 0] + 1])
    wrapped = np.concatenate([table[:, 1:]] * 3)

    def leg_at(phase: float) -> dict[str, tuple[float, float, float]]:
        # Periodic linear lookup between the left leg's own keys.
        hip, knee, ankle = (float(np.interp(phase, wrapped_phase, wrapped[:, i]))
                            for i in range(3))
        return {"left_hip": (hip, 0.0, 0.0), "left_knee": (knee, 0.0, 0.0),
                "left_ankle": (ankle, 0.0, 0.0)}

    out = []
    for p in phases:
        angles = dict(leg_at(p))
        angles.update(mirror_angles(leg_at((p + 0.5) % 1.0)))
        swing = arm_swing * np.cos(2 * np.pi * p)
        angles["left_shoulder"] = (swing, 0.0, -75.0)
        angles["right_shoulder"] = (-swing, 0.0, 75.0)
        angles["left_elbow"] = (0.0, -elbow - 0.3 * abs(swing), 0.0)
        angles["right_elbow"] = (0.0, elbow + 0.3 * abs(swing), 0.0)
        angles["pelvis"] = (0.0, twist * np.cos(2 * np.pi * p), 0.0)
        angles["spine"] = (lean, -0.6 * twist * np.cos(2 * np.pi * p), 0.0)
        angles["chest"] = (0.0, -0.6 * twist * np.cos(2 * np.pi * p), 0.0)
        angles["neck"] = (-lean * 0.5, 0.0, 0.0)
        out.append(KeyPose(p * period, angles))
    return interpolate_keyframes(skeleton, out, fps=fps, duration=period, loop=True)


def walk(skeleton: Skeleton | None = None, fps: float = 30.0) -> Motion:
    """A relaxed walk cycle, two steps in 1.1 s."""
    sk = canonical_skeleton() if skeleton is None else skeleton
    legs = [  # phase, hip flexion (- forward), knee flexion, ankle (- toes up)
        (0.0, -25.0, 4.0, -8.0),    # left heel strike
        (0.12, -20.0, 16.0, 4.0),   # loading response
        (0.3, -4.0, 6.0, 2.0),      # mid-stance
        (0.45, 12.0, 10.0, 12.0),   # heel off
        (0.6, 10.0, 40.0, 18.0),    # toe off
        (0.75, -16.0, 62.0, 0.0),   # mid-swing
        (0.9, -28.0, 22.0, -8.0),   # terminal swing
    ]
    m = _gait(sk, legs, arm_swing=18.0, elbow=12.0, lean=3.0, period=1.1, fps=fps, twist=6.0)
    return _plant_feet(m)


def run(skeleton: Skeleton | None = None, fps: float = 30.0) -> Motion:
    """A jogging run, two strides in 0.7 s, with flight phases."""
    sk = canonical_skeleton() if skeleton is None else skeleton
    legs = [
        (0.0, -30.0, 20.0, -5.0),   # foot strike
        (0.1, -18.0, 38.0, 8.0),    # mid-stance (knee absorbs)
        (0.25, 10.0, 20.0, 22.0),   # push off
        (0.4, 18.0, 70.0, 25.0),    # early swing, heel kicks up
        (0.6, -35.0, 100.0, 5.0),   # knee drive
        (0.85, -45.0, 45.0, -5.0),  # reach
    ]
    m = _gait(sk, legs, arm_swing=40.0, elbow=80.0, lean=10.0, period=0.7, fps=fps, twist=8.0)
    phase = np.arange(m.frames) / m.frames
    # Airborne between push-off and the other foot's strike, twice a cycle.
    flight = 0.06 * np.clip(np.sin(2 * np.pi * (2 * phase - 0.55)), 0.0, None)
    return _plant_feet(m, flight=flight)


def jump(skeleton: Skeleton | None = None, fps: float = 30.0) -> Motion:
    """A standing vertical jump: crouch, take off with an arm swing, fly, land, stand."""
    sk = canonical_skeleton() if skeleton is None else skeleton
    stand = {"left_shoulder": (0, 0, -75), "right_shoulder": (0, 0, 75),
             "left_elbow": (0, -10, 0), "right_elbow": (0, 10, 0)}
    crouch = {"left_hip": (-80, 0, -5), "left_knee": (100, 0, 0), "left_ankle": (-25, 0, 0),
              "spine": (35, 0, 0), "neck": (-25, 0, 0),
              "left_shoulder": (60, 0, -70), "left_elbow": (0, -15, 0)}
    launch = {"left_hip": (5, 0, 0), "left_knee": (5, 0, 0), "left_ankle": (35, 0, 0),
              "spine": (-5, 0, 0), "left_shoulder": (0, 0, 70), "left_elbow": (0, -10, 0)}
    tuck = {"left_hip": (-50, 0, 0), "left_knee": (70, 0, 0), "left_ankle": (10, 0, 0),
            "spine": (10, 0, 0), "left_shoulder": (-20, 0, 40), "left_elbow": (0, -30, 0)}
    land = {"left_hip": (-60, 0, -5), "left_knee": (80, 0, 0), "left_ankle": (-20, 0, 0),
            "spine": (30, 0, 0), "neck": (-20, 0, 0), "left_shoulder": (-30, 0, -50),
            "left_elbow": (0, -20, 0)}

    def both(a: dict) -> dict:
        out = dict(stand)
        out.update(a)
        out.update({k: v for k, v in mirror_angles(a).items() if k.startswith("right_")})
        return out

    times = [(0.0, both({})), (0.45, both(crouch)), (0.75, both(launch)),
             (0.95, both(tuck)), (1.2, both(launch)), (1.4, both(land)), (1.75, both({}))]
    keys = [KeyPose(t, a) for t, a in times]
    m = interpolate_keyframes(sk, keys, fps=fps, duration=2.0, loop=True)
    t = np.arange(m.frames) / fps
    # Ballistic flight from take-off (0.8 s) to touch-down (1.25 s).
    t0, t1 = 0.8, 1.25
    g = 9.81
    flight = np.where((t > t0) & (t < t1), 0.5 * g * (t - t0) * (t1 - t), 0.0)
    return _plant_feet(m, flight=flight, travel=False)


def dance(skeleton: Skeleton | None = None, fps: float = 30.0) -> Motion:
    """A side-step dance with hip sway and arms waving overhead, 2.4 s loop."""
    sk = canonical_skeleton() if skeleton is None else skeleton
    base = {"left_shoulder": (0, 0, -60), "right_shoulder": (0, 0, 60),
            "left_elbow": (0, -30, 0), "right_elbow": (0, 30, 0)}

    def pose(sway: float, left_up: bool, bounce: float, turn: float) -> dict:
        a = dict(base)
        a["pelvis"] = (0.0, turn, sway)
        a["spine"] = (5.0, -0.5 * turn, -1.2 * sway)
        a["chest"] = (0.0, -0.3 * turn, -0.6 * sway)
        a["neck"] = (0.0, 0.0, 0.8 * sway)
        a["left_hip"] = (-bounce, 0.0, -sway + 8)
        a["right_hip"] = (-bounce, 0.0, -sway - 8)
        a["left_knee"] = (1.8 * bounce, 0.0, 0.0)
        a["right_knee"] = (1.8 * bounce, 0.0, 0.0)
        a["left_ankle"] = (-0.8 * bounce, 0.0, sway)
        a["right_ankle"] = (-0.8 * bounce, 0.0, sway)
        up, down = ((0, 0, 80), (0, -40, 0)), ((20, 0, -55), (0, -70, 0))
        (ls, le), (rs, re) = (up, down) if left_up else (down, up)
        a["left_shoulder"], a["left_elbow"] = ls, le
        a["right_shoulder"] = (rs[0], -rs[1], -rs[2])
        a["right_elbow"] = (re[0], -re[1], -re[2])
        return a

    keys = [
        KeyPose(0.0, pose(10, True, 5, 15), (0.08, 0, 0)),
        KeyPose(0.3, pose(0, True, 20, 0), (0.0, 0, 0)),
        KeyPose(0.6, pose(-10, False, 5, -15), (-0.08, 0, 0)),
        KeyPose(0.9, pose(0, False, 20, 0), (0.0, 0, 0)),
        KeyPose(1.2, pose(10, True, 5, 30), (0.08, 0, 0)),
        KeyPose(1.5, pose(0, True, 20, 0), (0.0, 0, 0)),
        KeyPose(1.8, pose(-10, False, 5, -30), (-0.08, 0, 0)),
        KeyPose(2.1, pose(0, False, 20, 0), (0.0, 0, 0)),
    ]
    m = interpolate_keyframes(sk, keys, fps=fps, duration=2.4, loop=True)
    return _plant_feet(m, travel=False)


#: The bundled motions by name.
DEFAULT_MOTIONS: dict[str, Callable[..., Motion]] = {
    "walk": walk, "run": run, "jump": jump, "dance": dance,
}


def default_motion(name: str, skeleton: Skeleton | None = None, fps: float = 30.0) -> Motion:
    """One of the bundled motions by name (``walk``, ``run``, ``jump``, ``dance``)."""
    if name not in DEFAULT_MOTIONS:
        raise InputError(f"unknown motion {name!r}; expected one of {', '.join(DEFAULT_MOTIONS)}",
                         argument="name")
    return DEFAULT_MOTIONS[name](skeleton, fps)
