"""Joint-name matching over synthetic rigs in many conventions and the real shared BVH files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.bvh import read_bvh
from sheetanim.io.joint_mapping import parse_joint_mapping
from sheetanim.motion._joint_names import map_joint_names
from sheetanim.skeleton import CANONICAL_JOINTS
from tests.shared_files import shared_bvh_files

LIMBS = ("shoulder", "elbow", "wrist", "hip", "knee", "ankle")


def rig(spec: str) -> tuple[list[str], np.ndarray]:
    """Names and parents from lines ``child < parent`` (the first line is the root)."""
    names: list[str] = []
    parents: list[int] = []
    for line in spec.strip().splitlines():
        child, _, parent = (part.strip() for part in line.partition("<"))
        names.append(child)
        parents.append(names.index(parent) if parent else -1)
    return names, np.array(parents)


def mirrored(spec: str, left: str, right: str) -> str:
    """The spec plus its mirror image (``left`` replaced by ``right`` in every name)."""
    lines = spec.strip().splitlines()
    return "\n".join(lines + [line.replace(left, right) for line in lines if left in line])


def sided(prefix: str, **roles: str) -> dict[str, str]:
    return {f"{prefix}_{role}": name for role, name in roles.items()}


MIXAMO = """
mixamorig:Hips
mixamorig:Spine < mixamorig:Hips
mixamorig:Spine1 < mixamorig:Spine
mixamorig:Spine2 < mixamorig:Spine1
mixamorig:Neck < mixamorig:Spine2
mixamorig:Head < mixamorig:Neck
mixamorig:HeadTop_End < mixamorig:Head
""" + mirrored("""
mixamorig:LeftShoulder < mixamorig:Spine2
mixamorig:LeftArm < mixamorig:LeftShoulder
mixamorig:LeftForeArm < mixamorig:LeftArm
mixamorig:LeftHand < mixamorig:LeftForeArm
mixamorig:LeftHandThumb1 < mixamorig:LeftHand
mixamorig:LeftHandIndex1 < mixamorig:LeftHand
mixamorig:LeftHandMiddle1 < mixamorig:LeftHand
mixamorig:LeftHandMiddle2 < mixamorig:LeftHandMiddle1
mixamorig:LeftUpLeg < mixamorig:Hips
mixamorig:LeftLeg < mixamorig:LeftUpLeg
mixamorig:LeftFoot < mixamorig:LeftLeg
mixamorig:LeftToeBase < mixamorig:LeftFoot
mixamorig:LeftToe_End < mixamorig:LeftToeBase
""", "Left", "Right")

UNREAL = """
root
pelvis < root
spine_01 < pelvis
spine_02 < spine_01
spine_03 < spine_02
neck_01 < spine_03
head < neck_01
ik_foot_root < root
""" + mirrored("""
clavicle_l < spine_03
upperarm_l < clavicle_l
upperarm_twist_01_l < upperarm_l
lowerarm_l < upperarm_l
lowerarm_twist_01_l < lowerarm_l
hand_l < lowerarm_l
thumb_01_l < hand_l
middle_01_l < hand_l
thigh_l < pelvis
thigh_twist_01_l < thigh_l
calf_l < thigh_l
calf_twist_01_l < calf_l
foot_l < calf_l
ball_l < foot_l
ik_foot_l < ik_foot_root
""", "_l", "_r")

BIPED = """
Bip01
Bip01 Pelvis < Bip01
Bip01 Spine < Bip01 Pelvis
Bip01 Spine1 < Bip01 Spine
Bip01 Neck < Bip01 Spine1
Bip01 Head < Bip01 Neck
Bip01 HeadNub < Bip01 Head
""" + mirrored("""
Bip01 L Clavicle < Bip01 Neck
Bip01 L UpperArm < Bip01 L Clavicle
Bip01 L Forearm < Bip01 L UpperArm
Bip01 L Hand < Bip01 L Forearm
Bip01 L Finger0 < Bip01 L Hand
Bip01 L Finger1 < Bip01 L Hand
Bip01 L Finger2 < Bip01 L Hand
Bip01 L Finger3 < Bip01 L Hand
Bip01 L Finger4 < Bip01 L Hand
Bip01 L Thigh < Bip01 Spine
Bip01 L Calf < Bip01 L Thigh
Bip01 L Foot < Bip01 L Calf
Bip01 L Toe0 < Bip01 L Foot
Bip01 L Toe0Nub < Bip01 L Toe0
""", " L ", " R ")

SMPL = """
Pelvis
L_Hip < Pelvis
R_Hip < Pelvis
Spine1 < Pelvis
L_Knee < L_Hip
R_Knee < R_Hip
Spine2 < Spine1
L_Ankle < L_Knee
R_Ankle < R_Knee
Spine3 < Spine2
L_Foot < L_Ankle
R_Foot < R_Ankle
Neck < Spine3
L_Collar < Spine3
R_Collar < Spine3
Head < Neck
L_Shoulder < L_Collar
R_Shoulder < R_Collar
L_Elbow < L_Shoulder
R_Elbow < R_Shoulder
L_Wrist < L_Elbow
R_Wrist < R_Elbow
L_Hand < L_Wrist
R_Hand < R_Wrist
"""

RIGIFY = """
DEF-spine
DEF-spine.001 < DEF-spine
DEF-spine.002 < DEF-spine.001
DEF-spine.003 < DEF-spine.002
DEF-spine.004 < DEF-spine.003
DEF-spine.005 < DEF-spine.004
DEF-spine.006 < DEF-spine.005
""" + mirrored("""
DEF-pelvis.L < DEF-spine
DEF-thigh.L < DEF-spine
DEF-thigh.L.001 < DEF-thigh.L
DEF-shin.L < DEF-thigh.L.001
DEF-shin.L.001 < DEF-shin.L
DEF-foot.L < DEF-shin.L.001
DEF-toe.L < DEF-foot.L
DEF-shoulder.L < DEF-spine.003
DEF-upper_arm.L < DEF-shoulder.L
DEF-upper_arm.L.001 < DEF-upper_arm.L
DEF-forearm.L < DEF-upper_arm.L.001
DEF-forearm.L.001 < DEF-forearm.L
DEF-hand.L < DEF-forearm.L.001
DEF-thumb.01.L < DEF-hand.L
DEF-f_middle.01.L < DEF-hand.L
DEF-f_middle.02.L < DEF-f_middle.01.L
""", ".L", ".R")

UNDERSCORE = """
Hips
Spine < Hips
Chest < Spine
UpperChest < Chest
Neck < UpperChest
Head < Neck
""" + mirrored("""
Shoulder_L < UpperChest
UpperArm_L < Shoulder_L
LowerArm_L < UpperArm_L
Hand_L < LowerArm_L
UpperLeg_L < Hips
LowerLeg_L < UpperLeg_L
Foot_L < LowerLeg_L
Toes_L < Foot_L
""", "_L", "_R")

BLENDER = """
pelvis
spine < pelvis
chest < spine
neck < chest
head < neck
""" + mirrored("""
clavicle.L < chest
upperarm.L < clavicle.L
forearm.L < upperarm.L
hand.L < forearm.L
thigh.L < pelvis
shin.L < thigh.L
foot.L < shin.L
toe.L < foot.L
""", ".L", ".R")


def expected(centre: dict[str, str], left: dict[str, str], left_word: str,
             right_word: str) -> dict[str, str]:
    out = dict(centre)
    out.update(sided("left", **left))
    out.update(sided("right", **{k: v.replace(left_word, right_word) for k, v in left.items()}))
    return out


CASES = {
    "mixamo": (MIXAMO, expected(
        {"pelvis": "mixamorig:Hips", "spine": "mixamorig:Spine", "chest": "mixamorig:Spine1",
         "neck": "mixamorig:Neck", "head": "mixamorig:Head", "head_top": "mixamorig:HeadTop_End"},
        {"clavicle": "mixamorig:LeftShoulder", "shoulder": "mixamorig:LeftArm",
         "elbow": "mixamorig:LeftForeArm", "wrist": "mixamorig:LeftHand",
         "hand": "mixamorig:LeftHandMiddle1", "hip": "mixamorig:LeftUpLeg",
         "knee": "mixamorig:LeftLeg", "ankle": "mixamorig:LeftFoot",
         "toe": "mixamorig:LeftToeBase"}, "Left", "Right")),
    "unreal": (UNREAL, expected(
        {"pelvis": "pelvis", "spine": "spine_01", "chest": "spine_02", "neck": "neck_01",
         "head": "head"},
        {"clavicle": "clavicle_l", "shoulder": "upperarm_l", "elbow": "lowerarm_l",
         "wrist": "hand_l", "hand": "middle_01_l", "hip": "thigh_l", "knee": "calf_l",
         "ankle": "foot_l", "toe": "ball_l"}, "_l", "_r")),
    "biped": (BIPED, expected(
        {"pelvis": "Bip01 Pelvis", "spine": "Bip01 Spine", "chest": "Bip01 Spine1",
         "neck": "Bip01 Neck", "head": "Bip01 Head", "head_top": "Bip01 HeadNub"},
        {"clavicle": "Bip01 L Clavicle", "shoulder": "Bip01 L UpperArm",
         "elbow": "Bip01 L Forearm", "wrist": "Bip01 L Hand", "hand": "Bip01 L Finger2",
         "hip": "Bip01 L Thigh", "knee": "Bip01 L Calf", "ankle": "Bip01 L Foot",
         "toe": "Bip01 L Toe0"}, " L ", " R ")),
    "smpl": (SMPL, expected(
        {"pelvis": "Pelvis", "spine": "Spine1", "chest": "Spine2", "neck": "Neck",
         "head": "Head"},
        {"clavicle": "L_Collar", "shoulder": "L_Shoulder", "elbow": "L_Elbow",
         "wrist": "L_Wrist", "hand": "L_Hand", "hip": "L_Hip", "knee": "L_Knee",
         "ankle": "L_Ankle", "toe": "L_Foot"}, "L_", "R_")),
    "rigify": (RIGIFY, expected(
        {"pelvis": "DEF-spine", "spine": "DEF-spine.001", "chest": "DEF-spine.002",
         "neck": "DEF-spine.004", "head": "DEF-spine.006"},
        {"clavicle": "DEF-shoulder.L", "shoulder": "DEF-upper_arm.L", "elbow": "DEF-forearm.L",
         "wrist": "DEF-hand.L", "hand": "DEF-f_middle.01.L", "hip": "DEF-thigh.L",
         "knee": "DEF-shin.L", "ankle": "DEF-foot.L", "toe": "DEF-toe.L"}, ".L", ".R")),
    "underscore": (UNDERSCORE, expected(
        {"pelvis": "Hips", "spine": "Spine", "chest": "Chest", "neck": "Neck", "head": "Head"},
        {"clavicle": "Shoulder_L", "shoulder": "UpperArm_L", "elbow": "LowerArm_L",
         "wrist": "Hand_L", "hip": "UpperLeg_L", "knee": "LowerLeg_L", "ankle": "Foot_L",
         "toe": "Toes_L"}, "_L", "_R")),
    "blender": (BLENDER, expected(
        {"pelvis": "pelvis", "spine": "spine", "chest": "chest", "neck": "neck",
         "head": "head"},
        {"clavicle": "clavicle.L", "shoulder": "upperarm.L", "elbow": "forearm.L",
         "wrist": "hand.L", "hip": "thigh.L", "knee": "shin.L", "ankle": "foot.L",
         "toe": "toe.L"}, ".L", ".R")),
}


@pytest.mark.parametrize("style", sorted(CASES))
def test_synthetic_rig_styles(style: str) -> None:
    spec, want = CASES[style]
    names, parents = rig(spec)
    result = map_joint_names(names, parents)
    assert result.mapping == want
    assert set(result.missing) == set(CANONICAL_JOINTS) - set(want)
    assert set(result.unmapped) == set(names) - set(want.values())


def test_mixamo_spine_placed_by_height_when_offsets_are_given() -> None:
    names, parents = rig(MIXAMO)
    offsets = np.zeros((len(names), 3))
    heights = {"mixamorig:Spine": 0.1, "mixamorig:Spine1": 0.12, "mixamorig:Spine2": 0.14,
               "mixamorig:Neck": 0.16, "mixamorig:Head": 0.1}
    for name, up in heights.items():
        offsets[names.index(name), 1] = up
    for j, name in enumerate(names):
        if "Left" in name or "Right" in name:
            offsets[j, 0] = 0.05 if "Left" in name else -0.05
    result = map_joint_names(names, parents, offsets=offsets)
    # Fractions along hips -> neck: Spine 0.19, Spine1 0.42, Spine2 0.69.
    assert (result.mapping["spine"], result.mapping["chest"]) == ("mixamorig:Spine",
                                                                  "mixamorig:Spine2")


def test_joint_zero_is_a_valid_answer_and_fingers_stay_unmapped() -> None:
    names, parents = rig(MIXAMO)
    result = map_joint_names(names, parents)
    assert result.mapping["pelvis"] == names[0]
    assert "mixamorig:LeftHandThumb1" in result.unmapped


def test_user_mapping_overrides_and_clears() -> None:
    names, parents = rig(MIXAMO)
    user = {"left_hand": "mixamorig:LeftHandIndex1", "head_top": None,
            "chest": "mixamorig:Spine2"}
    result = map_joint_names(names, parents, user)
    assert result.mapping["left_hand"] == "mixamorig:LeftHandIndex1"
    assert "head_top" in result.missing and "mixamorig:HeadTop_End" in result.unmapped
    assert result.mapping["chest"] == "mixamorig:Spine2"


def test_user_mapping_takes_a_source_joint_from_the_automatic_role() -> None:
    names, parents = rig(MIXAMO)
    result = map_joint_names(names, parents, {"spine": "mixamorig:Spine1"})
    assert result.mapping["spine"] == "mixamorig:Spine1"
    assert "chest" in result.missing  # one source joint plays one canonical joint


def test_user_mapping_errors_name_the_file_line_and_entry() -> None:
    names, parents = rig(MIXAMO)
    user = parse_joint_mapping("pelvis: mixamorig:Hips\nleft_wrist: LeftPaw\n", "rig.yaml")
    with pytest.raises(InputError) as caught:
        map_joint_names(names, parents, user)
    assert caught.value.path == "rig.yaml" and caught.value.line == 2
    assert "left_wrist" in str(caught.value) and "LeftPaw" in str(caught.value)
    with pytest.raises(InputError, match="not a canonical joint"):
        map_joint_names(names, parents, {"left_paw": "mixamorig:LeftHand"})


@pytest.mark.parametrize(("names", "parents"), [
    ([], []),
    (["a", "a"], [-1, 0]),
    (["a", "b"], [-1, 1]),
    (["a", "b"], [-1]),
    (["a", "b"], [-1.0, 0.0]),
])
def test_bad_hierarchies_are_refused(names: list[str], parents: list) -> None:
    with pytest.raises(InputError):
        map_joint_names(names, np.array(parents))


def test_bad_offsets_are_refused() -> None:
    names, parents = rig(SMPL)
    with pytest.raises(InputError, match="offsets"):
        map_joint_names(names, parents, offsets=np.zeros((3, 3)))


# What the shared files must map to (test expectations, not tables the matcher uses).
_CMU = {"pelvis": "Hips", "chest": "Spine", "neck": "Neck", "head": "Head",
        **sided("left", clavicle="LeftShoulder", shoulder="LeftArm", elbow="LeftForeArm",
                wrist="LeftHand", hand="LFingers", hip="LeftUpLeg", knee="LeftLeg",
                ankle="LeftFoot", toe="LeftToeBase")}
_AMC2BVH = {"pelvis": "Hips", "chest": "Chest", "neck": "lowerneck", "head": "Head",
            **sided("left", clavicle="LeftCollar", shoulder="LeftShoulder", elbow="LeftElbow",
                    wrist="LeftWrist", hand="LFingers", hip="LeftHip", knee="LeftKnee",
                    ankle="LeftAnkle", toe="LeftToe")}
_FAIR = {"pelvis": "Hips", "spine": "Spine1", "chest": "Spine3", "neck": "Neck", "head": "Head",
         **sided("left", clavicle="LeftShoulder", shoulder="LeftArm", elbow="LeftForeArm",
                 wrist="LeftHand", hand="LeftHandEnd", hip="LeftUpLeg", knee="LeftLeg",
                 ankle="LeftFoot", toe="LeftToeBase")}
_ROKOKO = {**_FAIR, "spine": "Spine1", "chest": "Spine2", "left_hand": "LeftHandMiddle1"}
_MAKEHUMAN = {"pelvis": "root", "spine": "spine03", "chest": "spine01", "neck": "neck01",
              "head": "head",
              **sided("left", clavicle="clavicle.L", shoulder="upperarm01.L",
                      elbow="lowerarm01.L", wrist="wrist.L", hand="finger3-1.L",
                      hip="upperleg01.L", knee="lowerleg01.L", ankle="foot.L", toe="toe3-1.L")}
_SOFT1 = {"pelvis": "Hips", "spine": "Spine2", "chest": "Spine3", "neck": "Neck", "head": "Head",
          **sided("left", clavicle="Clavicle_L", shoulder="UpArm_L", elbow="LoArm_L",
                  wrist="Hand_L", hand="Middle1_L", hip="UpLeg_L", knee="LoLeg_L",
                  ankle="Foot_L", toe="Toe_L")}
SHARED_EXPECTED = {
    "01_01.bvh": _CMU, "cmu1_jumping_jacks.bvh": _AMC2BVH, "fair1_dab.bvh": _FAIR,
    "fair1_jumping.bvh": _FAIR, "fair1_wave_hello.bvh": _FAIR, "fair1_zombie.bvh": _FAIR,
    "rokoko_jesse_dance.bvh": _ROKOKO, "benchmark.bvh": _MAKEHUMAN, "tpose.bvh": _MAKEHUMAN,
    "walk1.bvh": _SOFT1, "zombieWalk1.bvh": _SOFT1, "dance1.bvh": _SOFT1,
}


def _mirror(name: str) -> str:
    for a, b in (("Left", "Right"), (".L", ".R"), ("_L", "_R"), ("LF", "RF")):
        if a in name:
            return name.replace(a, b)
    return name


@pytest.mark.parametrize("path", shared_bvh_files(), ids=lambda p: p.name)
def test_shared_files_map_every_limb_joint(shared_data: Path, path: Path) -> None:
    data = read_bvh(path)
    result = map_joint_names(data.names, data.parents, offsets=data.offsets)
    for side in ("left", "right"):
        for role in LIMBS:
            assert f"{side}_{role}" in result.mapping, (side, role)
    for joint in ("pelvis", "chest", "neck", "head"):
        assert joint in result.mapping
    want = SHARED_EXPECTED.get(path.name)
    if want is None:
        pytest.skip(f"no expected mapping written down for {path.name}")
    for canonical, source in want.items():
        assert result.mapping.get(canonical) == source, canonical
        if canonical.startswith("left_"):
            right = "right_" + canonical[5:]
            assert result.mapping.get(right) == _mirror(source), right
    assert not any("Thumb" in n or "thumb" in n or "finger1" in n
                   for n in result.mapping.values())
