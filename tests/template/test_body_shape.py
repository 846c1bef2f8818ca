"""BodyShape parameters and bone frames."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.skeleton import CANONICAL_JOINTS, END_JOINTS, canonical_skeleton
from sheetanim.template.body_shape import BodyShape, bone_frames


def test_default_has_positive_girth_on_every_bone():
    shape = BodyShape.default()
    for j, name in enumerate(CANONICAL_JOINTS):
        if name in END_JOINTS:
            assert np.all(shape.front_radii[j] == 0)
        else:
            assert np.all(shape.front_radii[j] > 0) and np.all(shape.side_radii[j] > 0)
    assert np.all(shape.bone_scale == 1)


def test_parameters_round_trip():
    shape = BodyShape.default().scaled("left_knee", length=1.1, front=0.9, side=1.2)
    again = BodyShape.from_parameters(shape.parameters)
    np.testing.assert_array_equal(again.parameters, shape.parameters)


def test_scaled_changes_only_that_bone():
    base = BodyShape.default()
    j = CANONICAL_JOINTS.index("left_elbow")
    shape = base.scaled("left_elbow", length=1.5, front=2.0)
    assert shape.bone_scale[j] == 1.5
    np.testing.assert_allclose(shape.front_radii[j], 2 * base.front_radii[j])
    others = np.arange(len(CANONICAL_JOINTS)) != j
    np.testing.assert_array_equal(shape.front_radii[others], base.front_radii[others])
    np.testing.assert_array_equal(shape.side_radii, base.side_radii)


def test_skeleton_scales_the_bone_named_by_its_joint():
    shape = BodyShape.default().scaled("left_elbow", length=1.2)
    base = canonical_skeleton()
    j = base.index("left_elbow")
    assert shape.skeleton().bone_lengths[j] == pytest.approx(1.2 * base.bone_lengths[j])
    np.testing.assert_allclose(shape.skeleton().rest_positions[base.index("left_elbow")],
                               base.rest_positions[base.index("left_elbow")])


@pytest.mark.parametrize("kwargs", [
    {"bone_scale": np.zeros(24)},
    {"bone_scale": np.ones(3)},
    {"front_radii": -np.ones((24, 2))},
    {"side_radii": np.zeros((24, 2))},
])
def test_rejects_bad_parameters(kwargs):
    base = BodyShape.default()
    args = {"bone_scale": base.bone_scale, "front_radii": base.front_radii,
            "side_radii": base.side_radii, **kwargs}
    with pytest.raises(InputError):
        BodyShape(**args)


def test_scaled_rejects_unknown_bone():
    with pytest.raises(InputError, match="unknown bone"):
        BodyShape.default().scaled("tail")


def test_bone_frames_are_orthonormal_and_face_the_views():
    skeleton = canonical_skeleton()
    axes, fronts, sides = bone_frames(skeleton)
    frames = np.stack([axes, fronts, sides], axis=1)
    np.testing.assert_allclose(frames @ frames.transpose(0, 2, 1),
                               np.broadcast_to(np.eye(3), frames.shape), atol=1e-12)
    # Arms: front girth is vertical; legs: sideways; feet: sideways too; side mostly depth.
    assert abs(fronts[skeleton.index("left_elbow"), 1]) > 0.99
    assert abs(fronts[skeleton.index("right_knee"), 0]) > 0.99
    assert abs(fronts[skeleton.index("left_ankle"), 0]) > 0.99
    assert abs(sides[skeleton.index("left_elbow"), 2]) > 0.99
    assert abs(sides[skeleton.index("spine"), 2]) > 0.99
