"""Bi-Laplacian deformation with soft linear constraints."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from sheetanim.errors import InputError
from sheetanim.registration._mesh_deformation import (
    LaplacianDeformer,
    LinearConstraints,
    flipped_faces,
)


@pytest.fixture(scope="module")
def sphere():
    s = trimesh.creation.icosphere(subdivisions=3, radius=0.2)
    return np.asarray(s.vertices), np.asarray(s.faces)


def _xy_rows(n):
    return np.tile(np.array([[1.0, 0, 0], [0, 1.0, 0]]), (n, 1, 1))


def test_no_constraints_keeps_the_mesh(sphere):
    v, f = sphere
    out = LaplacianDeformer(v, f).solve(LinearConstraints.concatenate([]))
    np.testing.assert_allclose(out, v, atol=1e-12)


def test_constraint_moves_only_its_plane_and_smoothly(sphere):
    v, f = sphere
    j = int(np.argmax(v[:, 0]))  # rightmost vertex, pulled 3 cm further right in x, y only
    k = int(np.argmin(v[:, 0]))  # leftmost vertex held where it is
    goal = np.array([v[j, :2] + [0.03, 0.0], v[k, :2]])
    c = LinearConstraints(np.array([j, k]), _xy_rows(2), goal, np.ones(2))
    out = LaplacianDeformer(v, f, stiffness=1e6).solve(c)
    assert np.linalg.norm(out[j, :2] - goal[0]) < 0.003
    moved = np.linalg.norm(out - v, axis=1)
    near = np.linalg.norm(v - v[j], axis=1) < 0.05
    far = np.linalg.norm(v - v[k], axis=1) < 0.1
    assert moved[near].mean() > 5 * moved[far].mean()  # a smooth bump, not a spike
    assert flipped_faces(v, out, f) == 0


def test_base_keeps_earlier_rounds(sphere):
    v, f = sphere
    deformer = LaplacianDeformer(v, f)
    shifted = v + [0.01, 0.0, 0.0]
    out = deformer.solve(LinearConstraints.concatenate([]), base=shifted)
    np.testing.assert_allclose(out, shifted, atol=1e-12)
    with pytest.raises(InputError, match="base"):
        deformer.solve(LinearConstraints.concatenate([]), base=v[:10])


def test_flipped_faces_counts_turned_triangles(sphere):
    v, f = sphere
    out = v.copy()
    out[f[0, 0]], out[f[0, 1]] = v[f[0, 1]], v[f[0, 0]]  # swap two corners: face 0 flips
    assert flipped_faces(v, out, f) >= 1
    assert flipped_faces(v, v, f) == 0


def test_bad_constraints_raise(sphere):
    v, f = sphere
    with pytest.raises(InputError, match="constraints"):
        LinearConstraints(np.array([0]), _xy_rows(2), np.zeros((1, 2)), np.ones(1))
    c = LinearConstraints(np.array([len(v)]), _xy_rows(1), np.zeros((1, 2)), np.ones(1))
    with pytest.raises(InputError, match="vertex indices"):
        LaplacianDeformer(v, f).solve(c)
