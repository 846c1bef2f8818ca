"""The implicit body: primitive distances, smooth union, the whole field."""

from __future__ import annotations

import numpy as np

from sheetanim.template.body_shape import BodyShape
from sheetanim.template.implicit_body import (
    BodyPrimitives,
    body_field,
    body_primitives,
    primitive_distance,
    smooth_union,
)


def _capsule(radius: float) -> BodyPrimitives:
    return BodyPrimitives(
        bones=np.array([0]), parts=np.array([0]),
        starts=np.array([[0.0, 0.0, 0.0]]), ends=np.array([[1.0, 0.0, 0.0]]),
        fronts=np.array([[0.0, 1.0, 0.0]]), sides=np.array([[0.0, 0.0, 1.0]]),
        front_radii=np.full((1, 2), radius), side_radii=np.full((1, 2), radius),
        caps=np.full((1, 2), radius))


def test_round_capsule_distance_is_exact():
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.5, 1.5, (500, 3))
    prim = _capsule(0.2)
    t = np.clip(points[:, 0], 0, 1)
    axis_point = np.column_stack([t, np.zeros(500), np.zeros(500)])
    expected = np.linalg.norm(points - axis_point, axis=1) - 0.2
    inside = expected > -0.19  # away from the axis itself
    np.testing.assert_allclose(primitive_distance(prim, 0, points)[inside], expected[inside],
                               atol=1e-12)


def test_smooth_union_is_min_far_apart_and_below_min_near():
    a = np.array([0.0, 0.0, 0.1])
    b = np.array([1.0, 0.005, 0.1])
    out = smooth_union(a, b, 0.02)
    assert out[0] == 0.0
    assert out[1] < 0.0
    assert out[2] < 0.1


def test_body_field_inside_at_bones_and_outside_around():
    shape = BodyShape.default()
    skeleton = shape.skeleton()
    prims = body_primitives(skeleton, shape)
    inner = [n for n in ("pelvis", "chest", "neck", "left_elbow", "right_knee", "left_ankle")]
    joints = skeleton.rest_positions[[skeleton.index(n) for n in inner]]
    assert np.all(body_field(prims, joints) < 0)
    # Between the legs below the crotch, beside the waist, above the head: outside.
    outside = np.array([[0.0, 0.6, 0.0], [0.3, 1.1, 0.0], [0.0, 1.8, 0.0], [0.0, 1.0, 0.3]])
    assert np.all(body_field(prims, outside) > 0)


def test_feet_rest_on_the_ground():
    shape = BodyShape.default()
    prims = body_primitives(shape.skeleton(), shape)
    grid = np.stack(np.meshgrid(np.linspace(0.0, 0.2, 41), np.linspace(-0.02, 0.03, 51),
                                np.linspace(-0.15, 0.2, 71), indexing="ij"), -1).reshape(-1, 3)
    inside = grid[body_field(prims, grid) < 0]
    assert -0.006 < inside[:, 1].min() < 0.006
