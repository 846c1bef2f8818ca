"""Skeleton editing at any frame (SheetAnim section 6.2).

The animator moves a joint at frame ``j`` (in a frame's pixels or in the world). The move
becomes rotations of the bones above the joint, solved at frame ``j`` by a small IK step:

* wrist or ankle: two-bone analytic IK of the upper and lower limb (the bend stays in the
  limb's current plane; the elbow/knee angle sets the reach, then the upper bone aims);
* pelvis (the root): a translation of the root;
* any other joint: the parent bone turns by the smallest rotation that aims it at the target.

Each rotation is kept as a local offset ``D`` in the parent joint's frame, ``local' = D
local``, and applied from frame ``j`` to the end (a hard constraint: earlier frames are
untouched), so the mesh is skinned with the updated skeleton in every later frame. A pixel
target fixes the joint's image position; its depth is chosen on the camera ray where the bone
can reach (nearest the joint's current depth).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.motion._motion import Motion
from sheetanim.skeleton import Skeleton

#: Joints edited by two-bone IK: joint -> (upper, lower) bone joints.
_TWO_BONE = {"left_wrist": ("left_shoulder", "left_elbow"),
             "right_wrist": ("right_shoulder", "right_elbow"),
             "left_ankle": ("left_hip", "left_knee"),
             "right_ankle": ("right_hip", "right_knee")}


@dataclass(frozen=True, eq=False)
class SkeletonEdit:
    """A joint moved by the animator at one frame.

    Parameters
    ----------
    frame : int
        Frame from which the correction holds (0-based, in the edited motion).
    joint : str
        Canonical joint name.
    position : (2,) or (3,) float64
        Target: pixels of ``camera`` (x right, y down) or world coordinates, metres.
    camera : Camera, optional
        The frame's camera; required for a pixel target.
    """

    frame: int
    joint: str
    position: np.ndarray
    camera: Camera | None = None

    def __post_init__(self) -> None:
        if isinstance(self.frame, bool) or int(self.frame) != self.frame or self.frame < 0:
            raise InputError(f"expected a frame index >= 0, got {self.frame!r}",
                             argument="frame")
        position = frozen_array(self.position)
        if position.shape not in ((2,), (3,)) or not np.all(np.isfinite(position)):
            raise InputError(f"expected a finite (2,) pixel or (3,) world position, got "
                             f"{position.shape}", argument="position")
        if position.shape == (2,) and not isinstance(self.camera, Camera):
            raise InputError("a pixel target needs the frame's camera", argument="camera")
        if self.camera is not None and not isinstance(self.camera, Camera):
            raise InputError(f"expected a Camera, got {type(self.camera).__name__}",
                             argument="camera")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "frame", int(self.frame))
        object.__setattr__(self, "joint", str(self.joint))

    @property
    def is_2d(self) -> bool:
        return self.position.shape == (2,)


# ----------------------------------------------------------------------------- IK


def _shortest_arc(a: np.ndarray, b: np.ndarray) -> Rotation:
    """Smallest rotation turning direction ``a`` onto direction ``b``."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(np.dot(a, b))
    if s < 1e-12:
        if c > 0:
            return Rotation.identity()
        # Opposite: any perpendicular axis.
        perp = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(a, [0.0, 1.0, 0.0])
        return Rotation.from_rotvec(np.pi * perp / np.linalg.norm(perp))
    return Rotation.from_rotvec(axis / s * np.arctan2(s, c))


