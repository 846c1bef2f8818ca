"""Read a body part and a side out of one joint name, whatever rig convention wrote it.

Handles, among others, ``LeftUpLeg`` / ``mixamorig:LeftArm`` (Mixamo, Rokoko, FAIR),
``LHipJoint`` / ``lhand`` (CMU), ``upperleg01.L`` / ``toe1-1.L`` (MakeHuman), ``UpArm_L`` /
``__Clavicle_L`` (MakeHuman soft1), ``thigh_l`` / ``calf_twist_01_l`` (Unreal),
``Bip01 L Thigh`` (3ds Max Biped), ``L_Hip`` (SMPL) and ``DEF-thigh.L`` (Rigify).

A label only says what a name *suggests*; which joint of a limb chain plays which canonical
role is decided with the hierarchy in :mod:`sheetanim.motion._joint_names`. Hand-written:
no library parses rig naming conventions.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import Enum
from functools import lru_cache


class Part(Enum):
    """What a joint name suggests. ``*_WEAK`` labels depend on what else the limb has."""

    PELVIS = "pelvis"
    SPINE = "spine"
    NECK = "neck"
    HEAD = "head"
    HEAD_TOP = "head_top"
    CLAVICLE = "clavicle"
    SHOULDER_WEAK = "shoulder"  # clavicle in CMU/Mixamo, the shoulder joint in SMPL
    UPPER_ARM = "upper_arm"
    FOREARM = "forearm"
    WRIST = "wrist"
    HAND_WEAK = "hand"  # the wrist joint in Mixamo, a palm joint below a 'wrist' elsewhere
    HAND_END = "hand_end"
    FINGER = "finger"
    THIGH = "thigh"
    HIP_WEAK = "hip"  # the hip joint (amc2bvh LeftHip) or a pelvis-side bone (LHipJoint)
    SHIN = "shin"
    ANKLE = "ankle"
    FOOT_WEAK = "foot"  # the ankle in Mixamo, the ball of the foot in SMPL (below L_Ankle)
    TOE = "toe"
    TOE_WEAK = "metatarsal"
    HELPER = "helper"  # twist, roll, IK, mechanism and connector bones: never mapped
    OTHER = "other"


class Side(Enum):
    """Body side a name carries."""

    CENTRE = 0
    LEFT = 1
    RIGHT = 2


@dataclass(frozen=True)
class JointLabel:
    """What one joint name says.

    Parameters
    ----------
    part : Part
    side : Side
    words : tuple of str
        Lower-case words of the name, without side words, numbers and prefixes.
    numbers : tuple of int
        Numbers in the name in order (``finger3-1`` gives ``(3, 1)``).
    finger : str or None
        ``thumb``, ``index``, ``middle``, ``ring`` or ``pinky`` when the name says so.
    """

    part: Part
    side: Side
    words: tuple[str, ...]
    numbers: tuple[int, ...]
    finger: str | None = None


_LEFT = frozenset({"left", "l", "lf", "lft"})
_RIGHT = frozenset({"right", "r", "rt", "rgt"})
# Words that say nothing about the part.
_FILLER = frozenset({"joint", "jnt", "jt", "bone", "bn", "bip", "def", "mixamorig", "b", "j",
                     "deform", "skin", "sk", "mixamo", "rig", "character", "c"})
_HELPER_WORDS = frozenset({"twist", "roll", "ik", "fk", "pole", "target", "helper", "ctrl",
                           "control", "mch", "org", "share", "aux", "corrective", "tweak",
                           "vis", "wgt", "pv", "driver", "offset", "null", "locator"})
_FINGER_NAMES = {"thumb": "thumb", "index": "index", "pointer": "index", "middle": "middle",
                 "ring": "ring", "pinky": "pinky", "pinkie": "pinky", "little": "pinky"}
_FINGER_WORDS = frozenset(set(_FINGER_NAMES) | {"finger", "fingers", "metacarpal", "knuckle",
                                                "carpal", "phalanx", "digit"})
_FACE_WORDS = frozenset({"jaw", "eye", "eyes", "tongue", "teeth", "tooth", "brow", "lip", "lips",
                         "cheek", "ear", "nose", "mouth", "eyelid", "lid", "chin", "breast",
                         "oris", "levator", "risorius", "temporalis", "oculi", "orbicularis",
                         "special", "face", "hair", "eyebrow"})
_SPINE_WORDS = frozenset({"spine", "back", "chest", "torso", "abdomen", "waist",
                          "belly", "stomach", "thorax", "lumbar", "thoracic", "ribcage", "ribs",
                          "trunk"})
_PELVIS_WORDS = frozenset({"hips", "pelvis", "root", "cog", "center", "centre", "hip"})
_END_WORDS = frozenset({"end", "top", "nub", "site", "tip"})
# Pieces that compound words ('lowerback', 'uparm', 'lhand', 'headtop') are split into.
_VOCABULARY = frozenset(
    _LEFT | _RIGHT | _FILLER | _HELPER_WORDS | _FINGER_WORDS | _FACE_WORDS | _SPINE_WORDS
    | _PELVIS_WORDS | _END_WORDS
    | {"up", "upper", "lo", "low", "lower", "fore", "arm", "leg", "hand", "foot", "toe", "toes",
       "base", "head", "neck", "shoulder", "collar", "clavicle", "clav", "elbow", "wrist",
       "knee", "ankle", "thigh", "shin", "calf", "ball", "in", "heel", "humerus", "femur",
       "tibia", "radius", "ulna", "palm", "metatarsal", "forearm", "upperarm", "collarbone"}
)
_CAMEL = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")
_HELPER_PREFIXES = ("__", "MCH-", "ORG-", "WGT-", "VIS-", "IK-", "ik_")
_STRIPPED_PREFIXES = ("DEF-",)
_BIPED_PREFIX = re.compile(r"^bip\d+[\s_]*", re.IGNORECASE)  # 3ds Max: 'Bip01 L Thigh'


@lru_cache(maxsize=4096)
def _split_compound(word: str) -> tuple[str, ...]:
    """Fewest vocabulary pieces that spell ``word`` (a side letter may lead); else ``word``."""
    if word in _VOCABULARY or not word.isalpha():
        return (word,)
    n = len(word)
    best: list[tuple[str, ...] | None] = [None] * (n + 1)
    best[0] = ()
    for end in range(1, n + 1):
        for start in range(end):
            head = best[start]
            piece = word[start:end]
            if head is None or piece not in _VOCABULARY:
                continue
            if len(piece) == 1 and not (start == 0 and piece in ("l", "r")):
                continue
            candidate = head + (piece,)
            if best[end] is None or len(candidate) < len(best[end]):  # type: ignore[arg-type]
                best[end] = candidate
    return best[n] if best[n] else (word,)


def name_words(name: str) -> tuple[tuple[str, ...], bool]:
    """Lower-case words of a joint name and whether a prefix marks it a helper bone.

    Namespaces (``mixamorig:``, ``Armature|``), the Biped ``Bip01`` and the Rigify ``DEF-``
    prefixes are dropped.
    """
    bare = _BIPED_PREFIX.sub("", re.split(r"[:|]", name)[-1])
    helper = bare.startswith(_HELPER_PREFIXES)
    for prefix in _HELPER_PREFIXES + _STRIPPED_PREFIXES:
        if bare.startswith(prefix):
            bare = bare[len(prefix):]
    words: list[str] = []
    for chunk in re.split(r"[\s_.\-]+", bare):
        for piece in _CAMEL.findall(chunk):
            words.extend(_split_compound(piece.lower()))
    return tuple(words), helper


def _has(words: tuple[str, ...], *phrase: str) -> bool:
    k = len(phrase)
    return any(words[i:i + k] == phrase for i in range(len(words) - k + 1))


def _part(content: tuple[str, ...], side: Side) -> Part:
    """The part a name's content words suggest, most specific rule first."""
    w = set(content)
    if not content:
        return Part.OTHER
    if w & _HELPER_WORDS:
        return Part.HELPER
    if w & _FACE_WORDS:
        return Part.OTHER
    if w & _FINGER_WORDS:
        return Part.FINGER
    if "head" in w and w & _END_WORDS:
        return Part.HEAD_TOP
    if "metatarsal" in w:
        return Part.TOE_WEAK
    if w & {"toe", "toes", "ball"}:
        return Part.TOE
    if "ankle" in w:
        return Part.ANKLE
    if "heel" in w:
        return Part.OTHER
    if "foot" in w:
        return Part.TOE if w & _END_WORDS else Part.FOOT_WEAK
    if w & {"knee", "shin", "calf", "tibia"} or _has(content, "lo", "leg") \
            or _has(content, "low", "leg") or _has(content, "lower", "leg") \
            or _has(content, "leg", "lower"):
        return Part.SHIN
    if w & {"thigh", "femur"} or _has(content, "up", "leg") or _has(content, "upper", "leg") \
            or _has(content, "leg", "upper"):
        return Part.THIGH
    if "leg" in w:
        return Part.SHIN  # a bare 'Leg' is the shin (Mixamo, CMU): its thigh is 'UpLeg'
    if "wrist" in w:
        return Part.WRIST
    if "hand" in w or "palm" in w:
        return Part.HAND_END if w & _END_WORDS else Part.HAND_WEAK
    if w & {"forearm", "elbow", "radius", "ulna"} or _has(content, "fore", "arm") \
            or _has(content, "lo", "arm") or _has(content, "low", "arm") \
            or _has(content, "lower", "arm") or _has(content, "arm", "lower"):
        return Part.FOREARM
    if w & {"upperarm", "humerus", "arm"}:
        return Part.UPPER_ARM  # a bare 'Arm' is the upper arm (Mixamo, CMU)
    if w & {"clavicle", "collar", "clav", "collarbone"}:
        return Part.CLAVICLE
    if "shoulder" in w:
        return Part.SHOULDER_WEAK
    if "neck" in w:
        return Part.NECK
    if "head" in w:
        return Part.HEAD
    if "hip" in w and side is not Side.CENTRE:
        return Part.HIP_WEAK
    if w & _PELVIS_WORDS:
        return Part.OTHER if side is not Side.CENTRE else Part.PELVIS
    if w & _SPINE_WORDS:
        return Part.SPINE
    return Part.OTHER


def label_joint(name: str) -> JointLabel:
    """Part, side, words and numbers of one joint name.

    Examples
    --------
    >>> label_joint("mixamorig:LeftForeArm").part
    <Part.FOREARM: 'forearm'>
    >>> label_joint("Bip01 R Thigh").side
    <Side.RIGHT: 2>
    """
    words, helper = name_words(name)
    side = Side.CENTRE
    content: list[str] = []
    numbers: list[int] = []
    for word in words:
        if word.isdigit():
            numbers.append(int(word))
        elif word in _LEFT and side is Side.CENTRE:
            side = Side.LEFT
        elif word in _RIGHT and side is Side.CENTRE:
            side = Side.RIGHT
        elif word not in _FILLER:
            content.append(word)
    part = Part.HELPER if helper else _part(tuple(content), side)
    finger = next((_FINGER_NAMES[w] for w in content if w in _FINGER_NAMES), None)
    return JointLabel(part, side, tuple(content), tuple(numbers), finger)
