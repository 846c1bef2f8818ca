"""Motions of the canonical skeleton: BVH kinematics, retargeting, key poses, edits."""

from sheetanim.motion._body_parts import JointLabel, Part, Side, label_joint
from sheetanim.motion._bvh_kinematics import local_rotations, world_positions
from sheetanim.motion._default_motions import DEFAULT_MOTIONS, dance, default_motion
from sheetanim.motion._joint_names import JointMapping, map_joint_names
from sheetanim.motion._key_poses import (
    key_poses_motion,
    key_times,
    progress_from_drawing,
)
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
from sheetanim.motion._stick_correction import PoseCorrection
from sheetanim.motion._stick_figure import STICK_JOINTS, StickFigure, stick_parent_names
from sheetanim.motion._stick_lifting import (
    LAYERS,
    LiftedPose,
    drawing_scale,
    lift_stick_figure,
    lift_stick_figures,
    true_lengths,
)

__all__ = [
    "apply_skeleton_edits", "COMMON_RATES", "common_rate", "dance", "default_motion",
    "DEFAULT_MOTIONS", "drawing_scale", "JointLabel", "JointMapping", "key_poses_motion",
    "key_times", "label_joint", "LAYERS", "LiftedPose", "lift_stick_figure",
    "lift_stick_figures", "local_rotations", "map_joint_names", "Motion", "motion_to_bvh",
    "Part", "PoseCorrection", "progress_from_drawing", "REQUIRED_JOINTS", "resample",
    "retarget", "Retargeted", "Side", "SkeletonEdit", "slerp", "stick_parent_names",
    "STICK_JOINTS", "StickFigure",
    "true_lengths", "world_positions", "world_rotations_from_points",
]
