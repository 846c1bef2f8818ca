"""Strokes: capture, styles, line art, synthesis (SheetAnim 5.2), carrying, smoothing."""

from sheetanim.strokes._capture import capture_strokes
from sheetanim.strokes._flicker import summarize_flicker
from sheetanim.strokes._frame_strokes import (
    MAX_PART_PX,
    frame_strokes,
    joined_curves,
    sheet_scale_camera,
)
from sheetanim.strokes._line_art import line_ink_mask
from sheetanim.strokes._metrics import coverage, fidelity, style_distance
from sheetanim.strokes._raster import render_strokes, stroke_outline
from sheetanim.strokes._sampling import resample_stroke
from sheetanim.strokes._stroke import Stroke, StrokeStyle
from sheetanim.strokes._styles import DEFAULT_SPACING_PX, STYLE_NAMES, bundled_style, style_strokes
from sheetanim.strokes._synthesis import (
    sampled_boundaries,
    synthesis_tables,
    synthesize_curve,
    synthesize_curves,
    synthesize_frame,
)
from sheetanim.strokes._synthesis_reference import synthesize_curve_reference
from sheetanim.strokes._temporal_smoothing import FramePose, SmoothingOptions, smooth_frame

__all__ = [
    "bundled_style", "capture_strokes", "coverage", "DEFAULT_SPACING_PX", "fidelity",
    "frame_strokes", "FramePose", "joined_curves", "line_ink_mask", "MAX_PART_PX", "render_strokes",
    "resample_stroke", "sampled_boundaries", "sheet_scale_camera", "smooth_frame",
    "SmoothingOptions", "Stroke", "stroke_outline", "StrokeStyle", "style_distance",
    "STYLE_NAMES", "style_strokes", "summarize_flicker", "synthesis_tables", "synthesize_curve",
    "synthesize_curve_reference", "synthesize_curves", "synthesize_frame",
]
