"""Mesh-sketch registration (SheetAnim section 4): the template posed and shaped like the sheet.

One call runs the whole stage: joints completed from the masks, pose matching from the front
and side joints (4.1), then shape fitting to the drawn contours (4.2). The result keeps the
registered mesh in its rest pose so any motion drives it, plus each view's pose and camera.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from sheetanim._timing import timed
from sheetanim.errors import InputError
from sheetanim.io.camera_record import camera_from_record, camera_record
from sheetanim.registration._binding import BindingCheck, check_binding
from sheetanim.registration._pose_matching import match_pose
from sheetanim.registration._shape_fitting import fit_shape
from sheetanim.registration._view_pose import ViewPose
from sheetanim.render import FrameRenderer
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import (
    VIEW_NAMES,
    SheetView,
    ViewJoints,
    place_joints,
    template_head_joints,
)
from sheetanim.template import BodyShape, load_template


@dataclass(frozen=True, eq=False)
class Registration:
    """The template registered to a model sheet.

    Parameters
    ----------
    mesh : RiggedMesh
        Registered mesh in the rest pose of the drawing's skeleton.
    body_shape : BodyShape
        Parametric shape fitted before the per-vertex refinement.
    poses : dict of str to ViewPose
        Pose and camera per view.
    joints : dict of str to ViewJoints
        The sheet's joints per view (given ones plus those placed from the mask), in the
        sheet's convention; the template is posed on them with its own head joint
        (:func:`sheetanim.sheet.template_head_joints`).
    iou : dict of str to float
        Silhouette IoU of the registered mesh against each view's mask.
    joint_error_px : dict of str to float
        Mean distance between the posed skeleton's projected joints and the view's joints.
    separate_poses : bool
        The side view was drawn in another pose than the front and was fitted on its own.
    warnings : tuple of str
        Pose matching's notes and one line per body part that does not follow its bone.
    binding : BindingCheck
        How well each body part of ``mesh`` lies along its bone (:func:`check_binding`).
    seconds : float
        Wall time of the registration.
    stages : dict of str to float
        Wall time of each stage (``joints``, ``pose``, ``shape``), seconds.
    """

    mesh: RiggedMesh
    body_shape: BodyShape
    poses: dict[str, ViewPose]
    joints: dict[str, ViewJoints]
    iou: dict[str, float]
    joint_error_px: dict[str, float]
    separate_poses: bool
    warnings: tuple[str, ...]
    binding: BindingCheck
    seconds: float
    stages: dict[str, float]

    def to_record(self) -> dict[str, Any]:
        """JSON-serialisable summary for ``project.json`` (the mesh is stored beside it)."""
        return {
            "iou": {k: round(v, 5) for k, v in self.iou.items()},
            "joint_error_px": {k: round(v, 3) for k, v in self.joint_error_px.items()},
            "separate_poses": self.separate_poses,
            "seconds": round(self.seconds, 3),
            "stages": {k: round(v, 3) for k, v in self.stages.items()},
            "warnings": list(self.warnings),
            "binding": self.binding.to_record(),
            "body_shape": [float(v) for v in self.body_shape.parameters],
            "poses": {name: _pose_record(p) for name, p in self.poses.items()},
        }


def _pose_record(pose: ViewPose) -> dict[str, Any]:
    return {
        "rotations": pose.rotations.round(9).tolist(),
        "root_position": pose.root_position.round(9).tolist(),
        "bone_rest_positions": pose.skeleton.rest_positions.round(9).tolist(),
        "camera": camera_record(pose.camera),
    }


def pose_from_record(view: str, record: Mapping[str, Any], mesh: RiggedMesh) -> ViewPose:
    """Rebuild a :class:`ViewPose` stored by :meth:`Registration.to_record`."""
    try:
        camera = camera_from_record(record["camera"], f"the {view} view's camera")
        skeleton = mesh.skeleton.with_rest_positions(np.array(record["bone_rest_positions"]))
        return ViewPose(view, skeleton, np.array(record["rotations"]),
                        np.array(record["root_position"]), camera)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"expected a stored view pose for the {view} view ({exc})",
                         argument="registration") from exc


def joint_reprojection_error(pose: ViewPose, joints: ViewJoints) -> float:
    """Mean pixel distance between the pose's projected joints and ``joints`` (placed ones)."""
    placed = [i for i, n in enumerate(pose.skeleton.names)
              if joints.get(n) is not None]
    if not placed:
        return float("nan")
    given = np.array([joints.get(pose.skeleton.names[i]) for i in placed])
    return float(np.linalg.norm(pose.joint_pixels[placed] - given, axis=1).mean())


def register_sheet(
    views: Mapping[str, SheetView],
    joints: Mapping[str, ViewJoints] | None = None,
    *,
    template: RiggedMesh | None = None,
    renderer: FrameRenderer | None = None,
    iterations: int = 3,
) -> Registration:
    """Pose and shape the template like the character drawn on the sheet.

    Parameters
    ----------
    views : mapping of ``'front'`` (and optionally ``'side'``) to SheetView
    joints : mapping of view name to ViewJoints, optional
        Joints the user placed or adjusted; missing ones (or whole views) are placed from the
        view's mask.
    template : RiggedMesh, optional
        Template in its rest pose (default :func:`sheetanim.template.load_template`).
    renderer : FrameRenderer, optional
        Reused when given.
    iterations : int
        Shape-fitting rounds after the parametric start.

    Returns
    -------
    Registration
    """
    start = time.perf_counter()
    if "front" not in views:
        raise InputError(f"expected a front view, got {sorted(views)}", argument="views")
    for name, view in views.items():
        if name not in VIEW_NAMES or not isinstance(view, SheetView) or view.name != name:
            raise InputError(f"expected SheetViews keyed by their names {VIEW_NAMES}",
                             argument="views")
    joints = dict(joints or {})
    stages: dict[str, float] = {}
    with timed(stages, "joints"):
        complete = {name: place_joints(view, known=joints.get(name))
                    for name, view in views.items()}
    sizes = {name: (int(v.image_size[0]), int(v.image_size[1])) for name, v in views.items()}
    with timed(stages, "pose"):
        # The template is posed on its own head convention (the skull's base, not the face).
        posed_on = {name: template_head_joints(j) for name, j in complete.items()}
        match = match_pose(posed_on["front"], posed_on.get("side"), image_sizes=sizes)
    template = load_template() if template is None else template
    own = renderer is None
    renderer = FrameRenderer() if own else renderer
    try:
        with timed(stages, "shape"):
            fit = fit_shape(template, {name: (views[name], match.views[name])
                                       for name in views},
                            renderer=renderer, iterations=iterations)
    finally:
        if own:
            renderer.close()
    errors = {name: joint_reprojection_error(match.views[name], posed_on[name])
              for name in views}
    binding = check_binding(fit.mesh, fit.body_shape)
    return Registration(
        mesh=fit.mesh, body_shape=fit.body_shape, poses=dict(match.views), joints=complete,
        iou=dict(fit.iou), joint_error_px=errors, separate_poses=match.separate_poses,
        warnings=tuple(match.warnings) + binding.warnings, binding=binding,
        seconds=time.perf_counter() - start, stages=stages)
