"""Pose a skeleton along 3D segments: the solver behind the analytic pose of a sheet.

:mod:`sheetanim.registration._pose_matching` measures each parent -> joint segment on the
drawing; here the segments become joint rotations (bones pointed along them, twisted so
hip-to-hip and shoulder-to-shoulder match, the solver of :mod:`sheetanim.motion` reused),
unknown depth signs are chosen by the joint limits, and the rigid girdles (pelvis -> hips,
chest -> clavicles) are fitted so that every other drawn joint is met.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.motion import world_rotations_from_points
from sheetanim.skeleton import CANONICAL_JOINTS, Skeleton

# Limb chains whose unknown depth signs are searched together, and the sign each segment
# prefers when the joint limits allow both (+1 forward, 0 none).
_CHAINS: tuple[tuple[tuple[str, int], ...], ...] = (
    (("spine", 0), ("chest", 0), ("neck", 0), ("head", 0), ("head_top", 1)),
    (("left_hip", 0), ("right_hip", 0), ("left_clavicle", 0), ("right_clavicle", 0)),
    (("left_shoulder", 0), ("left_elbow", 1), ("left_wrist", 1), ("left_hand", 1)),
    (("right_shoulder", 0), ("right_elbow", 1), ("right_wrist", 1), ("right_hand", 1)),
    (("left_knee", 1), ("left_ankle", -1), ("left_toe", 1)),
    (("right_knee", 1), ("right_ankle", -1), ("right_toe", 1)),
)
_PREFERENCE_COST = 1e-3   # radians of limit violation one unpreferred sign is worth
DEPTH_EPS = 1e-6  # depth below which a segment counts as flat


def violation(skeleton: Skeleton, local: np.ndarray, joints: list[int]) -> np.ndarray:
    """(F,) summed radians by which the local rotations (F, J, 3, 3) leave the limits."""
    flat = local[:, joints].reshape(-1, 3, 3)
    euler = Rotation.from_matrix(flat).as_euler("XYZ").reshape(len(local), len(joints), 3)
    lo, hi = skeleton.lower_limits[joints], skeleton.upper_limits[joints]
    return np.sum(np.maximum(lo - euler, 0) + np.maximum(euler - hi, 0), axis=(1, 2))


def solve_segments(skeleton: Skeleton, directions: np.ndarray, lengths: np.ndarray,
           present: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local rotations (F, J, 4), world rotations and positions (F, J, 3) of posed joints.

    ``directions`` (F, J, 3) are unit parent -> joint directions, ``lengths`` (J,) metres;
    joints not ``present`` (J,) keep their parent's frame.
    """
    frames = len(directions)
    n = len(skeleton)
    pos = np.zeros((frames, n, 3))
    for j in range(1, n):
        pos[:, j] = pos[:, skeleton.parents[j]] + lengths[j] * directions[:, j]
    points = {skeleton.names[j]: pos[:, j] for j in range(n) if present[j]}

    def unit(v: np.ndarray) -> np.ndarray:
        return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)

    hips = unit(points["left_hip"] - points["right_hip"])
    shoulders = unit(points["left_shoulder"] - points["right_shoulder"])
    lateral = {"pelvis": hips, "spine": unit(hips + shoulders), "chest": shoulders,
               "neck": shoulders, "head": shoulders}
    world = world_rotations_from_points(skeleton, points, lateral, frames)
    local = world.copy()
    for j in range(1, n):
        local[:, j] = np.swapaxes(world[:, skeleton.parents[j]], -1, -2) @ world[:, j]
    quats = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_quat().reshape(frames, n, 4)
    return quats, local, pos


# (left, right) indices of the ends of the rigid girdles: the hips, the clavicles.
RIGID_PAIRS = tuple((CANONICAL_JOINTS.index(f"left_{p}"), CANONICAL_JOINTS.index(f"right_{p}"))
                     for p in ("hip", "clavicle"))


