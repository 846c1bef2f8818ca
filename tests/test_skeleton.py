import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.skeleton import CANONICAL_JOINTS, canonical_skeleton

REQUIRED = ("pelvis spine chest neck head left_shoulder left_elbow left_wrist right_shoulder "
            "right_elbow right_wrist left_hip left_knee left_ankle right_hip right_knee "
            "right_ankle").split()


def test_required_joints_exist_and_sit_anatomically():
    sk = canonical_skeleton()
    for name in REQUIRED:
        assert name in CANONICAL_JOINTS
    p = {n: sk.rest_positions[sk.index(n)] for n in sk.names}
    assert p["head"][1] > p["neck"][1] > p["chest"][1] > p["spine"][1] > p["pelvis"][1]
    assert p["pelvis"][1] > p["left_knee"][1] > p["left_ankle"][1] > 0
    assert p["left_shoulder"][0] > 0 > p["right_shoulder"][0]  # character's left is +X
    assert p["left_wrist"][0] > p["left_elbow"][0] > p["left_shoulder"][0]
    assert p["left_toe"][2] > p["left_ankle"][2]  # feet point forward (+Z)
    assert 1.6 < p["head_top"][1] < 1.9


def test_forward_kinematics_identity_and_knee_bend():
    sk = canonical_skeleton()
    rot = sk.identity_rotations()
    _, pos = sk.forward_kinematics(rot, sk.rest_positions[0])
    np.testing.assert_allclose(pos, sk.rest_positions, atol=1e-12)
    knee = sk.index("left_knee")
    rot[knee] = Rotation.from_euler("x", 90, degrees=True).as_quat()
    _, pos = sk.forward_kinematics(rot, sk.rest_positions[0])
    shin = pos[sk.index("left_ankle")] - pos[knee]
    assert shin[2] < -0.3 and abs(shin[1]) < 0.05  # positive flexion sends the shin backward
    np.testing.assert_allclose(np.linalg.norm(shin), sk.bone_lengths[knee])


def test_forward_kinematics_batches_match_single_frames():
    sk = canonical_skeleton()
    rng = np.random.default_rng(0)
    rot = Rotation.random(5 * len(sk), random_state=1).as_quat().reshape(5, len(sk), 4)
    root = rng.normal(size=(5, 3))
    _, batch = sk.forward_kinematics(rot, root)
    for f in range(5):
        _, single = sk.forward_kinematics(rot[f], root[f])
        np.testing.assert_allclose(batch[f], single)


def test_ranges_of_motion_allow_rest_and_bound_the_knee():
    sk = canonical_skeleton()
    assert np.all(sk.lower_limits <= 0) and np.all(sk.upper_limits >= 0)
    knee = sk.index("right_knee")
    assert sk.lower_limits[knee, 0] == 0 and np.degrees(sk.upper_limits[knee, 0]) == 150


def test_bad_input_is_refused_with_the_argument_named():
    sk = canonical_skeleton()
    with pytest.raises(InputError, match="rotations"):
        sk.forward_kinematics(np.zeros((3, 4)), np.zeros(3))
    with pytest.raises(InputError, match="unknown joint 'tail'"):
        sk.index("tail")
    with pytest.raises(InputError, match="parents"):
        type(sk)(("a", "b"), np.array([-1, 5]), np.zeros((2, 3)))
