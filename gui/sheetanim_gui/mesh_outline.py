"""The registered mesh's outline over each view (no Qt; runs on a worker thread)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sheetanim.registration import register_sheet, registered_outlines
from sheetanim.render import FrameRenderer
from sheetanim.sheet import SheetView, ViewJoints
from sheetanim_gui.document_state import RegistrationState


def register_views(views: Mapping[str, SheetView],
                   joints: Mapping[str, ViewJoints]) -> RegistrationState:
    """Run registration and outline the result, with a renderer of this thread."""
    with FrameRenderer() as renderer:
        reg = register_sheet(views, joints, renderer=renderer)
        record = reg.to_record()
        return RegistrationState(record, reg.mesh,
                                 registered_outlines(reg.mesh, record, renderer, views))


def outline_registration(state: RegistrationState,
                         views: Mapping[str, SheetView]) -> dict[str, list[np.ndarray]]:
    """Outlines of a stored registration, with a renderer of this thread."""
    with FrameRenderer() as renderer:
        return registered_outlines(state.mesh, state.record, renderer, views)
