"""The overall pose check and auto-correction of a lifted stick figure (Mao et al. 4.5).

Joints are checked from the hinges (elbows, knees) through the ball joints (shoulders, hips)
to the trunk (neck, chest), since turning a joint's subtree never changes the joints below
it. A joint out of its range first has the depth sign of the bone it turns (or of the bone
below that) swapped, where a thickness cue had set that sign against the ranges; if that does
not bring it into range, its subtree is turned about it to the nearest boundary of the range
(a boundary correction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sheetanim.motion._stick_figure import StickFigure
from sheetanim.motion._stick_ranges import (
    clamp_angles,
    effective_limits,
    local_angles,
    quick_world_rotations,
    range_excess,
    xyz_matrix,
)
from sheetanim.skeleton import canonical_skeleton

_SKELETON = canonical_skeleton()
_ORDER = ("left_elbow", "right_elbow", "left_knee", "right_knee",
          "left_shoulder", "right_shoulder", "left_hip", "right_hip", "neck", "chest", "spine")
#: Radians a joint may lie out of its range before the check corrects it.
CORRECTION_TOLERANCE = np.radians(10.0)


@dataclass(frozen=True)
class PoseCorrection:
    """One correction of the overall pose check.

    Parameters
    ----------
    joint : str
        The joint that lay out of its range; its subtree moved.
    kind : str
        ``'swap'`` (the depth sign of the bone it turns flipped) or ``'clamp'`` (turned to
        its range's boundary).
    degrees : float
        How far out of range the joint lay, summed over its three angles.
    """

    joint: str
    kind: str
    degrees: float


def _subtree(figure: StickFigure, root: int) -> np.ndarray:
    """(n,) bool: the figure's joints below ``root`` (not itself)."""
    below = np.zeros(len(figure), bool)
    for j in range(root + 1, len(figure)):
        p = int(figure.parents[j])
        below[j] = p == root or (p >= 0 and below[p])
    return below


def _excess(figure: StickFigure, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                 np.ndarray]:
    """Excess (J,) radians, local angles (J, 3) and world rotations (J, 3, 3) of a pose."""
    points = {name: positions[i][None] for i, name in enumerate(figure.names)}
    world = quick_world_rotations(_SKELETON, points)
    angles = local_angles(_SKELETON, world)
    lower, upper = effective_limits(_SKELETON, figure.names)
    return range_excess(angles, lower, upper)[0], angles[0], world[0]


def _bone_turned_by(figure: StickFigure, joint: str) -> int | None:
    """The figure's bone (index of its end joint) that ``joint``'s rotation points."""
    child = int(_SKELETON.primary_child[_SKELETON.index(joint)])
    while child >= 0 and _SKELETON.names[child] not in figure.names:
        child = int(_SKELETON.primary_child[child])
    return None if child < 0 else figure.index(_SKELETON.names[child])


def correct_pose(figure: StickFigure, positions: np.ndarray, signs: np.ndarray,
                 fixed: np.ndarray) -> tuple[np.ndarray, tuple[PoseCorrection, ...]]:
    """The pose with every joint brought into its range, and what was done.

    Parameters
    ----------
    figure : StickFigure
    positions : (n, 3) float64
        The lifted pose, metres.
    signs : (n,) int8
        Its depth signs.
    fixed : (n,) int8
        Signs set by thickness cues (0 elsewhere); only these are swapped.

    Returns
    -------
    positions : (n, 3) float64
    corrections : tuple of PoseCorrection
    """
    pose = np.array(positions, dtype=np.float64)
    done: list[PoseCorrection] = []
    lower, upper = effective_limits(_SKELETON, figure.names)
    excess, angles, world = _excess(figure, pose)
    for joint in _ORDER:
        j = _SKELETON.index(joint)
        bone = _bone_turned_by(figure, joint) if joint in figure.names else None
        if bone is None or excess[j] <= CORRECTION_TOLERANCE:
            continue
        degrees = float(np.degrees(excess[j]))
        swap = _swap(figure, pose, bone, fixed, j)
        if swap is not None:
            done.append(PoseCorrection(joint, "swap", degrees))
            pose, (excess, angles, world) = swap
            continue
        parent = int(_SKELETON.parents[j])
        parent_world = world[parent] if parent >= 0 else np.eye(3)
        target = parent_world @ xyz_matrix(clamp_angles(angles[j], lower[j], upper[j]))
        turn = target @ world[j].T
        pivot = pose[figure.index(joint)]
        below = _subtree(figure, figure.index(joint))
        pose[below] = (pose[below] - pivot) @ turn.T + pivot
        done.append(PoseCorrection(joint, "clamp", degrees))
        excess, angles, world = _excess(figure, pose)
    return pose, tuple(done)


def _swap(figure: StickFigure, pose: np.ndarray, bone: int, fixed: np.ndarray, joint: int
          ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]] | None:
    """The pose with a thickness-set sign swapped that brings ``joint`` into range, or None.

    The bone ``joint`` turns is tried, then the bone below it: a shoulder or hip takes the
    twist its elbow's or knee's bend asks for, so a forearm or shin drawn the wrong way shows
    as the upper joint out of range.
    """
    below = [k for k in range(len(figure)) if figure.parents[k] == bone]
    for candidate in [bone, *below[:1]]:
        if fixed[candidate] == 0:
            continue
        swapped = _swapped(figure, pose, candidate)
        trial = _excess(figure, swapped)
        if trial[0][joint] <= CORRECTION_TOLERANCE:
            return swapped, trial
    return None


def _swapped(figure: StickFigure, pose: np.ndarray, bone: int) -> np.ndarray:
    """``pose`` with the depth change of ``bone`` (and so its subtree's) reversed."""
    moved = _subtree(figure, bone) | (np.arange(len(figure)) == bone)
    out = pose.copy()
    out[moved, 2] -= 2.0 * (pose[bone, 2] - pose[figure.parents[bone], 2])
    return out
