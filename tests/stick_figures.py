"""Stick figures drawn from known 3D poses, for the lifting, key-pose and file tests."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.motion import STICK_JOINTS, Motion, StickFigure, default_motion
from sheetanim.skeleton import canonical_skeleton

PIXELS_PER_METRE = 200.0


def turned(points: np.ndarray, azimuth: float, elevation: float = 0.0) -> np.ndarray:
    """World joints (n, 3) pelvis-centred and seen from a camera turned by ``azimuth``."""
    view = Rotation.from_euler("XY", [elevation, azimuth], degrees=True).as_matrix()
    return (points - points[0]) @ view.T


def stick_points(motion: Motion, frame: int) -> np.ndarray:
    """(16, 3) world positions of the stick joints of ``motion`` at ``frame``."""
    index = [motion.skeleton.index(n) for n in STICK_JOINTS]
    return motion.positions[frame][index]


def walk_points(frame: int = 5, azimuth: float = 40.0) -> np.ndarray:
    """(16, 3) camera-frame stick joints of the bundled walk."""
    return turned(stick_points(default_motion("walk"), frame), azimuth)


def posed_points(angles: dict[str, tuple[float, float, float]], azimuth: float = 0.0
                 ) -> np.ndarray:
    """(16, 3) camera-frame stick joints of the canonical skeleton with local 'XYZ' degrees."""
    skeleton = canonical_skeleton()
    rotations = skeleton.identity_rotations(1)
    for name, value in angles.items():
        rotations[0, skeleton.index(name)] = Rotation.from_euler(
            "XYZ", value, degrees=True).as_quat()
    motion = Motion(skeleton, rotations, skeleton.rest_positions[:1], 30.0)
    return turned(stick_points(motion, 0), azimuth)


def drawn(points: np.ndarray, frame: int = 0, *, thickness: bool = False) -> StickFigure:
    """The figure an orthographic camera draws of camera-frame joints (16, 3).

    With ``thickness`` each joint gets as many strokes as joints lie behind it, so every
    bone's nearer end is the thicker.
    """
    pixels = np.column_stack([points[:, 0], -points[:, 1]]) * PIXELS_PER_METRE + 300.0
    counts = np.argsort(np.argsort(points[:, 2])) if thickness else None
    return StickFigure(STICK_JOINTS, pixels, counts, frame)


def true_lengths(points: np.ndarray) -> dict[str, float]:
    """Length of each stick bone of joints (16, 3), by its end joint."""
    parents = drawn(points).parents
    return {n: float(np.linalg.norm(points[i] - points[parents[i]]))
            for i, n in enumerate(STICK_JOINTS) if parents[i] >= 0}
