"""The template character: a parametric implicit mannequin, meshed, skinned and reshaped."""

from sheetanim.template.body_shape import BodyShape, bone_frames
from sheetanim.template.default_template import generator_key, load_template
from sheetanim.template.reshape import reshape
from sheetanim.template.template_mesh import generate_template

__all__ = ["BodyShape", "bone_frames", "generate_template", "generator_key", "load_template",
           "reshape"]