def choose_signs(skeleton: Skeleton, planar: np.ndarray, depth: np.ndarray,
                  free: np.ndarray, lengths: np.ndarray, present: np.ndarray) -> np.ndarray:
    """Depths (J,) with the sign of each ``free`` one chosen by the joint limits.

    ``planar`` (J, 2) holds each segment's x, y; ``depth`` (J,) its z, magnitude only where
    ``free``. Chains are searched one after another, every sign combination at once.
    """
    depth = depth.copy()
    for chain in _CHAINS:
        idx = [skeleton.index(n) for n, _ in chain]
        prefer = dict(chain)
        open_ = [j for j in idx if free[j] and abs(depth[j]) > DEPTH_EPS]
        if not open_:
            continue
        combos = np.array(list(itertools.product((1.0, -1.0), repeat=len(open_))))
        for a, b in RIGID_PAIRS:
            if a in open_ and b in open_:
                # Both ends of a rigid pelvis or shoulder girdle: opposite depths (a turn).
                ia, ib = open_.index(a), open_.index(b)
                combos = combos[combos[:, ia] != combos[:, ib]]
        dz = np.repeat(depth[None], len(combos), axis=0)
        dz[:, open_] = np.abs(depth[open_]) * combos
        dirs = np.concatenate([np.repeat(planar[None], len(combos), 0), dz[..., None]], -1)
        dirs /= np.maximum(np.linalg.norm(dirs, axis=-1, keepdims=True), 1e-12)
        _, local, _ = solve_segments(skeleton, dirs, lengths, present)
        judged = sorted({int(skeleton.parents[j]) for j in idx} | set(idx))
        cost = violation(skeleton, local, judged)
        for k, j in enumerate(open_):
            want = prefer[skeleton.names[j]]
            if want:
                cost += _PREFERENCE_COST * (combos[:, k] != want)
        depth[open_] = dz[int(np.argmin(cost)), open_]
    return depth


def fit_girdles(skeleton: Skeleton, planar: np.ndarray, depth: np.ndarray,
                 lengths: np.ndarray, present: np.ndarray) -> np.ndarray:
    """(J, 3) parent -> joint segments (metres) the rig can hold exactly.

    The pelvis and chest are rigid: the rig puts the hips and clavicles where the template's
    offsets say, which is rarely where a drawing puts them (AnimatedDrawings' hip joint is the
    hips' midpoint, the template's pelvis sits above it). The pelvis moves so the rig's hip
    centre meets the drawn one, the hips and clavicles stay where the rig puts them, and the
    segments to their children (thighs, upper-arm chains' first bones) and to the spine take
    up the difference, so every other drawn joint is met.
    """
    dirs = np.concatenate([planar, depth[:, None]], axis=1)
    dirs /= np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), 1e-12)
    dirs[~present] = 0.0
    quats, _, walked = solve_segments(skeleton, dirs[None], lengths, present)
    walked = walked[0]
    _, rig = skeleton.forward_kinematics(quats[0], walked[0])
    hips = [skeleton.index("left_hip"), skeleton.index("right_hip")]
    girdle = hips + [skeleton.index("left_clavicle"), skeleton.index("right_clavicle")]
    target = walked.copy()
    shift = walked[hips].mean(axis=0) - rig[hips].mean(axis=0)
    target[0] += shift
    target[hips] = rig[hips] + shift
    target[girdle[2:]] = rig[girdle[2:]]
    segments = np.zeros_like(target)
    segments[1:] = target[1:] - target[skeleton.parents[1:]]
    segments[~present] = 0.0
    return segments


def pose_segments(skeleton: Skeleton, segments: np.ndarray,
                   present: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (J, 4) and root (3,) posing ``skeleton`` along ``segments`` (J, 3)."""
    lengths = np.linalg.norm(segments, axis=1)
    dirs = segments / np.maximum(lengths, 1e-12)[:, None]
    quats, _, _ = solve_segments(skeleton, dirs[None], lengths, present)
    # Stand the figure with its lowest joint where the rest pose's lowest joint is.
    _, fk = skeleton.forward_kinematics(quats[0], np.zeros(3))
    root = np.array([0.0, skeleton.rest_positions[:, 1].min() - fk[:, 1].min(), 0.0])
    return quats[0], root
