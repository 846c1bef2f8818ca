import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.motion._keyframes import KeyPose, interpolate_keyframes, mirror_angles
from sheetanim.skeleton import canonical_skeleton


def test_keys_are_hit_and_loops_join_smoothly():
    sk = canonical_skeleton()
    keys = [KeyPose(0.0, {"left_knee": (0, 0, 0)}), KeyPose(0.5, {"left_knee": (90, 0, 0)})]
    m = interpolate_keyframes(sk, keys, fps=10, duration=1.0, loop=True)
    assert m.frames == 10
    knee = sk.index("left_knee")
    angle = np.degrees(2 * np.arccos(np.clip(np.abs(m.rotations[:, knee, 3]), 0, 1)))
    assert angle[0] == pytest.approx(0, abs=1e-6) and angle[5] == pytest.approx(90, abs=1e-6)
    # Periodic: the curve is symmetric about its keys, so the step across the seam (frame 9
    # back to frame 0) equals the first step; a clamped spline would stop dead at the seam.
    steps = np.abs(np.diff(np.append(angle, angle[0])))
    assert steps[-1] == pytest.approx(steps[0], abs=1e-6) and steps[-1] > 5.0


def test_mirror_swaps_sides_and_negates_y_z():
    out = mirror_angles({"left_shoulder": (10, 20, -75), "spine": (5, 3, 2)})
    assert out == {"right_shoulder": (10, -20, 75), "spine": (5, -3, -2)}


def test_bad_keys_are_refused():
    sk = canonical_skeleton()
    with pytest.raises(InputError, match="at least two"):
        interpolate_keyframes(sk, [KeyPose(0.0)], fps=30, duration=1, loop=True)
    with pytest.raises(InputError, match="increasing"):
        interpolate_keyframes(sk, [KeyPose(0.5), KeyPose(0.2)], fps=30, duration=1, loop=True)
    with pytest.raises(InputError, match="unknown joint 'tail'"):
        interpolate_keyframes(sk, [KeyPose(0.0, {"tail": (1, 2, 3)}), KeyPose(0.5)], fps=30,
                              duration=1, loop=True)
