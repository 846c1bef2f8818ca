"""Retargeting by bone directions: synthetic rigs with known answers, then every shared BVH."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData, read_bvh
from sheetanim.motion._joint_names import map_joint_names
from sheetanim.motion._retarget import Retargeted, retarget
from sheetanim.skeleton import canonical_skeleton
from tests.shared_files import shared_bvh_files

# Canonical joint -> a Mixamo name, to build synthetic BVH rigs from the canonical skeleton.
_MIXAMO = {
    "pelvis": "Hips", "spine": "Spine", "chest": "Spine1", "neck": "Neck", "head": "Head",
    "head_top": "HeadTop_End", "left_clavicle": "LeftShoulder", "left_shoulder": "LeftArm",
    "left_elbow": "LeftForeArm", "left_wrist": "LeftHand", "left_hand": "LeftHandMiddle1",
    "right_clavicle": "RightShoulder", "right_shoulder": "RightArm",
    "right_elbow": "RightForeArm", "right_wrist": "RightHand", "right_hand": "RightHandMiddle1",
    "left_hip": "LeftUpLeg", "left_knee": "LeftLeg", "left_ankle": "LeftFoot",
    "left_toe": "LeftToeBase", "right_hip": "RightUpLeg", "right_knee": "RightLeg",
    "right_ankle": "RightFoot", "right_toe": "RightToeBase",
}
# (parent, child) bones whose both ends are source joints: retargeted exactly.
EXACT_BONES = [(f"{s}_{a}", f"{s}_{b}") for s in ("left", "right")
               for a, b in (("shoulder", "elbow"), ("elbow", "wrist"), ("hip", "knee"),
                            ("knee", "ankle"), ("wrist", "hand"), ("ankle", "toe"))]
EXACT_BONES += [("chest", "neck"), ("neck", "head"), ("left_clavicle", "left_shoulder"),
                ("right_clavicle", "right_shoulder")]
EXACT_TOLERANCE_DEG = 0.5
# Hip centre -> neck runs through the canonical pelvis, spine and chest bones, whose lengths
# and bends differ from the source's (where a rig puts its root joint varies: CMU's Hips sit
# 10 cm above the hip joints, MakeHuman's root in front of the pelvis, so the trunk is
# measured from the hip centre). Measured at most 4.5 degrees (dance1), mostly under 1.
TRUNK_TOLERANCE_DEG = 6.0


def synthetic_bvh(rest_turn: Rotation, frame_turns: Rotation, scale: float = 100.0,
                  root_path: np.ndarray | None = None) -> BvhData:
    """A Mixamo-named BVH built from the canonical skeleton.

    Its rest offsets are the canonical ones in centimetres turned by ``rest_turn`` (a rest
    pose that need not stand up), and each frame turns the root by ``frame_turns`` with all
    other joints at zero rotation, so every frame's pose is the canonical T-pose turned by
    ``frame_turns * rest_turn``.
    """
    sk = canonical_skeleton()
    offsets = rest_turn.apply(sk.offsets * scale)
    offsets[0] = 0.0
    frames = len(frame_turns)
    root = np.zeros((frames, 3)) if root_path is None else root_path
    channels = [("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")]
    channels += [("Zrotation", "Xrotation", "Yrotation")] * (len(sk) - 1)
    motion = np.zeros((frames, 6 + 3 * (len(sk) - 1)))
    motion[:, :3] = root + frame_turns.apply(rest_turn.apply(sk.rest_positions[0] * scale))
    motion[:, 3:6] = frame_turns.as_euler("ZXY", degrees=True)
    end_sites = np.full((len(sk), 3), np.nan)
    return BvhData(tuple(_MIXAMO[n] for n in sk.names), sk.parents, offsets, tuple(channels),
                   end_sites, 1 / 30, motion)


def bone_angles(result: Retargeted, parent: str, child: str) -> np.ndarray:
    """(F,) degrees between a retargeted canonical bone and the source bone it copies."""
    sk = result.motion.skeleton
    out = result.motion.positions[:, sk.index(child)] - result.motion.positions[:, sk.index(parent)]
    index = {n: j for j, n in enumerate(result.source_names)}
    names = result.mapping.mapping
    src = result.source_positions
    want = src[:, index[names[child]]] - src[:, index[names[parent]]]
    cos = np.sum(out * want, -1) / (np.linalg.norm(out, axis=-1) * np.linalg.norm(want, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def trunk_angles(result: Retargeted) -> np.ndarray:
    """(F,) degrees between hip centre -> neck of the template and of the source."""
    sk = result.motion.skeleton
    pos = result.motion.positions
    index = {n: j for j, n in enumerate(result.source_names)}
    src = {k: result.source_positions[:, index[v]] for k, v in result.mapping.mapping.items()}
    out = pos[:, sk.index("neck")] - 0.5 * (pos[:, sk.index("left_hip")]
                                            + pos[:, sk.index("right_hip")])
    want = src["neck"] - 0.5 * (src["left_hip"] + src["right_hip"])
    cos = np.sum(out * want, -1) / (np.linalg.norm(out, axis=-1) * np.linalg.norm(want, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def test_z_up_source_with_a_lying_rest_pose_gives_the_canonical_t_pose() -> None:
    # Rest lies along +X (like Rokoko's); the frames stand it up in a Z-up world facing -X.
    rest_turn = Rotation.from_euler("z", -90, degrees=True)
    stand = Rotation.from_euler("z", 180, degrees=True) * Rotation.from_euler("x", 90,
                                                                              degrees=True)
    frame_turns = Rotation.concatenate([stand * rest_turn.inv()] * 3)
    result = retarget(synthetic_bvh(rest_turn, frame_turns))
    assert result.up_axis == "+z"
    sk = canonical_skeleton()
    pose = result.motion.positions[1] - result.motion.positions[1, 0]
    np.testing.assert_allclose(pose, sk.rest_positions - sk.rest_positions[0], atol=1e-6)
    np.testing.assert_allclose(result.motion.rotations[..., 3], 1.0, atol=1e-6)
    assert result.unit_scale_guess == pytest.approx(0.01, rel=1e-6)
    # Feet on the ground at the template's rest foot height, the pelvis over the origin.
    feet = result.motion.positions[:, [sk.index("left_toe"), sk.index("right_toe")], 1]
    np.testing.assert_allclose(feet.min(axis=1), sk.rest_positions[:, 1].min(), atol=1e-9)
    np.testing.assert_allclose(result.motion.root_positions[:, [0, 2]], 0.0, atol=1e-9)


def test_root_is_scaled_by_leg_length_and_jumps_leave_the_ground() -> None:
    frames = 40
    path = np.zeros((frames, 3))
    path[:, 2] = np.linspace(0.0, 400.0, frames)  # walks 4 m forward (cm, Y up)
    path[20:25, 1] = 60.0  # and jumps 60 cm for 5 frames
    turns = Rotation.identity(frames)
    small = retarget(synthetic_bvh(Rotation.identity(), turns, scale=50.0, root_path=path * 0.5))
    large = retarget(synthetic_bvh(Rotation.identity(), turns, scale=100.0, root_path=path))
    # Source twice the template's size -> half the travel; half the size -> the same.
    np.testing.assert_allclose(large.motion.root_positions[-1, 2], 4.0, atol=1e-9)
    np.testing.assert_allclose(small.motion.root_positions, large.motion.root_positions,
                               atol=1e-9)
    sk = canonical_skeleton()
    feet = large.motion.positions[:, [sk.index("left_toe"), sk.index("right_toe")], 1].min(1)
    np.testing.assert_allclose(feet[:20], sk.rest_positions[:, 1].min(), atol=1e-9)
    np.testing.assert_allclose(feet[20:25] - feet[0], 0.6, atol=1e-9)


def test_bent_elbow_stays_a_hinge_and_an_euler_flip_changes_nothing() -> None:
    data = synthetic_bvh(Rotation.identity(), Rotation.identity(4))
    motion = data.motion.copy()
    elbow = 6 + 3 * (canonical_skeleton().index("left_elbow") - 1)
    motion[:, elbow:elbow + 3] = Rotation.from_euler("y", -60, degrees=True).as_euler(
        "ZXY", degrees=True)
    # Frame 2 writes the same rotation with the other Euler solution (a +-180 flip).
    a, b, c = motion[2, elbow:elbow + 3]
    motion[2, elbow:elbow + 3] = (a + 180.0, 180.0 - b, c + 180.0)
    result = retarget(data.with_motion(motion))
    sk = canonical_skeleton()
    local = Rotation.from_quat(result.motion.rotations[:, sk.index("left_elbow")])
    np.testing.assert_allclose(local.as_rotvec(), [[0.0, -np.pi / 3, 0.0]] * 4, atol=1e-6)
    assert np.all(np.sum(result.motion.rotations[1:] * result.motion.rotations[:-1], -1) >= 0)


def test_missing_required_joints_are_refused() -> None:
    data = synthetic_bvh(Rotation.identity(), Rotation.identity(2))
    auto = map_joint_names(data.names, data.parents)
    mapping = type(auto)({k: v for k, v in auto.mapping.items() if k != "left_knee"},
                         auto.unmapped, auto.missing + ("left_knee",))
    with pytest.raises(InputError, match="left_knee"):
        retarget(data, mapping=mapping)
    with pytest.raises(InputError, match="BvhData"):
        retarget("walk.bvh")  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def shared_results() -> dict[str, tuple[BvhData, Retargeted, float]]:
    return {}


def _shared(path: Path, cache: dict):
    if path.name not in cache:
        data = read_bvh(path)
        start = time.perf_counter()
        result = retarget(data)
        cache[path.name] = (data, result, time.perf_counter() - start)
    return cache[path.name]


@pytest.mark.parametrize("path", shared_bvh_files(), ids=lambda p: p.name)
def test_shared_files_bone_directions_match(shared_data: Path, path: Path,
                                            shared_results: dict) -> None:
    _, result, _ = _shared(path, shared_results)
    mapped = result.mapping.mapping
    for parent, child in EXACT_BONES:
        if parent in mapped and child in mapped:
            worst = bone_angles(result, parent, child).max()
            assert worst <= EXACT_TOLERANCE_DEG, (parent, child, worst)
    assert trunk_angles(result).max() <= TRUNK_TOLERANCE_DEG


@pytest.mark.parametrize("path", shared_bvh_files(), ids=lambda p: p.name)
def test_shared_files_upright_facing_forward_feet_on_ground(shared_data: Path, path: Path,
                                                            shared_results: dict) -> None:
    _, result, _ = _shared(path, shared_results)
    sk = result.motion.skeleton
    pos = result.motion.positions
    assert np.median(pos[:, sk.index("head"), 1] - pos[:, 0, 1]) > 0.4
    lateral = pos[0, sk.index("left_hip")] - pos[0, sk.index("right_hip")] \
        + pos[0, sk.index("left_shoulder")] - pos[0, sk.index("right_shoulder")]
    facing = np.cross(lateral, [0.0, 1.0, 0.0])
    assert np.degrees(np.arctan2(abs(facing[0]), facing[2])) < 25.0
    feet = pos[:, [sk.index(k) for k in ("left_ankle", "right_ankle", "left_toe",
                                         "right_toe")], 1].min(axis=1)
    rest_foot = sk.rest_positions[:, 1].min()
    assert feet.min() > rest_foot - 0.05
    # No floating: within every 2 s stretch some foot comes down to the ground.
    chunk = max(1, int(2.0 * result.motion.fps))
    lows = [feet[i:i + chunk].min() - rest_foot for i in range(0, len(feet), chunk)]
    assert max(abs(v) for v in lows) < 0.03, lows


@pytest.mark.parametrize("path", shared_bvh_files(), ids=lambda p: p.name)
def test_shared_files_motion_is_continuous(shared_data: Path, path: Path,
                                           shared_results: dict) -> None:
    _, result, _ = _shared(path, shared_results)
    q = result.motion.rotations
    if len(q) < 2:
        pytest.skip("single frame")
    dots = np.sum(q[1:] * q[:-1], -1)
    assert np.all(dots >= 0)
    step = np.degrees(2 * np.arccos(np.clip(dots, 0, 1)))
    # Frame 0 of CMU 01_01 is a T-pose the capture then leaves in one frame; skip it.
    first = 1 if path.name == "01_01.bvh" else 0
    # A twist flip turns a joint ~180 degrees in one frame; the fastest real step measured is
    # 65 degrees (fair1_dab at 30 fps, whose source arm itself jumps 18 degrees a frame).
    assert step[first:].max() < 90.0, step[first:].max()


def test_shared_jumps_still_leave_the_ground(shared_data: Path) -> None:
    result = retarget(read_bvh(shared_data / "bvh" / "animateddrawings" / "fair1_jumping.bvh"))
    sk = result.motion.skeleton
    feet = [sk.index(k) for k in ("left_ankle", "right_ankle", "left_toe", "right_toe")]
    lift = (result.motion.positions[:, feet, 1] - sk.rest_positions[feet, 1]).min(axis=1)
    assert lift.max() > 0.2


def test_cmu_01_01_is_fast(shared_data: Path) -> None:
    data = read_bvh(shared_data / "bvh" / "cmu_01_01" / "01_01.bvh")
    start = time.perf_counter()
    retarget(data)
    assert time.perf_counter() - start < 3.0


@pytest.mark.parametrize("path", shared_bvh_files(), ids=lambda p: p.name)
def test_shared_files_head_sits_on_the_neck(shared_data: Path, path: Path,
                                            shared_results: dict) -> None:
    # Rokoko's head End Site disagrees with its head rotations (it would point the head 99
    # degrees off the neck); the retarget must notice and keep the head on the neck.
    _, result, _ = _shared(path, shared_results)
    sk = result.motion.skeleton
    pos = result.motion.positions
    neck = pos[:, sk.index("head")] - pos[:, sk.index("neck")]
    head = pos[:, sk.index("head_top")] - pos[:, sk.index("head")]
    cos = np.sum(neck * head, -1) / (np.linalg.norm(neck, axis=-1) * np.linalg.norm(head, axis=-1))
    assert np.degrees(np.arccos(np.median(cos))) < 60.0
