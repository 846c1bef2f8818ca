"""Retarget any humanoid BVH motion onto the canonical skeleton.

``map_joint_names`` finds which source joint plays each canonical joint from the names and the
hierarchy; ``retarget`` carries the motion over by bone directions.
"""

from sheetanim.retarget.body_parts import JointLabel, Part, Side, label_joint
from sheetanim.retarget.directions import REQUIRED_JOINTS, Retargeted, retarget
from sheetanim.retarget.joint_names import JointMapping, map_joint_names

__all__ = [
    "REQUIRED_JOINTS", "JointLabel", "JointMapping", "Part", "Retargeted", "Side", "label_joint",
    "map_joint_names", "retarget",
]
