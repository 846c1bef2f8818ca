"""The bone pass sampling a SurfaceTexture per pixel: coordinates interpolated like a UV map."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render._texture import SurfaceTexture


@pytest.fixture(scope="module")
def sphere():
    s = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    return s.vertices, s.faces, np.zeros(len(s.faces), np.int64)


def _halves(left, right, size=(64, 64)):
    image = np.zeros((*size, 3), np.uint8)
    image[:, : size[1] // 2] = left
    image[:, size[1] // 2:] = right
    return image


def _planar(vertices):
    """Front-view texture coordinates: x, y in [-1, 1] to [0, 1], y down."""
    uv = np.column_stack([(vertices[:, 0] + 1) / 2, (1 - vertices[:, 1]) / 2])
    return np.hstack([uv, uv]).astype(np.float32)


def test_a_boundary_between_vertices_stays_sharp(renderer, sphere):
    v, f, bones = sphere
    # A coarse mesh (faces ~25 px across) and an image split down the middle.
    texture = SurfaceTexture((_halves((200, 20, 20), (20, 20, 200)),), _planar(v),
                             np.tile([1.0, 0.0], (len(v), 1)))
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 200, 200)
    buf = renderer.render(v, f, bones, cam, texture=texture)
    assert buf.colour is not None and np.all(buf.colour[buf.mask, 3] == 255)
    row = buf.colour[100, :, :3].astype(int)
    inside = np.flatnonzero(buf.mask[100])
    red = (row[:, 0] > 150) & (row[:, 2] < 60)
    blue = (row[:, 2] > 150) & (row[:, 0] < 60)
    assert red[inside[:80]].all() and blue[inside[-80:]].all()
    # Between the two fills at most the pixels of one texel (64 texels: ~3 px).
    assert np.count_nonzero(~(red | blue)[inside]) <= 4
    # Exactly the pixels the plain bone pass covers.
    np.testing.assert_array_equal(buf.mask, renderer.render(v, f, bones, cam).mask)


def test_two_images_blend_by_their_weights(renderer, sphere):
    v, f, bones = sphere
    red, blue = np.full((8, 8, 3), (255, 0, 0), np.uint8), np.full((8, 8, 3), (0, 0, 255),
                                                                   np.uint8)
    weights = np.tile([3.0, 1.0], (len(v), 1))
    texture = SurfaceTexture((red, blue), _planar(v), weights)
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 100, 100)
    colour = renderer.render(v, f, bones, cam, texture=texture).colour
    np.testing.assert_allclose(colour[50, 50, :3], [191, 0, 64], atol=2)
    np.testing.assert_allclose(texture.colours_at_vertices()[0], [0.75, 0, 0.25], atol=1e-6)
    # A second texture replaces the first (uploaded anew).
    other = SurfaceTexture((blue,), _planar(v), np.ones((len(v), 2)))
    colour = renderer.render(v, f, bones, cam, texture=other).colour
    np.testing.assert_array_equal(colour[50, 50], [0, 0, 255, 255])
    # And the painted and plain passes still work after it.
    painted = renderer.render(v, f, bones, cam, vertex_colours=np.tile(
        np.float32([0, 1, 0, 1]), (len(v), 1))).colour
    np.testing.assert_array_equal(painted[50, 50], [0, 255, 0, 255])
    assert renderer.render(v, f, bones, cam).colour is None


def test_bad_textures_are_input_errors(renderer, sphere):
    v, f, bones = sphere
    image = np.zeros((4, 4, 3), np.uint8)
    with pytest.raises(InputError):
        SurfaceTexture((), np.zeros((3, 4)), np.ones((3, 2)))
    with pytest.raises(InputError):
        SurfaceTexture((image,), np.zeros((3, 4)), np.zeros((3, 2)))
    with pytest.raises(InputError):
        SurfaceTexture((image.astype(float),), np.zeros((3, 4)), np.ones((3, 2)))
    texture = SurfaceTexture((image,), np.zeros((3, 4)), np.ones((3, 2)))
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 32, 32)
    with pytest.raises(InputError):
        renderer.render(v, f, bones, cam, texture=texture)  # 3 vertices, not V
