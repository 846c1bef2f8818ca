"""Generating the template: a closed genus-0 mannequin, reproducible and equal to the commit."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from sheetanim.errors import InputError
from sheetanim.io.rigged_mesh_npz import read_rigged_mesh_npz, read_rigged_mesh_npz_attributes
from sheetanim.template import generate_template, generator_key
from sheetanim.template.default_template import committed_template_path


@pytest.fixture(scope="module")
def generated():
    return generate_template()


def test_closed_manifold_genus_zero(generated):
    mesh = trimesh.Trimesh(generated.vertices, generated.faces, process=False)
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.volume > 0.04  # outward-facing and roughly a human's volume in m^3
    assert mesh.euler_number == 2
    assert len(mesh.split(only_watertight=False)) == 1
    assert 8000 <= len(generated.faces) <= 20000


def test_triangles_are_well_shaped(generated):
    mesh = trimesh.Trimesh(generated.vertices, generated.faces, process=False)
    assert np.degrees(mesh.face_angles.min(axis=1)).min() > 5.0


def test_proportions(generated):
    v = generated.vertices
    assert abs(v[:, 1].min()) < 0.006  # standing on y = 0
    assert 1.72 < v[:, 1].max() < 1.78  # head top
    assert 1.7 < np.ptp(v[:, 0]) < 1.8  # T-pose arm span to the mitten tips


def test_equals_committed_file(generated):
    path = committed_template_path()
    assert read_rigged_mesh_npz_attributes(path)["generator_key"] == generator_key()
    committed = read_rigged_mesh_npz(path)
    np.testing.assert_array_equal(committed.faces, generated.faces)
    np.testing.assert_allclose(committed.vertices, generated.vertices, atol=1e-6)
    np.testing.assert_allclose(committed.weights, generated.weights, atol=1e-6)
    np.testing.assert_allclose(committed.skeleton.rest_positions,
                               generated.skeleton.rest_positions)


def test_rejects_bad_arguments():
    with pytest.raises(InputError):
        generate_template(voxel_size=0.5)
    with pytest.raises(InputError):
        generate_template(face_count=10)
    with pytest.raises(InputError):
        generate_template(shape="tall")
