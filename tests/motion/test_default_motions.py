import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.motion._default_motions import DEFAULT_MOTIONS, default_motion

FEET = ("left_ankle", "left_toe", "right_ankle", "right_toe")


@pytest.mark.parametrize("name", sorted(DEFAULT_MOTIONS))
def test_motion_is_upright_grounded_and_loops(name):
    m = default_motion(name)
    sk = m.skeleton
    p = m.positions
    head, pelvis = sk.index("head"), sk.index("pelvis")
    assert np.all(p[:, head, 1] > p[:, pelvis, 1] + 0.3)  # nobody upside down
    feet = [sk.index(n) for n in FEET]
    sole = p[:, feet, 1] - sk.rest_positions[feet, 1]
    assert sole.min() > -1e-6  # never below the ground
    grounded = sole.min(axis=1) < 1e-6
    assert grounded.mean() > 0.3  # a run is airborne about half the time
    # Loop: the pose change across the seam is no bigger than the largest in-clip step.
    local = p - p[:, pelvis : pelvis + 1]
    steps = np.linalg.norm(np.diff(local, axis=0), axis=-1).max(axis=1)
    seam = np.linalg.norm(local[0] - local[-1], axis=-1).max()
    assert seam <= steps.max() * 1.5 + 1e-9


def test_walk_moves_forward_without_foot_sliding():
    m = default_motion("walk")
    sk = m.skeleton
    p = m.positions
    assert p[-1, 0, 2] - p[0, 0, 2] > 0.8  # advances along +Z (the facing direction)
    toe = sk.index("left_toe")
    planted = p[:, toe, 1] - sk.rest_positions[toe, 1] < 1e-3
    slide = np.abs(np.diff(p[:, toe, 2]))[planted[1:] & planted[:-1]]
    assert slide.size and slide.max() < 0.02


def test_jump_leaves_the_ground():
    m = default_motion("jump")
    sk = m.skeleton
    ank = [sk.index("left_ankle"), sk.index("right_ankle")]
    assert (m.positions[:, ank, 1] - sk.rest_positions[ank, 1]).min(axis=1).max() > 0.2


def test_unknown_motion_name_lists_the_choices():
    with pytest.raises(InputError, match="walk, run, jump, dance"):
        default_motion("moonwalk")
