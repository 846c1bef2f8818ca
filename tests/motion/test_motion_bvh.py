from pathlib import Path

import numpy as np
import pytest

from sheetanim.io.bvh import read_bvh, write_bvh
from sheetanim.motion._bvh_kinematics import world_positions
from sheetanim.motion._default_motions import DEFAULT_MOTIONS, default_motion
from sheetanim.motion._motion_bvh import motion_to_bvh

MOTIONS = Path(__file__).resolve().parents[2] / "motions"


@pytest.mark.parametrize("order", ["ZXY", "XYZ", "ZYX"])
def test_motion_survives_a_trip_through_a_bvh_file(tmp_path, order):
    m = default_motion("dance")
    path = tmp_path / "dance.bvh"
    write_bvh(path, motion_to_bvh(m, rotation_order=order, units_per_metre=100))
    back = read_bvh(path)
    assert back.names == m.skeleton.names and back.frames == m.frames
    assert back.fps == pytest.approx(m.fps)
    np.testing.assert_allclose(world_positions(back) / 100, m.positions, atol=1e-6)


@pytest.mark.parametrize("name", sorted(DEFAULT_MOTIONS))
def test_bundled_bvh_files_are_what_the_generator_makes(name):
    """motions/*.bvh must be regenerated (python motions/make_motions.py) when motions change."""
    data = read_bvh(MOTIONS / f"{name}.bvh")
    np.testing.assert_allclose(world_positions(data) / 100, default_motion(name).positions,
                               atol=1e-6)


def test_bundled_angles_are_continuous():
    data = read_bvh(MOTIONS / "dance.bvh")
    rot_cols = [c for c in range(data.motion.shape[1]) if c >= 3]
    assert np.abs(np.diff(data.motion[:, rot_cols], axis=0)).max() < 45
