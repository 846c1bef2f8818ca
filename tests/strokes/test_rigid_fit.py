"""Closed-form rigid fit against brute force, degenerate inputs, sums form, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from sheetanim.errors import InputError
from sheetanim.strokes._rigid_fit import (
    fit_rigid,
    fit_rigid_many,
    rigid_residual_from_sums,
    rotation_matrix,
)


def brute_force(p: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """(angle, residual) by a 3600-angle grid refined with a bounded scalar search; the
    translation for a fixed angle is the centroid difference (exact)."""

    def residual(angle: float) -> float:
        moved = p @ rotation_matrix(angle).T
        return float(np.sum((moved - moved.mean(0) - (q - q.mean(0))) ** 2))

    grid = np.linspace(-np.pi, np.pi, 3601)
    values = [residual(a) for a in grid]
    k = int(np.argmin(values))
    fine = minimize_scalar(residual, bounds=(grid[max(k - 1, 0)], grid[min(k + 1, 3600)]),
                           method="bounded", options={"xatol": 1e-12})
    return float(fine.x), float(min(fine.fun, values[k]))


@pytest.mark.parametrize("seed", range(8))
def test_matches_brute_force_on_random_points(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    p = rng.normal(0, 20, (n, 2))
    q = rng.normal(0, 20, (n, 2)) + rng.normal(0, 100, 2)
    fit = fit_rigid(p, q)
    _angle, residual = brute_force(p, q)
    assert fit.residual <= residual + 1e-9 * (1 + residual)
    assert fit.residual == pytest.approx(residual, rel=1e-8, abs=1e-8)
    assert np.sum((fit.apply(p) - q) ** 2) == pytest.approx(fit.residual, rel=1e-9, abs=1e-9)


def test_recovers_an_exact_motion():
    rng = np.random.default_rng(3)
    p = rng.uniform(-50, 50, (25, 2))
    q = p @ rotation_matrix(2.2).T + [300.0, -40.0]
    fit = fit_rigid(p, q)
    assert fit.angle == pytest.approx(2.2, abs=1e-12)
    np.testing.assert_allclose(fit.translation, [300.0, -40.0], atol=1e-9)
    assert fit.residual == pytest.approx(0.0, abs=1e-9)
    assert np.linalg.det(fit.rotation) == pytest.approx(1.0)


def test_degenerate_inputs():
    q = np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]])
    same = np.full((3, 2), 7.0)  # all source points equal: any angle, residual is q's spread
    fit = fit_rigid(same, q)
    assert fit.angle == 0.0
    assert fit.residual == pytest.approx(np.sum((q - q.mean(0)) ** 2))
    np.testing.assert_allclose(fit.translation, q.mean(0) - 7.0)
    collinear = np.array([[1.0, 1.0], [2.0, 1.0], [5.0, 1.0]])
    _angle, residual = brute_force(collinear, q)
    assert fit_rigid(collinear, q).residual == pytest.approx(residual, abs=1e-8)
    one = fit_rigid([[1.0, 2.0]], [[5.0, -1.0]])
    assert one.residual == 0.0 and np.allclose(one.apply([[1.0, 2.0]]), [[5.0, -1.0]])


def test_reflections_are_not_allowed():
    p = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 3.0], [0.0, 8.0]])
    mirrored = p * [-1.0, 1.0]
    fit = fit_rigid(p, mirrored)
    _, residual = brute_force(p, mirrored)
    assert fit.residual == pytest.approx(residual, rel=1e-8) and fit.residual > 1.0


def test_sums_form_and_batch_agree_with_fit():
    rng = np.random.default_rng(7)
    ps = rng.normal(0, 30, (6, 12, 2)) + 500.0
    q = rng.normal(0, 30, (12, 2)) - 200.0
    angles, residuals = fit_rigid_many(ps, q)
    for p, angle, residual in zip(ps, angles, residuals, strict=True):
        fit = fit_rigid(p, q)
        assert angle == pytest.approx(fit.angle, abs=1e-9)
        assert residual == pytest.approx(fit.residual, rel=1e-9)
        from_sums = rigid_residual_from_sums(
            len(p), p.sum(0), q.sum(0), np.sum(p * p), np.sum(q * q), np.sum(p * q),
            np.sum(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]))
        assert from_sums == pytest.approx(fit.residual, rel=1e-6)


def test_bad_input():
    with pytest.raises(InputError, match="finite"):
        fit_rigid([[0.0, np.nan], [1.0, 1.0]], [[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(InputError, match="equal shapes"):
        fit_rigid(np.zeros((3, 2)), np.zeros((4, 2)))
    with pytest.raises(InputError, match="points"):
        fit_rigid(np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(InputError, match="sources"):
        fit_rigid_many(np.zeros((3, 2)), np.zeros((3, 2)))
