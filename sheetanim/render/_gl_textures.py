"""OpenGL uploads of a :class:`~sheetanim.render._texture.SurfaceTexture` for the bone pass.

Plain functions over the renderer's GL module and names, so :mod:`._renderer` keeps to the
passes themselves. GL is only reached through the ``gl`` argument (no import here).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sheetanim.render._texture import SurfaceTexture


def upload_texture(gl: Any, buffers: tuple[int, int], old_images: list[int],
                   texture: SurfaceTexture) -> list[int]:
    """Upload a texture's per-vertex coordinates and weights, and its images.

    Parameters
    ----------
    gl : module
        The renderer's ``OpenGL.GL``.
    buffers : (int, int)
        Vertex buffers of the coordinates ((V, 4) float32) and weights ((V, 2) float32).
    old_images : list of int
        Texture names of the previous texture's images, deleted here.
    texture : SurfaceTexture

    Returns
    -------
    list of int
        The new images' texture names, one per view image.
    """
    weights = np.array(texture.weights, np.float32)
    weights[:, len(texture.images):] = 0.0  # one image: the second is never mixed in
    for buffer, data in zip(buffers, (texture.coordinates, weights), strict=True):
        data = np.ascontiguousarray(data, dtype=np.float32)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, buffer)
        gl.glBufferData(gl.GL_ARRAY_BUFFER, max(data.nbytes, 16), data, gl.GL_STATIC_DRAW)
    if old_images:
        gl.glDeleteTextures(old_images)
    names = [int(t) for t in np.atleast_1d(gl.glGenTextures(len(texture.images)))]
    gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 1)
    for name, image in zip(names, texture.images, strict=True):
        gl.glBindTexture(gl.GL_TEXTURE_2D, name)
        h, w = image.shape[:2]
        gl.glTexImage2D(gl.GL_TEXTURE_2D, 0, gl.GL_RGB8, w, h, 0, gl.GL_RGB,
                        gl.GL_UNSIGNED_BYTE, np.ascontiguousarray(image))
        # The nearest texel: a fill boundary stays as sharp as drawn, and software GL
        # samples it faster than a bilinear lookup.
        for key, value in ((gl.GL_TEXTURE_MIN_FILTER, gl.GL_NEAREST),
                           (gl.GL_TEXTURE_MAG_FILTER, gl.GL_NEAREST),
                           (gl.GL_TEXTURE_WRAP_S, gl.GL_CLAMP_TO_EDGE),
                           (gl.GL_TEXTURE_WRAP_T, gl.GL_CLAMP_TO_EDGE)):
            gl.glTexParameteri(gl.GL_TEXTURE_2D, key, value)
    return names


def bind_texture_units(gl: Any, program: int, images: list[int]) -> None:
    """Images on texture units 1 and 2 (unit 0 holds the face bones) for ``program``."""
    images = images + images[:1]
    for unit, (uniform, name) in enumerate(zip(("image0", "image1"), images[:2],
                                               strict=True), start=1):
        gl.glActiveTexture(gl.GL_TEXTURE0 + unit)
        gl.glBindTexture(gl.GL_TEXTURE_2D, name)
        gl.glUniform1i(gl.glGetUniformLocation(program, uniform), unit)
    gl.glActiveTexture(gl.GL_TEXTURE0)
