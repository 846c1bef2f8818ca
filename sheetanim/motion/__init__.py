"""Motions of the canonical skeleton: BVH kinematics, retargeting, key poses, edits."""

from sheetanim.motion._body_parts import JointLabel, Part, Side, label_joint
from sheetanim.motion._bvh_kinematics import local_rotations, world_positions
from sheetanim.motion._default_motions import DEFAULT_MOTIONS, dance, default_motion
from sheetanim.motion._joint_names import JointMapping, map_joint_names
from sheetanim.motion._motion import Motion
from sheetanim.motion._motion_bvh import motion_to_bvh
from sheetanim.motion._resample import COMMON_RATES, common_rate, resample, slerp
from sheetanim.motion._retarget import (
    REQUIRED_JOINTS,
    Retargeted,
    retarget,
    world_rotations_from_points,
)
from sheetanim.motion._skeleton_edits import SkeletonEdit, apply_skeleton_edits

__all__ = [
    "apply_skeleton_edits", "COMMON_RATES", "common_rate", "dance", "default_motion",
    "DEFAULT_MOTIONS", "JointLabel", "JointMapping", "label_joint", "local_rotations",
    "map_joint_names", "Motion", "motion_to_bvh", "Part", "REQUIRED_JOINTS", "resample",
    "retarget", "Retargeted", "Side", "SkeletonEdit", "slerp", "world_positions",
    "world_rotations_from_points",
]
