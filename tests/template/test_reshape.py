"""Reshaping the template to other proportions."""

from __future__ import annotations

import time

import numpy as np
import pytest
import trimesh

from sheetanim.errors import InputError
from sheetanim.template import BodyShape, load_template, reshape


@pytest.fixture(scope="module")
def template():
    return load_template()


def _upper_arm_slice(mesh, lo=0.27, hi=0.36):
    v = mesh.vertices
    return (v[:, 0] > lo) & (v[:, 0] < hi)


def test_same_shape_is_identity(template):
    shape = BodyShape.default()
    out = reshape(template, shape, shape)
    np.testing.assert_allclose(out.vertices, template.vertices, atol=1e-12)
    np.testing.assert_allclose(out.skeleton.rest_positions, template.skeleton.rest_positions)


def test_doubling_front_girth_doubles_front_width(template):
    base = BodyShape.default()
    fat = base.scaled("left_shoulder", front=2.0)
    out = reshape(template, base, fat)
    sel = _upper_arm_slice(template)
    # Arms are horizontal: their front-view width is vertical (y), their depth is z.
    before_y, after_y = np.ptp(template.vertices[sel, 1]), np.ptp(out.vertices[sel, 1])
    before_z, after_z = np.ptp(template.vertices[sel, 2]), np.ptp(out.vertices[sel, 2])
    assert after_y / before_y == pytest.approx(2.0, rel=0.05)
    assert after_z / before_z == pytest.approx(1.0, abs=0.02)
    # The other arm is untouched.
    other = template.vertices[:, 0] < -0.25
    np.testing.assert_allclose(out.vertices[other], template.vertices[other], atol=1e-12)


def test_longer_forearm_moves_the_hand(template):
    base = BodyShape.default()
    out = reshape(template, base, base.scaled("left_elbow", length=1.2))
    sk = template.skeleton
    forearm = sk.bone_lengths[sk.index("left_elbow")]
    tip = np.argmax(template.vertices[:, 0])
    assert out.vertices[tip, 0] - template.vertices[tip, 0] == pytest.approx(0.2 * forearm,
                                                                           rel=0.02)
    wrist = sk.index("left_wrist")
    assert out.skeleton.rest_positions[wrist, 0] == pytest.approx(
        sk.rest_positions[wrist, 0] + 0.2 * forearm)
    shoulder_region = template.vertex_bones == sk.index("left_clavicle")
    np.testing.assert_allclose(out.vertices[shoulder_region],
                               template.vertices[shoulder_region], atol=0.01)


def test_reshape_is_smooth_and_keeps_the_mesh_closed(template):
    base = BodyShape.default()
    params = base.parameters.copy()
    rng = np.random.default_rng(1)
    params *= rng.uniform(0.8, 1.25, params.shape)
    out = reshape(template, base, BodyShape.from_parameters(params))
    e = trimesh.Trimesh(template.vertices, template.faces, process=False).edges_unique
    before = np.linalg.norm(np.diff(template.vertices[e], axis=1)[:, 0], axis=1)
    after = np.linalg.norm(np.diff(out.vertices[e], axis=1)[:, 0], axis=1)
    ratio = after / before
    assert 0.5 < ratio.min() and ratio.max() < 2.0
    mesh = trimesh.Trimesh(out.vertices, out.faces, process=False)
    assert mesh.is_watertight and mesh.volume > 0


def test_reshape_is_fast(template):
    base = BodyShape.default()
    other = base.scaled("right_hip", length=1.1, side=1.3)
    reshape(template, base, other)
    start = time.perf_counter()
    for _ in range(10):
        reshape(template, base, other)
    per_call = (time.perf_counter() - start) / 10
    assert per_call < 0.03  # about 4 ms here for 6k vertices; loose for busy machines


def test_rejects_non_shapes(template):
    with pytest.raises(InputError):
        reshape(template, BodyShape.default(), None)