def _ray(camera: Camera, pixel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World origin and unit direction of the camera ray through ``pixel``."""
    from sheetanim.appearance import unproject  # the inverse projection lives with details

    near, far = unproject(camera, np.array([pixel, pixel]), np.array([1.0, 2.0]))
    direction = far - near
    return near - direction, direction / np.linalg.norm(direction)


def _point_on_ray(origin, direction, pivot, current, reach_lo, reach_hi) -> np.ndarray:
    """Point on the ray nearest ``current`` whose distance from ``pivot`` is within reach."""
    t_now = float(np.dot(current - origin, direction))
    base = float(np.dot(pivot - origin, direction))
    closest = origin + base * direction
    d2 = float(np.sum((pivot - closest) ** 2))
    if d2 >= reach_hi ** 2:
        return closest  # out of reach anywhere on the ray: best aim
    outer = np.sqrt(reach_hi ** 2 - d2)
    t = float(np.clip(t_now, base - outer, base + outer))
    if reach_lo > 0 and reach_lo ** 2 > d2:
        inner = np.sqrt(reach_lo ** 2 - d2)
        if abs(t - base) < inner:  # too close to the pivot: step out to the inner sphere
            t = base + np.copysign(inner, t - base if t != base else 1.0)
    return origin + t * direction


def _world_target(edit: SkeletonEdit, pivot, current, lo, hi) -> np.ndarray:
    if not edit.is_2d:
        return edit.position
    origin, direction = _ray(edit.camera, edit.position)
    return _point_on_ray(origin, direction, pivot, current, lo, hi)


def _two_bone(a, b, c, target) -> tuple[Rotation, Rotation]:
    """World rotations (upper about ``a``, lower about ``b``) taking end ``c`` to ``target``.

    Law of cosines for the middle joint's angle in the limb's plane, then the smallest turn
    of the upper bone onto the target (hand-written: no library does two-bone IK).
    """
    l1, l2 = np.linalg.norm(b - a), np.linalg.norm(c - b)
    dist = np.clip(np.linalg.norm(target - a), abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6)
    normal = np.cross(b - a, c - b)
    if np.linalg.norm(normal) < 1e-9:  # straight limb: bend toward the target's side
        normal = np.cross(b - a, target - a)
    if np.linalg.norm(normal) < 1e-9:
        normal = np.cross(b - a, [0.0, 0.0, 1.0])
    normal /= np.linalg.norm(normal)
    current = np.arccos(np.clip(np.dot(a - b, c - b) / (l1 * l2), -1.0, 1.0))
    wanted = np.arccos(np.clip((l1 ** 2 + l2 ** 2 - dist ** 2) / (2 * l1 * l2), -1.0, 1.0))
    best = None
    for sign in (1.0, -1.0):
        bend = Rotation.from_rotvec(sign * (wanted - current) * normal)
        reach = np.linalg.norm(b + bend.apply(c - b) - a)
        if best is None or abs(reach - dist) < best[0]:
            best = (abs(reach - dist), bend)
    bend = best[1]
    end = b + bend.apply(c - b)
    return _shortest_arc(end - a, target - a), bend


def solve_edit(motion: Motion, edit: SkeletonEdit) -> tuple[dict[int, np.ndarray], np.ndarray]:
    """The local rotation offsets and root translation that realise one edit at its frame.

    Returns
    -------
    offsets : dict of int to (4,) float64
        Joint index -> quaternion ``D`` with ``local' = D local`` (parent-frame offset).
    root_offset : (3,) float64
        Added to the root position.
    """
    sk = motion.skeleton
    if edit.frame >= motion.frames:
        raise InputError(f"edit at frame {edit.frame} but the motion has {motion.frames} "
                         "frames", argument="edits")
    j = sk.index(edit.joint)
    world = motion.global_rotations[edit.frame]
    pos = motion.positions[edit.frame]
    if sk.parents[j] < 0:
        if edit.is_2d:
            origin, direction = _ray(edit.camera, edit.position)
            t = float(np.dot(pos[j] - origin, direction))
            target = origin + t * direction
        else:
            target = edit.position
        return {}, target - pos[j]
    turns: dict[int, Rotation] = {}
    if edit.joint in _TWO_BONE:
        upper, lower = (sk.index(n) for n in _TWO_BONE[edit.joint])
        l1 = np.linalg.norm(pos[lower] - pos[upper])
        l2 = np.linalg.norm(pos[j] - pos[lower])
        target = _world_target(edit, pos[upper], pos[j], abs(l1 - l2), l1 + l2)
        turn_upper, bend = _two_bone(pos[upper], pos[lower], pos[j], target)
        turns = {upper: turn_upper, lower: bend}
    else:
        parent = int(sk.parents[j])
        length = np.linalg.norm(pos[j] - pos[parent])
        target = _world_target(edit, pos[parent], pos[j], length, length)
        turns = {parent: _shortest_arc(pos[j] - pos[parent], target - pos[parent])}
    offsets = {}
    for k, turn in turns.items():
        # World turn R of joint k's frame: W_k' = R W_k, so local_k' = (W_p^-1 R W_p) local_k.
        p = int(sk.parents[k])
        parent_world = Rotation.from_matrix(world[p]) if p >= 0 else Rotation.identity()
        offsets[k] = (parent_world.inv() * turn * parent_world).as_quat()
    return offsets, np.zeros(3)


def apply_skeleton_edits(motion: Motion, edits: Sequence[SkeletonEdit]) -> Motion:
    """The motion with every edit applied from its frame to the end.

    Edits are solved in order of frame (stable for equal frames), each on the motion with the
    earlier ones applied, so a later edit refines an earlier one.

    Parameters
    ----------
    motion : Motion
    edits : sequence of SkeletonEdit

    Returns
    -------
    Motion
        Same skeleton and frame rate; frames before the first edit are unchanged.
    """
    if not isinstance(motion, Motion):
        raise InputError(f"expected a Motion, got {type(motion).__name__}", argument="motion")
    for n, edit in enumerate(edits):
        if not isinstance(edit, SkeletonEdit):
            raise InputError(f"expected SkeletonEdit objects, item {n} is "
                             f"{type(edit).__name__}", argument="edits")
    for edit in sorted(edits, key=lambda e: e.frame):
        offsets, root_offset = solve_edit(motion, edit)
        rotations = np.array(motion.rotations)
        roots = np.array(motion.root_positions)
        later = slice(edit.frame, None)
        for k, quat in offsets.items():
            d = Rotation.from_quat(quat)
            rotations[later, k] = (d * Rotation.from_quat(rotations[later, k])).as_quat()
        roots[later] += root_offset
        motion = Motion(motion.skeleton, rotations, roots, motion.fps)
    return motion


def joint_position(motion: Motion, frame: int, joint: str) -> np.ndarray:
    """(3,) float64: world position of ``joint`` at ``frame``."""
    sk: Skeleton = motion.skeleton
    return motion.positions[frame, sk.index(joint)]
