"""A skinned triangle mesh bound to a skeleton."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.skeleton import Skeleton


@dataclass(frozen=True, eq=False)
class RiggedMesh:
    """A triangle mesh in its rest pose with linear-blend skin weights.

    Parameters
    ----------
    vertices : (V, 3) float64
        Rest-pose vertex positions, metres, in the skeleton's rest frame.
    faces : (T, 3) int64
        Triangles as vertex indices, counter-clockwise seen from outside.
    weights : (V, J) float64
        Skin weight of each vertex for each joint's bone; rows sum to 1.
    skeleton : Skeleton
        The skeleton the weights refer to (``J`` joints).
    """

    vertices: np.ndarray
    faces: np.ndarray
    weights: np.ndarray
    skeleton: Skeleton

    def __post_init__(self) -> None:
        v = array_of_shape(frozen_array(self.vertices), ("V", 3), "vertices", finite=True,
                           what="positions")
        f = frozen_array(self.faces, np.int64)
        w = frozen_array(self.weights)
        n = len(self.skeleton)
        if f.ndim != 2 or f.shape[1] != 3 or (f.size and (f.min() < 0 or f.max() >= len(v))):
            raise InputError(f"expected (T, 3) indices into {len(v)} vertices", argument="faces")
        if w.shape != (len(v), n) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise InputError(f"expected non-negative ({len(v)}, {n}) weights, got {w.shape}",
                             argument="weights")
        if not np.allclose(w.sum(axis=1), 1.0, atol=1e-6):
            raise InputError("expected every vertex's weights to sum to 1", argument="weights")
        for name, value in (("vertices", v), ("faces", f), ("weights", w)):
            object.__setattr__(self, name, value)

    @cached_property
    def vertex_bones(self) -> np.ndarray:
        """(V,) int64: the joint whose bone has the largest weight at each vertex."""
        return np.argmax(self.weights, axis=1)

    @cached_property
    def face_bones(self) -> np.ndarray:
        """(T,) int64: the joint whose bone dominates each face (largest summed corner weight)."""
        return np.argmax(self.weights[self.faces].sum(axis=1), axis=1)

    def with_vertices(self, vertices: np.ndarray, skeleton: Skeleton | None = None) -> RiggedMesh:
        """Same topology and weights, new rest positions (and optionally a new rest skeleton)."""
        return RiggedMesh(vertices, self.faces, self.weights,
                          self.skeleton if skeleton is None else skeleton)
