"""Parametric body-shape fit from contour widths."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.registration._body_shape_fitting import bone_scale_for, fit_body_shape, onto_skeleton
from sheetanim.template import BodyShape, load_template, reshape
from tests.registration.test_shape_fitting import drawn_views


def test_bone_scale_for_recovers_lengths():
    base = BodyShape.default()
    shape = base.scaled("left_shoulder", length=1.3).scaled("head", length=0.8)
    scale = bone_scale_for(base.skeleton(), shape.skeleton())
    np.testing.assert_allclose(scale, shape.bone_scale, atol=1e-9)


@pytest.mark.parametrize("bone, front, side", [("left_shoulder", 1.6, 1.3),
                                               ("head", 1.5, 1.2), ("chest", 1.25, 1.4)])
def test_girths_follow_the_drawn_widths(renderer, bone, front, side):
    template = load_template()
    base = BodyShape.default()
    truth_shape = base.scaled(bone, length=1.1, front=front, side=side)
    views = drawn_views(reshape(template, base, truth_shape), renderer)
    shape, mesh = fit_body_shape(template, views, renderer)
    j = template.skeleton.index(bone)
    np.testing.assert_allclose(shape.bone_scale[j], 1.1, atol=1e-6)
    fr = shape.front_radii[j].mean() / base.front_radii[j].mean()
    sr = shape.side_radii[j].mean() / base.side_radii[j].mean()
    assert abs(fr - front) < 0.2, fr
    # Side widths of the arm and chest are hidden in the side view (they overlap each other),
    # so only the head's is measured; the others follow the front by the prior.
    assert abs(sr - (side if bone == "head" else fr)) < 0.2, sr
    # An untouched bone stays near the default.
    k = template.skeleton.index("right_knee")
    assert abs(shape.front_radii[k].mean() / base.front_radii[k].mean() - 1.0) < 0.15
    np.testing.assert_allclose(mesh.skeleton.rest_positions,
                               truth_shape.skeleton().rest_positions, atol=1e-6)


def test_onto_skeleton_follows_uneven_girdles():
    """Wide hips on a short spine and low clavicles: no BodyShape holds these proportions."""
    template = load_template()
    sk = template.skeleton
    scale = np.ones(len(sk))
    for name, factor in (("spine", 0.6), ("left_hip", 1.8), ("right_hip", 1.8),
                         ("left_clavicle", 0.3), ("right_clavicle", 0.3), ("left_elbow", 1.2)):
        scale[sk.index(name)] = factor
    target = sk.with_bone_scale(scale)
    moved = onto_skeleton(template, target)
    assert moved.skeleton is target
    np.testing.assert_allclose(onto_skeleton(template, sk).vertices, template.vertices,
                               atol=1e-12)
    # A vertex skinned only to the hand bone moves with the wrist joint.
    wrist = sk.index("left_wrist")
    only = np.flatnonzero(template.weights[:, wrist] > 0.999)
    assert len(only) > 10
    shift = target.rest_positions[wrist] - sk.rest_positions[wrist]
    np.testing.assert_allclose(moved.vertices[only] - template.vertices[only],
                               np.broadcast_to(shift, (len(only), 3)), atol=1e-9)
    # The thigh tops follow the wider hips.
    hip = sk.index("left_hip")
    thigh = np.flatnonzero(template.vertex_bones == hip)
    dx = moved.vertices[thigh, 0].mean() - template.vertices[thigh, 0].mean()
    assert dx > 0.5 * (target.rest_positions[hip, 0] - sk.rest_positions[hip, 0])
