"""Model sheets: the drawn views, their traced outlines and the joints placed on them."""

from sheetanim.sheet._from_images import (
    SourceImage,
    TracedSheet,
    read_source_images,
    trace_sheet_images,
)
from sheetanim.sheet._head_convention import template_head_joints
from sheetanim.sheet._joint_placement import (
    REQUIRED_SHEET_JOINTS,
    left_right_swaps,
    place_joints,
    swap_left_right,
    unsure_joints,
    validate_joints,
)
from sheetanim.sheet._tracing import trace_views
from sheetanim.sheet._views import VIEW_NAMES, SheetView, ViewJoints

__all__ = [
    "left_right_swaps", "place_joints", "read_source_images", "REQUIRED_SHEET_JOINTS",
    "SheetView", "SourceImage", "swap_left_right", "trace_sheet_images", "trace_views",
    "TracedSheet", "unsure_joints", "validate_joints", "VIEW_NAMES", "ViewJoints",
    "template_head_joints",
]
