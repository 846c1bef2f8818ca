"""Frame geometry: skinning, camera paths, offscreen depth and bone-id renders, bone curves."""

from sheetanim.render._bone_curves import OCCLUDING, BoneCurve, FrameCurves, extract_bone_curves
from sheetanim.render._camera_paths import CameraPath, camera_for_frame, parse_camera_spec
from sheetanim.render._compositing import composite_layers, drawn_box, premultiplied_to_straight
from sheetanim.render._contact_sheet import contact_sheet_frames, motion_contact_sheet
from sheetanim.render._curve_drawing import draw_bone_curves
from sheetanim.render._frame_geometry import (
    FrameCancelled,
    FrameGeometry,
    frame_geometry,
    iter_frame_geometry,
    stop_if_cancelled,
)
from sheetanim.render._framing import fit_frame_range
from sheetanim.render._region_outlines import RegionOutlines, RegionPalette, region_outlines
from sheetanim.render._renderer import FrameBuffers, FrameRenderer
from sheetanim.render._skinning import bone_transforms, skin
from sheetanim.render._texture import SurfaceTexture

__all__ = [
    "bone_transforms", "BoneCurve", "camera_for_frame", "CameraPath", "composite_layers",
    "contact_sheet_frames", "draw_bone_curves", "drawn_box", "extract_bone_curves",
    "fit_frame_range", "FrameBuffers", "FrameCancelled", "FrameCurves", "frame_geometry",
    "FrameGeometry", "FrameRenderer", "iter_frame_geometry", "motion_contact_sheet",
    "OCCLUDING", "parse_camera_spec", "premultiplied_to_straight", "region_outlines",
    "RegionOutlines", "RegionPalette", "skin",
    "stop_if_cancelled", "SurfaceTexture",
]
