import numpy as np

from sheetanim.strokes._carrying import bone_rigid_motion
from sheetanim.strokes._rigid_fit import rotation_matrix
from sheetanim.strokes._temporal_smoothing import FramePose


def _pose(frame, pixels):
    """Two bones at rest, the first half of ``pixels`` driven by bone 0, the rest by bone 1."""
    bones = np.array([0] * (len(pixels) // 2) + [1] * (len(pixels) - len(pixels) // 2))
    return FramePose(frame, np.tile([0.0, 0.0, 0.0, 1.0], (2, 1)), np.tile(np.eye(3), (2, 1, 1)),
                     np.asarray(pixels, float), bones)


def test_bone_rigid_motion_recovers_the_projected_motion():
    rng = np.random.default_rng(1)
    pixels = rng.uniform(0, 100, (40, 2))
    rot, shift = rotation_matrix(0.3), np.array([4.0, -2.5])
    moved = pixels.copy()
    moved[20:] = pixels[20:] @ rot.T + shift
    r, t = bone_rigid_motion(_pose(0, pixels), _pose(1, moved), 1)
    assert np.allclose(r, rot) and np.allclose(t, shift)
    r0, t0 = bone_rigid_motion(_pose(0, pixels), _pose(1, moved), 0)
    assert np.allclose(r0, np.eye(2)) and np.allclose(t0, 0)
