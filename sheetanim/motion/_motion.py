"""Poses and motions of the canonical skeleton (or any :class:`~sheetanim.skeleton.Skeleton`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.skeleton import Skeleton


@dataclass(frozen=True, eq=False)
class Motion:
    """A sequence of poses.

    Parameters
    ----------
    skeleton : Skeleton
        The skeleton the rotations drive.
    rotations : (F, J, 4) float64
        Local joint rotations per frame, scalar-last unit quaternions.
    root_positions : (F, 3) float64
        World position of the root joint per frame, metres.
    fps : float
        Frames per second.
    """

    skeleton: Skeleton
    rotations: np.ndarray
    root_positions: np.ndarray
    fps: float

    def __post_init__(self) -> None:
        rot = np.asarray(self.rotations, dtype=np.float64)
        root = np.asarray(self.root_positions, dtype=np.float64)
        n = len(self.skeleton)
        if rot.ndim != 3 or rot.shape[1:] != (n, 4) or rot.shape[0] == 0:
            raise InputError(f"expected (frames >= 1, {n}, 4) quaternions, got {rot.shape}",
                             argument="rotations")
        if root.shape != (rot.shape[0], 3):
            raise InputError(f"expected ({rot.shape[0]}, 3), got {root.shape}",
                             argument="root_positions")
        if not (np.all(np.isfinite(rot)) and np.all(np.isfinite(root))):
            raise InputError("expected finite values", argument="rotations/root_positions")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise InputError(f"expected a positive frame rate, got {self.fps}", argument="fps")
        norms = np.linalg.norm(rot, axis=-1, keepdims=True)
        if np.any(norms < 1e-8):
            raise InputError("expected unit quaternions, found a zero one", argument="rotations")
        object.__setattr__(self, "rotations", frozen_array(rot / norms))
        object.__setattr__(self, "root_positions", frozen_array(root))
        object.__setattr__(self, "fps", float(self.fps))

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.rotations.shape[0])

    @cached_property
    def _kinematics(self) -> tuple[np.ndarray, np.ndarray]:
        return self.skeleton.forward_kinematics(self.rotations, self.root_positions)

    @property
    def global_rotations(self) -> np.ndarray:
        """(F, J, 3, 3) float64: world rotation of every joint frame."""
        return self._kinematics[0]

    @property
    def positions(self) -> np.ndarray:
        """(F, J, 3) float64: world position of every joint, metres."""
        return self._kinematics[1]

    def slice(self, start: int, stop: int | None = None, step: int = 1) -> Motion:
        """Frames ``start:stop:step`` as a new motion (fps divided by ``step``)."""
        sel = slice(start, stop, step)
        return Motion(self.skeleton, self.rotations[sel], self.root_positions[sel],
                      self.fps / step)

    def pose(self, frame: int) -> Motion:
        """One frame as a one-frame motion."""
        if not -self.frames <= frame < self.frames:
            raise InputError(f"frame {frame} out of range 0..{self.frames - 1}", argument="frame")
        frame %= self.frames
        return self.slice(frame, frame + 1)
