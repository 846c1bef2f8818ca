"""Model sheets: the drawn views, their traced outlines and the joints placed on them."""

from sheetanim.sheet._joint_placement import (
    REQUIRED_SHEET_JOINTS,
    left_right_swaps,
    place_joints,
    swap_left_right,
    validate_joints,
)
from sheetanim.sheet._tracing import trace_views
from sheetanim.sheet._views import VIEW_NAMES, SheetView, ViewJoints

__all__ = [
    "left_right_swaps", "place_joints", "REQUIRED_SHEET_JOINTS", "SheetView",
    "swap_left_right", "trace_views", "validate_joints", "VIEW_NAMES", "ViewJoints",
]
