"""Synthetic examples: cartoon characters drawn as hand-drawn model sheets with ground truth."""

from sheetanim.examples.character_design import (
    PRESET_NAMES,
    REGIONS,
    SIDE_POSES,
    CharacterDesign,
    angles_to_rotations,
)
from sheetanim.examples.hand_drawn_strokes import SketchStyle
from sheetanim.examples.sheet_generator import (
    BUNDLED_EXAMPLE_FILES,
    SIDE_AZIMUTHS,
    GeneratedSheet,
    bundled_example_sheet,
    character_mesh,
    generate_model_sheet,
)

__all__ = ["BUNDLED_EXAMPLE_FILES", "PRESET_NAMES", "REGIONS", "SIDE_AZIMUTHS", "SIDE_POSES",
           "CharacterDesign", "GeneratedSheet", "SketchStyle", "angles_to_rotations",
           "bundled_example_sheet", "character_mesh", "generate_model_sheet"]
