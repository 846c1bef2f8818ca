"""Mesh-sketch registration (SheetAnim 4): the template posed and shaped like the sheet."""

from sheetanim.registration._overlay import registered_outlines, registration_overlay
from sheetanim.registration._register import pose_from_record, register_sheet
from sheetanim.registration._shape_fitting import blended_transforms, fit_shape, render_silhouette
from sheetanim.registration._silhouette_matching import outer_outline
from sheetanim.registration._view_pose import ViewPose

__all__ = [
    "blended_transforms", "fit_shape", "outer_outline", "pose_from_record", "register_sheet",
    "registered_outlines", "registration_overlay", "render_silhouette", "ViewPose",
]
