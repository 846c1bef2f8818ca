import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.motion import (
    LiftedPose,
    key_poses_motion,
    key_times,
    progress_from_drawing,
    slerp,
)
from sheetanim.skeleton import canonical_skeleton
from tests.stick_figures import PIXELS_PER_METRE, drawn, walk_points

_BONES = (("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
          ("right_hip", "right_knee"), ("right_knee", "right_ankle"), ("pelvis", "neck"))


def _keys(frames=(0, 8, 16, 24), azimuth=0.0, lift=None):
    """Key poses from the bundled walk, as drawn and lifted without error."""
    out = []
    for i, f in enumerate(frames):
        points = walk_points(f, azimuth)
        if lift is not None:
            points = points + [0.0, lift[i], 0.0]
            points -= points[0]
        figure = drawn(points, frame=i)
        origin = figure.points[0] - [0.0, (lift[i] if lift else 0.0) * PIXELS_PER_METRE]
        out.append(LiftedPose(figure.names, points, (), (), points, ("root",) * 16, origin,
                              PIXELS_PER_METRE, i))
    return out


def _direction(positions, a, b):
    v = positions[..., b, :] - positions[..., a, :]
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_every_key_pose_is_hit_at_its_time():
    keys = _keys()
    motion = key_poses_motion(keys, fps=24.0)
    skeleton = motion.skeleton
    assert motion.frames == 3 * 24 + 1 and motion.fps == 24.0
    for k, key in enumerate(keys):
        frame = motion.positions[k * 24]
        for a, b in _BONES:
            got = _direction(frame, skeleton.index(a), skeleton.index(b))
            want = _direction(key.positions, key.names.index(a), key.names.index(b))
            assert np.degrees(np.arccos(np.clip(got @ want, -1, 1))) < 4.0, (k, a, b)


def test_slerp_interpolates_halfway_between_keys():
    keys = _keys((0, 8))
    motion = key_poses_motion(keys, times=[0.0, 1.0], fps=10.0, interpolation="slerp")
    np.testing.assert_allclose(
        np.abs(np.sum(motion.rotations[5] * slerp(motion.rotations[0], motion.rotations[10],
                                                  0.5), axis=-1)), 1.0, atol=1e-9)
    spline = key_poses_motion(keys, times=[0.0, 1.0], fps=10.0)
    assert spline.frames == 11
    with pytest.raises(InputError, match="interpolation"):
        key_poses_motion(keys, interpolation="cubic")


def test_feet_near_the_ground_snap_onto_it_and_a_jump_stays_up():
    # Keys drawn 2 cm and 30 cm above the first one's ground.
    keys = _keys((0, 8, 16), lift=[0.0, 0.02, 0.30])
    motion = key_poses_motion(keys, keys_every=0.5, fps=10.0)
    skeleton = motion.skeleton
    feet = [skeleton.index(n) for n in ("left_ankle", "left_toe", "right_ankle", "right_toe")]
    lowest = motion.positions[[0, 5, 10]][:, feet, 1].min(axis=1)
    ground = skeleton.rest_positions[feet, 1].min()
    np.testing.assert_allclose(lowest[:2], ground, atol=1e-6)
    assert lowest[2] - ground == pytest.approx(0.30, abs=0.03)
    kept = key_poses_motion(keys, keys_every=0.5, fps=10.0, ground_tolerance=0.0)
    assert kept.positions[5][feet, 1].min() - ground > 0.01


def test_a_motion_path_moves_the_root_and_its_drawing_speed_times_the_keys():
    keys = _keys()
    path = np.array([[100.0, 300.0], [200.0, 300.0], [300.0, 300.0], [400.0, 300.0]])
    motion = key_poses_motion(keys, path=path, fps=10.0)
    travel = motion.root_positions[-1] - motion.root_positions[0]
    np.testing.assert_allclose(travel[[0, 2]], [300.0 / PIXELS_PER_METRE, 0.0], atol=1e-9)
    # Drawn fast then slowly: the first third of the path in 0.3 s, the rest in 2.7 s.
    stamps = np.array([0.0, 0.3, 1.65, 3.0])
    timing = progress_from_drawing(path, stamps)
    np.testing.assert_allclose(timing[:, 1], [0, 1 / 3, 2 / 3, 1])
    times = key_times(4, timing=timing)
    np.testing.assert_allclose(times, [0.0, 0.3, 1.65, 3.0])
    acted = key_poses_motion(keys, path=path, path_stamps=stamps, fps=10.0)
    assert acted.frames == 31
    x = acted.root_positions[:, 0] - acted.root_positions[0, 0]
    assert x[3] == pytest.approx(0.5, abs=1e-6)  # a third of 1.5 m at 0.3 s


def test_key_times_default_given_and_refused():
    np.testing.assert_allclose(key_times(3), [0.0, 1.0, 2.0])
    np.testing.assert_allclose(key_times(3, keys_every=0.25), [0.0, 0.25, 0.5])
    np.testing.assert_allclose(key_times(2, times=[0.5, 2.0]), [0.5, 2.0])
    with pytest.raises(InputError, match="strictly increasing"):
        key_times(2, times=[1.0, 1.0])
    with pytest.raises(InputError, match="positive key spacing"):
        key_times(2, keys_every=0.0)
    with pytest.raises(InputError, match="non-decreasing"):
        key_times(2, timing=np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 1.0]]))


def test_bad_key_poses_are_refused():
    with pytest.raises(InputError, match="at least one LiftedPose"):
        key_poses_motion([])
    keys = _keys((0, 8))
    with pytest.raises(InputError, match="time stamps need the path"):
        key_poses_motion(keys, path_stamps=np.array([0.0, 1.0]))
    with pytest.raises(InputError, match="canonical joints"):
        skeleton = canonical_skeleton()
        key_poses_motion(keys, skeleton=skeleton.__class__(
            ("a", "b"), np.array([-1, 0]), np.zeros((2, 3))))
    single = key_poses_motion(keys[:1])
    assert single.frames == 1
