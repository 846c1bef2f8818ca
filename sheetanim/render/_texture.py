"""A surface texture for the bone pass: images and per-vertex coordinates into them.

Plain numpy (no GL): :class:`SurfaceTexture` is what
:meth:`sheetanim.render.FrameRenderer.render` samples per pixel in the same pass as depth and
bone ids when it is given one. Up to two images (a model sheet's front and side views, for
:mod:`sheetanim.appearance`'s projective texturing), each vertex with texture coordinates
into both and a weight for each: a pixel's colour is the weighted mean of the two images at
its coordinates, interpolated across faces like any UV map (perspective-correct).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array

#: Images a texture holds at most (the bone pass samples two).
MAX_IMAGES = 2


@dataclass(frozen=True, eq=False)
class SurfaceTexture:
    """Images and, per vertex, where in each the vertex's colour lies.

    Parameters
    ----------
    images : tuple of (h, w, 3) uint8
        One or two RGB images.
    coordinates : (V, 4) float32
        Per vertex ``(s0, t0, s1, t1)``: texture coordinates in image 0 and image 1, as
        fractions of the width and height from the top-left corner (pixel ``(x, y)`` of an
        ``w x h`` image is ``(x / w, y / h)``; a texel's centre at ``(i + 0.5) / w``). With
        one image, ``s1, t1`` are ignored.
    weights : (V, 2) float32
        Per vertex, the weight of each image, >= 0 with a positive sum.
    """

    images: tuple[np.ndarray, ...]
    coordinates: np.ndarray
    weights: np.ndarray

    def __post_init__(self) -> None:
        images = tuple(self.images) if isinstance(self.images, (tuple, list)) else ()
        if not 1 <= len(images) <= MAX_IMAGES or any(
                np.asarray(i).dtype != np.uint8 or np.asarray(i).ndim != 3
                or np.asarray(i).shape[2] != 3 or 0 in np.asarray(i).shape for i in images):
            raise InputError(f"expected 1 to {MAX_IMAGES} (h, w, 3) uint8 images",
                             argument="images")
        coordinates = array_of_shape(self.coordinates, ("V", 4), "coordinates",
                                     dtype=np.float32, finite=True, what="texture coordinates")
        weights = array_of_shape(self.weights, (len(coordinates), 2), "weights",
                                 dtype=np.float32, finite=True, what="image weights")
        if np.any(weights < 0) or np.any(weights.sum(axis=1) <= 0):
            raise InputError("expected weights >= 0 with a positive sum per vertex",
                             argument="weights")
        object.__setattr__(self, "images",
                           tuple(frozen_array(i, np.uint8) for i in images))
        object.__setattr__(self, "coordinates", frozen_array(coordinates, np.float32))
        object.__setattr__(self, "weights", frozen_array(weights, np.float32))

    @property
    def vertex_count(self) -> int:
        return len(self.coordinates)

    def colours_at_vertices(self) -> np.ndarray:
        """(V, 3) float64 in [0, 1]: the blended colour at each vertex (nearest texel)."""
        out = np.zeros((self.vertex_count, 3))
        for k, image in enumerate(self.images):
            h, w = image.shape[:2]
            cols = np.clip((self.coordinates[:, 2 * k] * w).astype(np.int64), 0, w - 1)
            rows = np.clip((self.coordinates[:, 2 * k + 1] * h).astype(np.int64), 0, h - 1)
            out += self.weights[:, k:k + 1] * image[rows, cols] / 255.0
        used = self.weights[:, :len(self.images)].sum(axis=1, keepdims=True)
        return out / np.maximum(used, 1e-12)
