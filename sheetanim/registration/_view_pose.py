"""The template's pose and camera for one view of a model sheet."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.sheet import VIEW_NAMES
from sheetanim.skeleton import Skeleton


@dataclass(frozen=True, eq=False)
class ViewPose:
    """How the (reproportioned) template stands in one view of the sheet.

    Parameters
    ----------
    view : str
        ``'front'`` or ``'side'``.
    skeleton : Skeleton
        The template skeleton with the drawing's bone lengths; its rest pose is the template's
        T-pose, so the registered mesh is kept in that rest pose and any motion drives it.
    rotations : (J, 4) float64
        Local joint rotations (scalar-last quaternions) that give the drawn pose.
    root_position : (3,) float64
        World position of the root joint, metres.
    camera : Camera
        Orthographic (weak-perspective) camera whose ``project`` maps world points to this
        view's source-image pixels; its width and height are the source image's.
    """

    view: str
    skeleton: Skeleton
    rotations: np.ndarray
    root_position: np.ndarray
    camera: Camera

    def __post_init__(self) -> None:
        if self.view not in VIEW_NAMES:
            raise InputError(f"expected one of {VIEW_NAMES}, got {self.view!r}", argument="view")
        rot = frozen_array(self.rotations)
        root = frozen_array(self.root_position)
        if rot.shape != (len(self.skeleton), 4) or root.shape != (3,):
            raise InputError(f"expected ({len(self.skeleton)}, 4) rotations and a (3,) root",
                             argument="rotations/root_position")
        if not self.camera.is_orthographic:
            raise InputError("expected an orthographic camera", argument="camera")
        object.__setattr__(self, "rotations", rot)
        object.__setattr__(self, "root_position", root)

    @cached_property
    def joint_positions(self) -> np.ndarray:
        """(J, 3) float64: posed world joint positions."""
        return self.skeleton.forward_kinematics(self.rotations, self.root_position)[1]

    @cached_property
    def joint_pixels(self) -> np.ndarray:
        """(J, 2) float64: posed joints projected into the source image."""
        return self.camera.project(self.joint_positions)
