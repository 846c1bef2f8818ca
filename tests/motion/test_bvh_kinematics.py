"""BVH forward kinematics, translation conventions and continuous Euler conversion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData, read_bvh
from sheetanim.motion._bvh_kinematics import (
    end_site_joints,
    euler_from_quaternions,
    local_rotations,
    local_translations,
    motion_channels,
    parents_with_end_sites,
    quaternions_continuous,
    rest_world_positions,
    rotation_order,
    world_positions,
    world_rotations,
)
from tests.shared_files import shared_bvh_files

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


def _basic_rotation(axis: str, degrees: float) -> np.ndarray:
    """Right-handed rotation matrix about one axis, written out by hand (no scipy)."""
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    return {"X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def _chain(root_channels: tuple[str, ...], child_channels: tuple[str, ...],
           motion: np.ndarray, child_end_site: bool = True) -> BvhData:
    end_sites = np.full((2, 3), np.nan)
    if child_end_site:
        end_sites[1] = [0.0, 0.0, 2.0]
    return BvhData(names=("root", "child"), parents=np.array([-1, 0]),
                   offsets=np.array([[0.0, 5.0, 0.0], [1.0, 0.0, 0.0]]),
                   channels=(root_channels, child_channels), end_sites=end_sites,
                   frame_time=1 / 30, motion=np.atleast_2d(motion))


def test_two_joint_chain_with_known_quarter_turn() -> None:
    position = ("Xposition", "Yposition", "Zposition")
    rotation = ("Zrotation", "Xrotation", "Yrotation")
    # Root at (0, 5, 0) turned 90 degrees about Z: the child's +X offset points along +Y.
    data = _chain(position + rotation, rotation, np.array([0, 5, 0, 90, 0, 0, 0, 0, 0.0]))
    positions = world_positions(data, end_sites=True)
    np.testing.assert_allclose(positions[0], [[0, 5, 0], [0, 6, 0], [0, 6, 2]], atol=1e-12)
    # The child also turns 90 degrees about its local X: its end site offset +Z goes to local
    # -Y, which the root's turn about Z maps to world +X.
    data = _chain(position + rotation, rotation, np.array([0, 5, 0, 90, 0, 0, 0, 90, 0.0]))
    positions = world_positions(data, end_sites=True)
    np.testing.assert_allclose(positions[0, 2], [2, 6, 0], atol=1e-12)
    np.testing.assert_allclose(world_rotations(data)[0, 0], _basic_rotation("Z", 90), atol=1e-12)
    assert end_site_joints(data).tolist() == [1]
    assert parents_with_end_sites(data).tolist() == [-1, 0, 1]


@pytest.mark.parametrize("order", ORDERS)
def test_channel_order_is_intrinsic_in_listed_order(order: str) -> None:
    angles = np.array([25.0, -40.0, 70.0])
    channels = tuple(f"{axis}rotation" for axis in order)
    data = _chain(channels, (), angles)
    expected = (_basic_rotation(order[0], angles[0]) @ _basic_rotation(order[1], angles[1])
                @ _basic_rotation(order[2], angles[2]))
    np.testing.assert_allclose(world_rotations(data)[0, 0], expected, atol=1e-12)
    np.testing.assert_allclose(world_positions(data)[0, 1], [0, 5, 0] + expected @ [1, 0, 0],
                               atol=1e-12)
    assert rotation_order(data, 0) == order and rotation_order(data, 1) == ""
    np.testing.assert_allclose(local_rotations(data)[0, 1], [0, 0, 0, 1])


def test_position_channels_root_replaces_child_adds() -> None:
    data = _chain(("Yposition", "Xposition"), ("Zposition", "Xposition", "Yposition"),
                  np.array([[7.0, 3.0, 0.5, 0.25, 0.0]]), child_end_site=False)
    translations = local_translations(data)
    np.testing.assert_allclose(translations[0], [[3.0, 7.0, 0.0], [1.25, 0.0, 0.5]])
    replaced = local_translations(data, child_positions="replace")
    np.testing.assert_allclose(replaced[0, 1], [0.25, 0.0, 0.5])
    np.testing.assert_allclose(world_positions(data)[0, 1], [4.25, 7.0, 0.5])
    with pytest.raises(InputError):
        local_translations(data, child_positions="absolute")


def test_rest_positions_are_offsets_only() -> None:
    data = _chain(("Xposition", "Yposition", "Zposition", "Zrotation"), ("Zrotation",),
                  np.array([[0.0, 5.0, 0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(rest_world_positions(data, end_sites=True),
                               [[0, 5, 0], [1, 5, 0], [1, 5, 2]])
    np.testing.assert_allclose(rest_world_positions(data, end_sites=True),
                               world_positions(data, end_sites=True)[0])


def test_euler_unwrap_through_the_branch_cut() -> None:
    # A yaw sweep through +-180 and a pitch sweep beyond 90 degrees: scipy's per-frame answer
    # jumps by 180-360 degrees, the continuous answer follows the motion.
    t = np.linspace(0.0, 1.0, 200)
    angles = np.stack([150 + 80 * t, 60 + 60 * t, 10 * t], axis=1)
    for order in ORDERS:
        quats = Rotation.from_euler(order, angles, degrees=True).as_quat()
        naive = Rotation.from_quat(quats).as_euler(order, degrees=True)
        assert np.abs(np.diff(naive, axis=0)).max() > 90
        continuous = euler_from_quaternions(quats, order)
        np.testing.assert_allclose(continuous, angles, atol=1e-6)


def test_euler_from_quaternions_keeps_extra_axes_and_validates() -> None:
    quats = Rotation.random(12, random_state=1).as_quat().reshape(3, 4, 4)
    angles = euler_from_quaternions(quats, "ZXY")
    assert angles.shape == (3, 4, 3)
    again = Rotation.from_euler("ZXY", angles.reshape(-1, 3), degrees=True)
    assert np.allclose((again * Rotation.from_quat(quats.reshape(-1, 4)).inv()).magnitude(), 0)
    for order in ("zxy", "XXY", "XY"):
        with pytest.raises(InputError):
            euler_from_quaternions(quats, order)
    with pytest.raises(InputError):
        euler_from_quaternions(np.zeros((2, 4)), "XYZ")


@settings(max_examples=60, deadline=None)
@given(order=st.sampled_from(ORDERS),
       angles=st.lists(st.tuples(st.floats(-180, 180), st.floats(-180, 180), st.floats(-180, 180)),
                       min_size=1, max_size=5))
def test_euler_quaternion_round_trip(order: str, angles: list[tuple[float, float, float]]) -> None:
    rotations = Rotation.from_euler(order, np.array(angles), degrees=True)
    recovered = euler_from_quaternions(rotations.as_quat(), order)
    back = Rotation.from_euler(order, recovered, degrees=True)
    assert (back * rotations.inv()).magnitude().max() < 1e-9


@settings(max_examples=30, deadline=None)
@given(order=st.sampled_from(ORDERS), seed=st.integers(0, 2**31 - 1))
def test_euler_of_a_smooth_path_moves_smoothly(order: str, seed: int) -> None:
    # Random walk of 3-degree steps, kept away from gimbal lock: every Euler step stays small.
    rng = np.random.default_rng(seed)
    start = rng.uniform([-180, -60, -180], [180, 60, 180])
    steps = rng.normal(size=(100, 3))
    steps *= 3.0 / np.linalg.norm(steps, axis=1, keepdims=True)
    path = start + np.cumsum(steps, axis=0)
    path[:, 1] = np.clip(path[:, 1], -70, 70)
    quats = Rotation.from_euler(order, path, degrees=True).as_quat()
    angles = euler_from_quaternions(quats * rng.choice([-1, 1], size=(100, 1)), order)
    assert np.abs(np.diff(angles, axis=0)).max() < 12.0
    np.testing.assert_allclose(angles - angles[0], path - path[0], atol=1e-6)


def test_quaternions_continuous() -> None:
    quats = Rotation.from_euler("z", np.linspace(0, 300, 50)[:, None], degrees=True).as_quat()
    signs = np.random.default_rng(0).choice([-1.0, 1.0], size=(50, 1))
    fixed = quaternions_continuous(quats * signs)
    assert (np.sum(fixed[1:] * fixed[:-1], axis=-1) >= 0).all()
    np.testing.assert_allclose(np.abs(fixed), np.abs(quats))
    batch = quaternions_continuous(np.stack([quats * signs, -quats], axis=1))
    assert batch.shape == (50, 2, 4) and (np.sum(batch[1:] * batch[:-1], axis=-1) >= 0).all()
    with pytest.raises(InputError):
        quaternions_continuous(np.zeros(4))


def test_motion_channels_validates_shapes() -> None:
    data = _chain(("Zrotation",), ("Xrotation",), np.array([[10.0, 20.0]]))
    with pytest.raises(InputError):
        motion_channels(data, np.zeros((1, 3, 4)))
    with pytest.raises(InputError):
        motion_channels(data, local_rotations(data), np.zeros((2, 2, 3)))
    np.testing.assert_allclose(motion_channels(data, local_rotations(data)), [[10.0, 20.0]])


@pytest.mark.parametrize("path", shared_bvh_files(), ids=lambda p: p.name)
def test_shared_motion_channels_reproduce_positions(path: Path) -> None:
    data = read_bvh(path)
    motion = motion_channels(data, local_rotations(data), local_translations(data))
    before = world_positions(data, end_sites=True)
    after = world_positions(data.with_motion(motion), end_sites=True)
    assert np.abs(after - before).max() < 1e-9 * max(1.0, np.abs(before).max())
    assert world_positions(data).shape == (data.frames, len(data), 3)


def test_cmu_01_01_euler_unwrap(shared_data: Path) -> None:
    data = read_bvh(shared_data / "bvh" / "cmu_01_01" / "01_01.bvh")
    quats = local_rotations(data)[1:]  # frame 0 is a T-pose; the cut to frame 1 is real motion
    naive_jump = 0.0
    jump = 0.0
    for joint in range(len(data)):
        order = rotation_order(data, joint)
        naive = Rotation.from_quat(quats[:, joint]).as_euler(order, degrees=True)
        naive_jump = max(naive_jump, np.abs(np.diff(naive, axis=0)).max())
        angles = euler_from_quaternions(quats[:, joint], order)
        jump = max(jump, np.abs(np.diff(angles, axis=0)).max())
        again = Rotation.from_euler(order, angles, degrees=True)
        assert (again * Rotation.from_quat(quats[:, joint]).inv()).magnitude().max() < 1e-9
    assert naive_jump > 300  # scipy's independent per-frame solutions flip branch
    # Measured 44.4 degrees: the Hips pass gimbal lock (Y rotation -88.6 -> -90.3) at frame
    # 2016, where Z and X trade 44 degrees while the rotation itself moves 1.6 degrees.
    assert jump < 45.0
