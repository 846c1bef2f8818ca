"""The registered mesh's outline over each view (no Qt; runs on a worker thread)."""

from __future__ import annotations

from collections.abc import Mapping

import cv2
import numpy as np

from sheetanim.registration import pose_from_record, register_sheet, render_silhouette
from sheetanim.render import FrameRenderer
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import SheetView, ViewJoints
from sheetanim_gui.document import RegistrationState


def silhouette_outline(mask: np.ndarray) -> list[np.ndarray]:
    """Outer boundaries of a (H, W) bool silhouette as closed (n, 2) pixel polylines."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    # Boundary pixels' centres sit at +0.5 in sheet coordinates.
    return [c.reshape(-1, 2).astype(np.float64) + 0.5 for c in contours if len(c) >= 3]


def mesh_outlines(mesh: RiggedMesh, record: Mapping, views: Mapping[str, SheetView],
                  renderer: FrameRenderer) -> dict[str, list[np.ndarray]]:
    """The mesh posed as registered in each view, rendered and outlined."""
    out = {}
    for name in views:
        pose_record = record.get("poses", {}).get(name)
        if pose_record is not None:
            pose = pose_from_record(name, pose_record, mesh)
            out[name] = silhouette_outline(render_silhouette(mesh, pose, renderer))
    return out


def register_views(views: Mapping[str, SheetView],
                   joints: Mapping[str, ViewJoints]) -> RegistrationState:
    """Run registration and outline the result, with a renderer of this thread."""
    with FrameRenderer() as renderer:
        reg = register_sheet(views, joints, renderer=renderer)
        record = reg.to_record()
        return RegistrationState(record, reg.mesh,
                                 mesh_outlines(reg.mesh, record, views, renderer))


def outline_registration(state: RegistrationState,
                         views: Mapping[str, SheetView]) -> dict[str, list[np.ndarray]]:
    """Outlines of a stored registration, with a renderer of this thread."""
    with FrameRenderer() as renderer:
        return mesh_outlines(state.mesh, state.record, views, renderer)
