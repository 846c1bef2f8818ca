"""Cartoon characters for synthetic model sheets: proportions, colours and model-sheet poses.

A :class:`CharacterDesign` says what a character looks like (a :class:`BodyShape` away from
the template's, flat colours per body region, sleeve and trouser lengths) and how it stands on
the sheet: a front pose with the arms out in an A-pose so every limb separates from the torso,
and optionally a different side-view pose (a stride or a gesture), as real sheets often draw.
Poses are joint Euler angles like :class:`sheetanim.motion._keyframes.KeyPose` angles (intrinsic
'XYZ', degrees).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.skeleton import CANONICAL_JOINTS, Skeleton
from sheetanim.template import BodyShape

#: Colour regions of a character, in palette order.
REGIONS: tuple[str, ...] = ("skin", "shirt", "trousers", "shoes", "hair")

Angles = Mapping[str, tuple[float, float, float]]


def _a_pose(arm_out: float, elbow: float = 12.0, leg_out: float = 5.0) -> dict:
    """Model-sheet A-pose: arms ``arm_out`` degrees out from hanging straight down."""
    lower = 90.0 - arm_out  # shoulder Z rotation that lowers the T-pose arm
    return {
        "left_shoulder": (0.0, 0.0, -lower), "right_shoulder": (0.0, 0.0, lower),
        "left_elbow": (0.0, -elbow, 0.0), "right_elbow": (0.0, elbow, 0.0),
        "left_wrist": (0.0, 0.0, -8.0), "right_wrist": (0.0, 0.0, 8.0),
        # Legs apart, feet turned back flat on the ground.
        "left_hip": (0.0, 0.0, leg_out), "right_hip": (0.0, 0.0, -leg_out),
        "left_ankle": (0.0, 0.0, -leg_out), "right_ankle": (0.0, 0.0, leg_out),
    }


#: Named side-view poses that differ from the front pose.
SIDE_POSES: Mapping[str, Angles] = MappingProxyType({
    # Mid-stride, arms swinging against the legs (left leg forward, left arm back).
    "stride": MappingProxyType({
        "spine": (4.0, 0.0, 0.0), "neck": (-4.0, 0.0, 0.0),
        "left_hip": (-30.0, 0.0, 2.0), "left_knee": (12.0, 0.0, 0.0),
        "left_ankle": (8.0, 0.0, 0.0),
        "right_hip": (18.0, 0.0, -2.0), "right_knee": (32.0, 0.0, 0.0),
        "right_ankle": (12.0, 0.0, 0.0),
        "left_shoulder": (24.0, 0.0, -76.0), "right_shoulder": (-28.0, 0.0, 76.0),
        "left_elbow": (0.0, -18.0, 0.0), "right_elbow": (0.0, 30.0, 0.0),
    }),
    # Pointing forward with the right arm, weight on the right leg, head turned up a little.
    "gesture": MappingProxyType({
        "neck": (-4.0, 0.0, 0.0), "head": (-8.0, 0.0, 0.0), "chest": (-4.0, 0.0, 0.0),
        "right_shoulder": (-80.0, 0.0, 80.0), "right_elbow": (0.0, 15.0, 0.0),
        "left_shoulder": (18.0, 0.0, -76.0), "left_elbow": (0.0, -35.0, 0.0),
        "left_hip": (-14.0, 0.0, 3.0), "left_knee": (24.0, 0.0, 0.0),
        "left_ankle": (-4.0, 0.0, -3.0),
        "right_hip": (4.0, 0.0, -3.0), "right_ankle": (-4.0, 0.0, 3.0),
    }),
})


def _check_angles(angles: Angles, argument: str) -> Mapping[str, tuple[float, float, float]]:
    out = {}
    for name, value in angles.items():
        if name not in CANONICAL_JOINTS:
            raise InputError(f"unknown joint {name!r}; expected canonical joint names",
                             argument=argument)
        v = tuple(float(x) for x in value)
        if len(v) != 3 or not np.all(np.isfinite(v)):
            raise InputError(f"expected three finite angles for {name!r}, got {value!r}",
                             argument=argument)
        out[name] = v
    return MappingProxyType(out)


def angles_to_rotations(angles: Angles) -> np.ndarray:
    """(J, 4) float64 local rotations (scalar-last quaternions); unnamed joints stay at rest."""
    rotations = np.tile([0.0, 0.0, 0.0, 1.0], (len(CANONICAL_JOINTS), 1))
    for name, value in angles.items():
        rotations[CANONICAL_JOINTS.index(name)] = Rotation.from_euler(
            "XYZ", value, degrees=True).as_quat()
    return rotations


def _body_part(name: str) -> str:
    return name.removeprefix("left_").removeprefix("right_")


def rest_point_regions(points: np.ndarray, bones: np.ndarray, skeleton: Skeleton,
                       shape: BodyShape, design: CharacterDesign) -> np.ndarray:
    """Colour region of surface points of the rest-pose (T-pose) body.

    Seams are cut by planes in rest space (the collar at the neck joint, the waist at the
    spine joint, sleeve and trouser ends at fractions along the straight T-pose limbs, the
    shoe tops just above the ankles), so they run smoothly across the triangles instead of
    following the zigzag of face-bone boundaries.

    Parameters
    ----------
    points : (N, 3) float64
        Points on the rest-pose surface.
    bones : (N,) int
        Bone each point belongs to (decides the body part: torso, arm, leg, head).
    skeleton : Skeleton
        Rest skeleton of the body.
    shape : BodyShape
        The body's girths (the head's size for the hairline at the back).
    design : CharacterDesign

    Returns
    -------
    (N,) int64
        Indices into :data:`REGIONS`.
    """
    p = np.asarray(points, dtype=np.float64)
    rest = skeleton.rest_positions
    j = {name: k for k, name in enumerate(CANONICAL_JOINTS)}
    part = np.array([_body_part(n) for n in CANONICAL_JOINTS])[np.asarray(bones)]
    skin_, shirt, trousers, shoes, hair = range(len(REGIONS))
    region = np.full(len(p), skin_, dtype=np.int64)
    torso = np.isin(part, ("pelvis", "spine", "chest", "clavicle"))
    region[torso] = np.where(p[torso, 1] < rest[j["spine"], 1], trousers, shirt)
    neck = np.isin(part, ("neck", "head"))
    # A round crew collar, lower in front than at the back.
    neck_r = float(shape.front_radii[j["neck"], 0])
    front = np.clip((p[:, 2] - rest[j["neck"], 2]) / neck_r, 0.0, 1.0)
    centre = rest[j["neck"], 1] + 0.3 * neck_r
    depth = (0.3 + 0.6 * front) * neck_r
    collar = (p[:, 0] / (1.5 * neck_r)) ** 2 + (np.minimum(p[:, 1] - centre, 0.0) / depth) ** 2 < 1
    region[torso & collar] = skin_
    arm = np.isin(part, ("shoulder", "elbow", "wrist"))
    along_arm = np.interp(np.abs(p[:, 0]), [rest[j["left_shoulder"], 0],
                                            rest[j["left_elbow"], 0], rest[j["left_wrist"], 0]],
                          [0.0, 1.0, 2.0], left=-1.0, right=3.0)
    region[arm & (along_arm < design.sleeve_length)] = shirt
    leg = np.isin(part, ("hip", "knee", "ankle"))
    ys = [rest[j["left_ankle"], 1], rest[j["left_knee"], 1], rest[j["left_hip"], 1]]
    along_leg = 2.0 - np.interp(p[:, 1], ys, [0.0, 1.0, 2.0], left=-1.0, right=3.0)
    region[leg & (along_leg < design.trouser_length)] = trousers
    ankle = j["left_ankle"]
    shoe_top = rest[ankle, 1] + 0.5 * shape.front_radii[ankle, 0]
    region[leg & (p[:, 1] < shoe_top)] = shoes
    head = j["head"]
    length = float(skeleton.bone_lengths[head])
    up = (p[:, 1] - rest[head, 1]) / length
    back = -(p[:, 2] - rest[head, 2]) / max(float(shape.side_radii[head].mean()), 1e-9)
    # The hairline drops smoothly from the forehead (back <= -0.2) to the nape (back >= 0.6).
    drop = np.clip((back + 0.2) / 0.8, 0.0, 1.0)
    region[neck & (up > design.hairline * (1.0 - drop) + 0.05 * drop)] = hair
    return region


def _shape(factors: Mapping[str, tuple[float, float, float]]) -> BodyShape:
    """The default body with (length, front, side) factors per bone.

    Bare names mean both sides (``"shoulder"`` scales ``left_shoulder`` and ``right_shoulder``).
    """
    shape = BodyShape.default()
    for bone, (length, front, side) in factors.items():
        names = [bone] if bone in CANONICAL_JOINTS else [f"left_{bone}", f"right_{bone}"]
        for name in names:
            shape = shape.scaled(name, length, front, side)
    return shape


@dataclass(frozen=True, eq=False)
class CharacterDesign:
    """A cartoon character to draw on a synthetic model sheet.

    Parameters
    ----------
    name : str
    shape : BodyShape
        Proportions (bone lengths and girths), usually far from ``BodyShape.default()``.
    colours : mapping of str to (3,) int
        Flat RGB colour of each region in :data:`REGIONS`: skin (head, neck, bare arms and
        legs), shirt (spine, chest, clavicles, sleeves), trousers (pelvis and legs), shoes
        (feet), hair (top and back of the head).
    front_angles : mapping of str to (3,) float
        Front-view pose: joint -> intrinsic 'XYZ' Euler angles, degrees.
    side_angles : mapping of str to (3,) float, optional
        Side-view pose when it differs from the front pose.
    sleeve_length : float
        How far the shirt covers the arm, in bones: 0 sleeveless, 1 to the elbow, 2 to the
        wrist.
    trouser_length : float
        How far the trousers cover the leg, in bones: 1 to the knee, 2 to the ankle.
    hairline : float
        Fraction of the head bone (neck end 0, top 1) above which the front of the head is hair.
    """

    name: str
    shape: BodyShape
    colours: Mapping[str, tuple[int, int, int]]
    front_angles: Angles = field(default_factory=lambda: MappingProxyType(_a_pose(30.0)))
    side_angles: Angles | None = None
    sleeve_length: float = 1.0
    trouser_length: float = 2.0
    hairline: float = 0.55

    def __post_init__(self) -> None:
        if not isinstance(self.shape, BodyShape):
            raise InputError(f"expected a BodyShape, got {type(self.shape).__name__}",
                             argument="shape")
        colours = {}
        for region in REGIONS:
            if region not in self.colours:
                raise InputError(f"expected a colour for every region {REGIONS}; "
                                 f"{region!r} is missing", argument="colours")
            rgb = tuple(int(c) for c in self.colours[region])
            if len(rgb) != 3 or not all(0 <= c <= 255 for c in rgb):
                raise InputError(f"expected an RGB triple in 0..255 for {region!r}, got "
                                 f"{self.colours[region]!r}", argument="colours")
            colours[region] = rgb
        object.__setattr__(self, "colours", MappingProxyType(colours))
        object.__setattr__(self, "front_angles", _check_angles(self.front_angles,
                                                               "front_angles"))
        if self.side_angles is not None:
            object.__setattr__(self, "side_angles", _check_angles(self.side_angles,
                                                                  "side_angles"))
        for name, hi in (("sleeve_length", 2.0), ("trouser_length", 2.0), ("hairline", 1.0)):
            value = getattr(self, name)
            if not 0.0 <= value <= hi:
                raise InputError(f"expected a value in [0, {hi}], got {value!r}", argument=name)

    @property
    def palette(self) -> np.ndarray:
        """(len(REGIONS), 3) uint8: region colours in :data:`REGIONS` order."""
        return np.array([self.colours[r] for r in REGIONS], dtype=np.uint8)

    @classmethod
    def preset(cls, name: str) -> CharacterDesign:
        """A bundled character: ``'hero'``, ``'chibi'``, ``'lanky'`` or ``'heavy'``."""
        if name not in _PRESETS:
            raise InputError(f"unknown preset {name!r}; expected one of "
                             f"{', '.join(PRESET_NAMES)}", argument="name")
        return _PRESETS[name]()


def _hero() -> CharacterDesign:
    shape = _shape({
        "head": (1.35, 1.45, 1.4), "neck": (0.8, 1.1, 1.1),
        "chest": (1.0, 1.15, 1.1), "clavicle": (1.25, 1.1, 1.1),
        "shoulder": (0.95, 1.15, 1.15), "elbow": (0.95, 1.1, 1.1),
        "wrist": (1.2, 1.4, 1.25), "pelvis": (1.0, 0.95, 1.0),
        "hip": (0.95, 1.05, 1.05), "knee": (0.95, 1.05, 1.05), "ankle": (1.2, 1.3, 1.4),
    })
    return CharacterDesign(
        name="hero", shape=shape,
        colours={"skin": (240, 198, 158), "shirt": (204, 62, 50), "trousers": (56, 84, 148),
                 "shoes": (96, 62, 42), "hair": (74, 48, 32)},
        front_angles=_a_pose(32.0), side_angles=SIDE_POSES["stride"],
        sleeve_length=0.55, trouser_length=2.0, hairline=0.5)


def _chibi() -> CharacterDesign:
    shape = _shape({
        "head": (2.0, 2.3, 2.0), "neck": (0.4, 1.2, 1.2),
        "spine": (0.7, 1.05, 1.1), "chest": (0.7, 1.0, 1.05), "pelvis": (0.8, 1.0, 1.05),
        "clavicle": (0.8, 1.3, 1.3),
        "shoulder": (0.55, 1.35, 1.35), "elbow": (0.55, 1.35, 1.35), "wrist": (0.8, 1.7, 1.4),
        "hip": (0.45, 1.2, 1.2), "knee": (0.45, 1.3, 1.3), "ankle": (1.0, 1.5, 1.6),
    })
    return CharacterDesign(
        name="chibi", shape=shape,
        colours={"skin": (252, 216, 190), "shirt": (246, 196, 62), "trousers": (62, 150, 150),
                 "shoes": (200, 58, 62), "hair": (232, 122, 58)},
        front_angles=_a_pose(40.0, elbow=8.0, leg_out=7.0),
        sleeve_length=0.7, trouser_length=0.8, hairline=0.45)


def _lanky() -> CharacterDesign:
    shape = _shape({
        "head": (0.9, 0.85, 0.85), "neck": (1.5, 0.8, 0.8),
        "spine": (1.15, 0.8, 0.8), "chest": (1.15, 0.85, 0.8), "pelvis": (1.0, 0.8, 0.85),
        "clavicle": (1.0, 0.8, 0.8),
        "shoulder": (1.3, 0.62, 0.62), "elbow": (1.3, 0.62, 0.62), "wrist": (1.2, 0.9, 0.9),
        "hip": (1.3, 0.6, 0.6), "knee": (1.3, 0.58, 0.58), "ankle": (1.25, 0.8, 0.9),
    })
    return CharacterDesign(
        name="lanky", shape=shape,
        colours={"skin": (204, 152, 112), "shirt": (92, 160, 92), "trousers": (112, 92, 132),
                 "shoes": (44, 40, 40), "hair": (34, 30, 30)},
        front_angles=_a_pose(25.0, elbow=15.0, leg_out=4.0), side_angles=SIDE_POSES["gesture"],
        sleeve_length=2.0, trouser_length=2.0, hairline=0.6)


def _heavy() -> CharacterDesign:
    shape = _shape({
        "head": (1.1, 1.15, 1.1), "neck": (0.6, 1.5, 1.5),
        "spine": (1.0, 1.6, 1.7), "chest": (1.0, 1.5, 1.55), "pelvis": (1.0, 1.55, 1.5),
        "clavicle": (1.6, 1.4, 1.4),
        "shoulder": (0.95, 1.6, 1.6), "elbow": (0.95, 1.55, 1.55), "wrist": (1.1, 1.45, 1.3),
        "hip": (0.85, 1.55, 1.55), "knee": (0.85, 1.5, 1.5), "ankle": (1.1, 1.4, 1.5),
    })
    return CharacterDesign(
        name="heavy", shape=shape,
        colours={"skin": (226, 174, 132), "shirt": (132, 82, 160), "trousers": (172, 152, 102),
                 "shoes": (58, 50, 48), "hair": (150, 150, 156)},
        front_angles=_a_pose(42.0, elbow=10.0, leg_out=7.0),
        sleeve_length=0.9, trouser_length=2.0, hairline=0.62)


_PRESETS = {"hero": _hero, "chibi": _chibi, "lanky": _lanky, "heavy": _heavy}

#: Names accepted by :meth:`CharacterDesign.preset`.
PRESET_NAMES: tuple[str, ...] = tuple(_PRESETS)
