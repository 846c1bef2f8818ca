"""What a render pass hands back, and the checks and bounds the renderer applies to its input.

Plain numpy (no GL): :mod:`sheetanim.render._renderer` draws; this module holds the buffers it fills
(:class:`FrameBuffers`), input validation, the screen box rasterisation is confined to, and
the winding test that decides when faces pointing away can be culled.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim._checks import array_of_shape
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array

BACKGROUND_BONE = -1
"""Bone id of pixels that no face covers."""

BACKGROUND_FACE = -1
"""Face id of pixels that no face covers."""



@dataclass(frozen=True, eq=False)
class FrameBuffers:
    """What one render pass saw at every pixel.

    Rows run top to bottom and columns left to right, matching
    :meth:`sheetanim.camera.Camera.project`.

    Parameters
    ----------
    depth : (H, W) float32
        View-space depth of the nearest surface (distance in front of the camera along its
        view axis, metres); ``inf`` where no surface was drawn.
    bone_ids : (H, W) int16
        Bone (joint index) of the face seen at each pixel, ``-1`` for background.
    colour : (H, W, 4) uint8 or None
        Straight RGBA of the per-vertex colours interpolated across faces (alpha 0 on the
        background), when the pass was given vertex colours.
    """

    depth: np.ndarray
    bone_ids: np.ndarray
    colour: np.ndarray | None = None

    def __post_init__(self) -> None:
        # A render pass's buffers, handed over every frame: made read-only, not copied.
        depth = frozen_array(self.depth, np.float32, copy=False)
        ids = frozen_array(self.bone_ids, np.int16, copy=False)
        if depth.ndim != 2 or ids.shape != depth.shape:
            raise InputError(f"expected equal (H, W) buffers, got {depth.shape} and {ids.shape}",
                             argument="depth/bone_ids")
        object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "bone_ids", ids)
        if self.colour is not None:
            colour = array_of_shape(frozen_array(self.colour, np.uint8, copy=False),
                                    (*depth.shape, 4),
                                    "colour", dtype=np.uint8, what="colour buffer")
            object.__setattr__(self, "colour", colour)

    @property
    def height(self) -> int:
        return self.depth.shape[0]

    @property
    def width(self) -> int:
        return self.depth.shape[1]

    @cached_property
    def mask(self) -> np.ndarray:
        """(H, W) bool: pixels covered by the mesh."""
        return self.bone_ids >= 0


def check_mesh(vertices: np.ndarray, faces: np.ndarray, face_bones: np.ndarray):
    """``(vertices, faces, face_bones)`` as arrays, or InputError naming the bad one."""
    v = array_of_shape(vertices, ("V", 3), "vertices", dtype=None, what="positions")
    f = np.asarray(faces)
    b = np.asarray(face_bones)
    if f.ndim != 2 or f.shape[1] != 3 or (f.size and (f.min() < 0 or f.max() >= len(v))):
        raise InputError(f"expected (T, 3) indices into {len(v)} vertices", argument="faces")
    if b.shape != (len(f),) or (b.size and (b.min() < 0 or b.max() >= np.iinfo(np.int16).max)):
        raise InputError(f"expected ({len(f)},) bone indices in 0..32766", argument="face_bones")
    return v, f, b


def outward_winding(faces: np.ndarray, vertices: np.ndarray) -> int:
    """+1: closed mesh wound counter-clockwise seen from outside; -1: clockwise; 0: neither.

    Closed and consistently wound: every directed edge appears exactly once and its reverse
    exactly once. The sign of the enclosed volume then tells outward from inward winding.
    """
    faces = np.asarray(faces, np.int64)
    if not len(faces):
        return 0
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    n = int(faces.max()) + 1
    directed = edges[:, 0] * n + edges[:, 1]
    reverse = edges[:, 1] * n + edges[:, 0]
    if len(np.unique(directed)) != len(directed):
        return 0
    if not np.array_equal(np.sort(directed), np.sort(reverse)):
        return 0
    v = np.asarray(vertices, np.float64)[faces]
    volume = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0
    return 0 if volume == 0 else int(np.sign(volume))


def check_colours(vertex_colours: np.ndarray, n_vertices: int) -> np.ndarray:
    """(V, 4) float32 in [0, 1], or InputError."""
    colours = array_of_shape(vertex_colours, (n_vertices, 4), "vertex_colours",
                             dtype=np.float32, finite=True, what="RGBA per vertex")
    return np.clip(colours, 0.0, 1.0)


def screen_box(vertices: np.ndarray, camera: Camera) -> tuple[int, int, int, int]:
    """Pixel box ``(x0, y0, x1, y1)`` (exclusive ends) holding every rasterised pixel.

    The whole image when a perspective camera has vertices at or behind its near plane,
    where projected coordinates do not bound the triangles.
    """
    if len(vertices) == 0:
        return 0, 0, 0, 0
    if not camera.is_orthographic and camera.view_depth(vertices).min() <= camera.znear:
        return 0, 0, camera.width, camera.height
    px = camera.project(vertices)
    lo = np.floor(px.min(axis=0)).astype(int) - 1
    hi = np.ceil(px.max(axis=0)).astype(int) + 1
    lo = np.clip(lo, 0, [camera.width, camera.height])
    hi = np.clip(hi, 0, [camera.width, camera.height])
    return int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])
