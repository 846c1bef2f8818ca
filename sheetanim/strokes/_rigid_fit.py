"""Closed-form best rigid motion (rotation + translation, no reflection) between 2D point lists.

For equal-length sequences ``p`` (source) and ``q`` (target), corresponded by order, the
motion minimising ``sum_k |R p_k + T - q_k|^2`` is the 2D case of Kabsch / Umeyama: with
centred points ``p'``, ``q'`` and ``S_dot = sum p'.q'``, ``S_cross = sum p' x q'``, the angle is
``atan2(S_cross, S_dot)``, the translation maps the source centroid onto the target centroid, and
the residual is ``sum|p'|^2 + sum|q'|^2 - 2 sqrt(S_dot^2 + S_cross^2)``. Written by hand: the
closed form is three lines, and SheetAnim's synthesis (equation 3) needs it from running sums
(:func:`rigid_residual_from_sums`), which no library offers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError


def _points(value, argument: str) -> np.ndarray:
    return array_of_shape(value, ("n", 2), argument, finite=True, min_len=1, what="points")


def rotation_matrix(angle: float | np.ndarray) -> np.ndarray:
    """Counter-clockwise rotation matrices by ``angle`` radians.

    (..., 2, 2) float64 counter-clockwise rotation(s) by ``angle`` radians (in x-right, y-up terms;
    on a y-down image the same matrix turns clockwise).
    """
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


@dataclass(frozen=True, eq=False)
class RigidFit:
    """The best rigid motion of a source sequence onto a target sequence.

    Parameters
    ----------
    angle : float
        Rotation angle, radians, in (-pi, pi].
    translation : (2,) float64
        Applied after the rotation: ``target ~ rotation @ source + translation``.
    residual : float
        Sum of squared distances between the moved source and the target, >= 0.
    """

    angle: float
    translation: np.ndarray
    residual: float

    @cached_property
    def rotation(self) -> np.ndarray:
        """(2, 2) float64 rotation matrix, determinant +1."""
        return rotation_matrix(self.angle)

    def apply(self, points: np.ndarray) -> np.ndarray:
        """(n, 2) float64: ``points`` moved by this motion."""
        return np.asarray(points, dtype=np.float64) @ self.rotation.T + self.translation


def fit_rigid(source: np.ndarray, target: np.ndarray) -> RigidFit:
    """Best rotation + translation taking ``source`` (n, 2) onto ``target`` (n, 2), by order.

    Degenerate inputs have a well-defined answer: when every centred cross term vanishes
    (one point, all source points equal, ...) any angle is optimal and 0 is returned.
    """
    p = _points(source, "source")
    q = _points(target, "target")
    if p.shape != q.shape:
        raise InputError(f"expected equal shapes, got {p.shape} and {q.shape}",
                         argument="target")
    pm, qm = p.mean(axis=0), q.mean(axis=0)
    pc, qc = p - pm, q - qm
    s_dot = float(np.sum(pc * qc))
    s_cross = float(np.sum(pc[:, 0] * qc[:, 1] - pc[:, 1] * qc[:, 0]))
    angle = float(np.arctan2(s_cross, s_dot))
    residual = float(np.sum(pc * pc) + np.sum(qc * qc) - 2.0 * np.hypot(s_dot, s_cross))
    translation = qm - rotation_matrix(angle) @ pm
    return RigidFit(angle, translation, max(residual, 0.0))


def fit_rigid_many(sources: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Best rigid motions of many sources (k, n, 2) onto one target (n, 2).

    Returns
    -------
    angles : (k,) float64
    residuals : (k,) float64
        Sum of squared distances of each moved source to the target.
    """
    p = np.asarray(sources, dtype=np.float64)
    q = _points(target, "target")
    if p.ndim != 3 or p.shape[1:] != q.shape:
        raise InputError(f"expected (k, {len(q)}, 2) sources, got {p.shape}",
                         argument="sources")
    pc = p - p.mean(axis=1, keepdims=True)
    qc = q - q.mean(axis=0)
    s_dot = np.einsum("knd,nd->k", pc, qc)
    s_cross = pc[:, :, 0] @ qc[:, 1] - pc[:, :, 1] @ qc[:, 0]
    residual = (np.einsum("knd,knd->k", pc, pc) + float(np.sum(qc * qc))
                - 2.0 * np.hypot(s_dot, s_cross))
    return np.arctan2(s_cross, s_dot), np.maximum(residual, 0.0)


def rigid_residual_from_sums(count, sum_p, sum_q, sum_pp, sum_qq, sum_dot, sum_cross):
    """Best-rigid-fit residual from raw (uncentred) sums over corresponded pairs; broadcasts.

    Parameters
    ----------
    count : (...) number of pairs n.
    sum_p, sum_q : (..., 2) sums of source and target points.
    sum_pp, sum_qq : (...) sums of squared norms.
    sum_dot, sum_cross : (...) sums of ``p . q`` and ``p x q = p_x q_y - p_y q_x``.

    Returns
    -------
    (...) float64, clamped at 0 against rounding.
    """
    n = np.asarray(count, dtype=np.float64)
    sp, sq = np.asarray(sum_p, dtype=np.float64), np.asarray(sum_q, dtype=np.float64)
    dot = sum_dot - (sp[..., 0] * sq[..., 0] + sp[..., 1] * sq[..., 1]) / n
    cross = sum_cross - (sp[..., 0] * sq[..., 1] - sp[..., 1] * sq[..., 0]) / n
    centred = sum_pp + sum_qq - (np.sum(sp * sp, -1) + np.sum(sq * sq, -1)) / n
    return np.maximum(centred - 2.0 * np.hypot(dot, cross), 0.0)
