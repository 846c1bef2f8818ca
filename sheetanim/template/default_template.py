"""The default template character: the committed file in a checkout, else generated and cached."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import sheetanim
from sheetanim.io.rigged_mesh_npz import (
    read_rigged_mesh_npz,
    read_rigged_mesh_npz_attributes,
    write_rigged_mesh_npz,
)
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.template import implicit_body, skin_weights, template_mesh
from sheetanim.template.body_shape import BodyShape

# Bump when the generator changes in a way the parameters below do not capture.
_GENERATOR_VERSION = 1


def generator_key() -> str:
    """Short hash of everything that determines the default template (tables, constants)."""
    shape = BodyShape.default()
    parts = [
        str(_GENERATOR_VERSION),
        shape.parameters.tobytes().hex(),
        repr(implicit_body.primitive_specs()),
        repr((implicit_body.BLEND_RADIUS, implicit_body.CHAIN_BLEND_RADIUS)),
        repr((template_mesh.DEFAULT_VOXEL_SIZE, template_mesh.DEFAULT_FACE_COUNT)),
        repr((skin_weights.OWNERSHIP_SOFTNESS, skin_weights.DIFFUSION_TIME,
              skin_weights.DIFFUSION_STEPS, skin_weights.WEIGHT_FLOOR)),
    ]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def committed_template_path() -> Path:
    """``meshes/template.npz`` of the checkout the package runs from (may not exist)."""
    return Path(sheetanim.__file__).resolve().parents[1] / "meshes" / "template.npz"


def cached_template_path() -> Path:
    """Where a generated default template is cached (``$XDG_CACHE_HOME/sheetanim``)."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "sheetanim" / f"template-{generator_key()}.npz"


def load_template() -> RiggedMesh:
    """The default template character (:func:`generate_template` of the default shape).

    Reads the committed ``meshes/template.npz`` when it matches the current generator, else
    the user cache, else generates the mesh (about 10 s) and caches it. Values are float32
    precision either way.
    """
    key = generator_key()
    committed = committed_template_path()
    if committed.is_file() and read_rigged_mesh_npz_attributes(committed).get(
            "generator_key") == key:
        return read_rigged_mesh_npz(committed)
    cached = cached_template_path()
    if not cached.is_file():
        write_rigged_mesh_npz(cached, template_mesh.generate_template(),
                              {"generator_key": key})
    return read_rigged_mesh_npz(cached)
