"""Detail-preserving deformation of a rest-pose mesh toward image-plane targets.

A Laplacian (bi-harmonic, cotangent) solve stands in for the mean-value encoding of Kraevoy
and Sheffer (2006): the displacement field ``d`` minimises ``d^T (L^T M^-1 L) d`` (so the
surface's Laplacian coordinates, its detail, change as little and as smoothly as possible)
plus a weak pull ``d^T M d`` toward the reference and soft linear constraints
``R_c (x_c + d_c) = g_c``. The constraints are linear in the rest-pose positions: a view's
projection of a linear-blend-skinned vertex is ``J (B_v x_v + t_v)``, so both views of a
model sheet, each in its own pose, constrain one rest-pose mesh in one solve.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import igl
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from sheetanim.errors import InputError


@dataclass(frozen=True, eq=False)
class LinearConstraints:
    """Soft linear constraints on single vertices: ``rows[c] @ x[vertices[c]] = targets[c]``.

    Parameters
    ----------
    vertices : (c,) int64
    rows : (c, r, 3) float64
        Constraint rows per vertex (``r`` = 2 for an image-plane point), scaled so residuals
        are metres.
    targets : (c, r) float64
    weights : (c,) float64
        Relative weight of each constraint.
    """

    vertices: np.ndarray
    rows: np.ndarray
    targets: np.ndarray
    weights: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=np.int64)
        rows = np.asarray(self.rows, dtype=np.float64)
        tg = np.asarray(self.targets, dtype=np.float64)
        w = np.asarray(self.weights, dtype=np.float64)
        c = len(v)
        if (v.ndim != 1 or rows.ndim != 3 or rows.shape[0] != c or rows.shape[2] != 3
                or tg.shape != rows.shape[:2] or w.shape != (c,)):
            raise InputError("expected (c,) vertices, (c, r, 3) rows, (c, r) targets and (c,) "
                             "weights", argument="constraints")
        for name, value in (("vertices", v), ("rows", rows), ("targets", tg), ("weights", w)):
            object.__setattr__(self, name, value)

    @staticmethod
    def concatenate(parts: list[LinearConstraints]) -> LinearConstraints:
        """All constraints of ``parts`` (each with the same ``r``)."""
        if not parts:
            return LinearConstraints(np.zeros(0, np.int64), np.zeros((0, 2, 3)),
                                     np.zeros((0, 2)), np.zeros(0))
        return LinearConstraints(np.concatenate([p.vertices for p in parts]),
                                 np.concatenate([p.rows for p in parts]),
                                 np.concatenate([p.targets for p in parts]),
                                 np.concatenate([p.weights for p in parts]))


@dataclass(frozen=True, eq=False)
class LaplacianDeformer:
    """Bi-harmonic detail-preserving deformation of one reference mesh.

    Parameters
    ----------
    vertices : (V, 3) float64
        Reference (rest-pose) positions whose detail is kept.
    faces : (T, 3) int64
    stiffness : float
        Weight of the constraints relative to the bi-Laplacian energy, per square metre of
        residual; larger follows the targets more closely and keeps less detail.
    anchor : float
        Weight of the pull toward the reference (fixes the free directions, e.g. depth of a
        front-only drawing).
    """

    vertices: np.ndarray
    faces: np.ndarray
    stiffness: float = 2.0e4
    anchor: float = 1.0e2

    @cached_property
    def _energy(self) -> sp.csr_matrix:
        v = np.asarray(self.vertices, dtype=np.float64)
        f = np.asarray(self.faces, dtype=np.int64)
        lap = igl.cotmatrix(v, f)
        mass = igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
        mass = np.maximum(mass, 1e-12)
        area = mass.sum()
        # Normalise by the total area so weights do not depend on the body's size.
        q = (lap.T @ sp.diags(1.0 / mass) @ lap) * area + self.anchor * sp.diags(mass / area)
        return sp.kron(q, sp.eye(3), format="csr")

    def solve(self, constraints: LinearConstraints, base: np.ndarray | None = None
              ) -> np.ndarray:
        """Deformed positions meeting ``constraints`` as closely as the energy allows.

        Parameters
        ----------
        constraints : LinearConstraints
        base : (V, 3) float64, optional
            Positions the smooth displacement is added to (an earlier result, so iterations
            build on each other); the reference ``vertices`` when omitted. The operator stays
            the reference's.

        Returns
        -------
        (V, 3) float64
        """
        ref = np.asarray(self.vertices if base is None else base, dtype=np.float64)
        if ref.shape != np.shape(self.vertices):
            raise InputError(f"expected ({len(self.vertices)}, 3) positions", argument="base")
        n = len(ref)
        c = constraints
        if len(c.vertices) and (c.vertices.min() < 0 or c.vertices.max() >= n):
            raise InputError(f"expected vertex indices in 0..{n - 1}", argument="constraints")
        w = self.stiffness * c.weights
        # Residual of each constraint at the reference: R (x0 + d) - g.
        residual = np.einsum("crk,ck->cr", c.rows, ref[c.vertices]) - c.targets
        block = np.einsum("c,crk,crl->ckl", w, c.rows, c.rows)  # (c, 3, 3) R^T R
        rhs_v = -np.einsum("c,crk,cr->ck", w, c.rows, residual)  # (c, 3)
        rows = (3 * c.vertices[:, None, None] + np.arange(3)[None, :, None]).repeat(3, 2)
        cols = (3 * c.vertices[:, None, None] + np.arange(3)[None, None, :]).repeat(3, 1)
        data = sp.csr_matrix((block.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * n, 3 * n))
        rhs = np.zeros(3 * n)
        np.add.at(rhs, (3 * c.vertices[:, None] + np.arange(3)).ravel(), rhs_v.ravel())
        system = (self._energy + data).tocsc()
        # Symmetric positive definite: diagonal pivots keep the fill of the symmetric ordering.
        d = sla.splu(system, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True}).solve(rhs)
        return ref + d.reshape(n, 3)


def flipped_faces(reference: np.ndarray, deformed: np.ndarray, faces: np.ndarray) -> int:
    """Number of faces whose normal turned by more than 90 degrees between two meshes."""
    f = np.asarray(faces, dtype=np.int64)

    def normals(v: np.ndarray) -> np.ndarray:
        return np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])

    return int(np.count_nonzero(np.sum(normals(reference) * normals(deformed), axis=1) <= 0.0))
