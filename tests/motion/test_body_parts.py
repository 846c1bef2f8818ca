"""Labels read out of single joint names, over the naming conventions the matcher must know."""

from __future__ import annotations

import pytest

from sheetanim.motion._body_parts import Part, Side, label_joint, name_words

L, R, C = Side.LEFT, Side.RIGHT, Side.CENTRE


@pytest.mark.parametrize(
    ("name", "part", "side"),
    [
        # Mixamo / FAIR / Rokoko
        ("mixamorig:LeftArm", Part.UPPER_ARM, L),
        ("mixamorig:LeftForeArm", Part.FOREARM, L),
        ("mixamorig:RightShoulder", Part.SHOULDER_WEAK, R),
        ("LeftUpLeg", Part.THIGH, L),
        ("LeftLeg", Part.SHIN, L),
        ("RightFoot", Part.FOOT_WEAK, R),
        ("LeftToeBase", Part.TOE, L),
        ("LeftToe_End", Part.TOE, L),
        ("LeftHandEnd", Part.HAND_END, L),
        ("LeftHandThumb1", Part.FINGER, L),
        ("LeftInHandMiddle", Part.FINGER, L),
        ("HeadTop_End", Part.HEAD_TOP, C),
        ("Spine2", Part.SPINE, C),
        ("Hips", Part.PELVIS, C),
        # CMU (cgspeed and amc2bvh)
        ("LHipJoint", Part.HIP_WEAK, L),
        ("LeftHip", Part.HIP_WEAK, L),
        ("LowerBack", Part.SPINE, C),
        ("lowerneck", Part.NECK, C),
        ("Neck1", Part.NECK, C),
        ("LeftCollar", Part.CLAVICLE, L),
        ("LeftWrist", Part.WRIST, L),
        ("lhand", Part.HAND_WEAK, L),
        ("RFingers", Part.FINGER, R),
        ("LThumb", Part.FINGER, L),
        ("LeftFingerBase", Part.FINGER, L),
        # MakeHuman default and soft1
        ("pelvis.L", Part.OTHER, L),
        ("upperleg02.L", Part.THIGH, L),
        ("lowerleg01.R", Part.SHIN, R),
        ("toe1-1.L", Part.TOE, L),
        ("metatarsal3.L", Part.TOE_WEAK, L),
        ("spine05", Part.SPINE, C),
        ("shoulder01.L", Part.SHOULDER_WEAK, L),
        ("upperarm01.L", Part.UPPER_ARM, L),
        ("lowerarm02.R", Part.FOREARM, R),
        ("finger3-1.L", Part.FINGER, L),
        ("UpArm_L", Part.UPPER_ARM, L),
        ("LoArm_R", Part.FOREARM, R),
        ("LoLeg_L", Part.SHIN, L),
        ("__Clavicle_L", Part.HELPER, L),
        ("__Jaw", Part.HELPER, C),
        ("Eye_L", Part.OTHER, L),
        ("oris06.L", Part.OTHER, L),
        # Unreal
        ("thigh_l", Part.THIGH, L),
        ("calf_r", Part.SHIN, R),
        ("ball_l", Part.TOE, L),
        ("upperarm_l", Part.UPPER_ARM, L),
        ("lowerarm_l", Part.FOREARM, L),
        ("calf_twist_01_l", Part.HELPER, L),
        ("ik_foot_l", Part.HELPER, L),
        # other styles
        ("UpperArm_L", Part.UPPER_ARM, L),
        ("upperarm.L", Part.UPPER_ARM, L),
        ("L_Hip", Part.HIP_WEAK, L),
        ("L_Collar", Part.CLAVICLE, L),
        ("Bip01 L Thigh", Part.THIGH, L),
        ("Bip01 R Forearm", Part.FOREARM, R),
        ("Bip01 HeadNub", Part.HEAD_TOP, C),
        ("Bip01 Pelvis", Part.PELVIS, C),
        ("DEF-thigh.L", Part.THIGH, L),
        ("DEF-upper_arm.R.001", Part.UPPER_ARM, R),
        ("MCH-thigh_ik.L", Part.HELPER, L),
    ],
)
def test_label_joint(name: str, part: Part, side: Side) -> None:
    label = label_joint(name)
    assert (label.part, label.side) == (part, side), label


def test_words_split_camel_case_digits_compounds_and_prefixes() -> None:
    assert name_words("mixamorig:LeftHandIndex1") == (("left", "hand", "index", "1"), False)
    assert name_words("lowerback") == (("lower", "back"), False)
    assert name_words("RHipJoint") == (("r", "hip", "joint"), False)
    assert name_words("__UpLeg_L") == (("up", "leg", "l"), True)
    assert name_words("DEF-forearm.L.001") == (("forearm", "l", "001"), False)


def test_finger_names_and_numbers() -> None:
    assert label_joint("LeftHandMiddle1").finger == "middle"
    assert label_joint("RThumb").finger == "thumb"
    assert label_joint("finger3-1.L").numbers == (3, 1)
    assert label_joint("finger3-1.L").finger is None
