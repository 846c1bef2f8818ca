"""Render-pass buffers and the renderer's input checks, bounds and winding test (no GL)."""

import numpy as np
import pytest
import trimesh

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render._buffers import (
    FrameBuffers,
    check_colours,
    check_mesh,
    outward_winding,
    screen_box,
)


def test_frame_buffers_validate_shapes_and_freeze():
    with pytest.raises(InputError):
        FrameBuffers(np.zeros((4, 4)), np.zeros((4, 5)))
    with pytest.raises(InputError, match="colour"):
        FrameBuffers(np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((4, 4, 3), np.uint8))
    buffers = FrameBuffers(np.full((4, 4), np.inf), np.full((4, 4), -1))
    assert buffers.colour is None and not buffers.mask.any() and not buffers.depth.flags.writeable


def test_winding_of_closed_open_and_flipped_meshes():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    v, f = sphere.vertices, sphere.faces
    assert outward_winding(f, v) == 1
    assert outward_winding(f[:, ::-1], v) == -1
    assert outward_winding(f[1:], v) == 0  # a hole
    mixed = f.copy()
    mixed[0] = mixed[0, ::-1]  # one face wound the other way
    assert outward_winding(mixed, v) == 0
    assert outward_winding(np.zeros((0, 3), int), v) == 0


def test_screen_box_bounds_the_projection():
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 100, 80)
    points = np.array([[-0.2, -0.1, 0.0], [0.3, 0.4, 0.0]])
    x0, y0, x1, y1 = screen_box(points, cam)
    px = cam.project(points)
    assert x0 <= px[:, 0].min() and px[:, 0].max() <= x1
    assert y0 <= px[:, 1].min() and px[:, 1].max() <= y1
    assert screen_box(np.zeros((0, 3)), cam) == (0, 0, 0, 0)


def test_input_checks():
    v = np.zeros((3, 3))
    with pytest.raises(InputError, match="indices"):
        check_mesh(v, np.array([[0, 1, 3]]), np.zeros(1, int))
    with pytest.raises(InputError, match="bone"):
        check_mesh(v, np.array([[0, 1, 2]]), np.zeros(2, int))
    assert check_colours(np.full((3, 4), 2.0), 3).max() == 1.0
    with pytest.raises(InputError, match="RGBA"):
        check_colours(np.zeros((3, 3)), 3)
