"""Camera construction, framing and projection (agreement with the renderer is in test_render)."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.camera import Camera, view_direction
from sheetanim.errors import InputError


def test_front_view_puts_character_left_on_image_right_and_up_on_top():
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0.0, 0.0, 200, 100)
    px = cam.project(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                               [0.0, 0.0, 0.3]]))
    np.testing.assert_allclose(px[0], [100, 50])
    np.testing.assert_allclose(px[1], [150, 50])  # xmag = 2 m over 100 px each side
    np.testing.assert_allclose(px[2], [100, 0])
    np.testing.assert_allclose(px[3], [100, 50])  # depth does not move orthographic points
    depth = cam.view_depth(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.3]]))
    np.testing.assert_allclose(depth, [5.0, 4.7])  # camera 5 m in front, +Z toward it


def test_side_view_from_the_characters_left():
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 90.0, 0.0, 100, 100)
    px = cam.project(np.array([[0.0, 0.0, 0.5], [0.4, 0.0, 0.0]]))
    assert px[0, 0] < 50  # the character faces image-left when seen from its left side
    np.testing.assert_allclose(px[1], [50, 50])
    np.testing.assert_allclose(cam.view_depth(np.array([[0.4, 0.0, 0.0]])), [4.6])


def test_elevation_looks_down():
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0.0, 30.0, 100, 100)
    np.testing.assert_allclose(-cam.pose[:3, 2], -view_direction(0.0, 30.0))
    assert cam.pose[1, 3] > 0
    # A point on the ground in front of the character appears below the centre.
    assert cam.project(np.array([[0.0, 0.0, 0.5]]))[0, 1] > 50


@pytest.mark.parametrize("yfov", [None, 45.0])
@pytest.mark.parametrize("view", [(0, 0), (90, 0), (35, 20), (180, -10)])
def test_framing_fits_all_points_with_margin(yfov, view):
    rng = np.random.default_rng(3)
    points = rng.normal(size=(300, 3)) * [0.3, 0.8, 0.2] + [0.5, 1.0, -0.2]
    cam = Camera.framing(points, view[0], view[1], 320, 240, margin=0.1, yfov_deg=yfov)
    px = cam.project(points)
    depth = cam.view_depth(points)
    assert np.all(depth > cam.znear) and np.all(depth < cam.zfar)
    assert np.all(px >= [0.1 * 160 - 1e-6, 0.1 * 120 - 1e-6])
    assert np.all(px <= [320 - 0.1 * 160 + 1e-6, 240 - 0.1 * 120 + 1e-6])
    # Tight: some point reaches the margin.
    reach = np.abs(px - [160, 120]) / [160 * 0.9, 120 * 0.9]
    assert reach.max() > 0.99


def test_perspective_projection_matches_pinhole_model():
    cam = Camera.perspective_view(np.zeros(3), 4.0, 0.0, 0.0, 400, 300, yfov_deg=60.0)
    f = 150 / np.tan(np.radians(30))  # focal length in pixels
    p = np.array([[0.5, 0.25, 1.0]])  # 3 m from the camera
    np.testing.assert_allclose(cam.project(p), [[200 + f * 0.5 / 3, 150 - f * 0.25 / 3]])
    np.testing.assert_allclose(cam.view_depth(p), [3.0])


def test_with_size_keeps_the_view():
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 10, 5, 100, 100)
    big = cam.with_size(400, 400)
    p = np.array([[0.2, 0.3, 0.1]])
    np.testing.assert_allclose(big.project(p), 4 * cam.project(p))


def test_cropped_moves_pixels_by_the_box_corner():
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 30, 10, 300, 200)
    crop = cam.cropped((40, 25, 170, 190))
    assert (crop.width, crop.height) == (130, 165)
    p = np.random.default_rng(0).normal(size=(20, 3)) * 0.4
    np.testing.assert_allclose(crop.project(p), cam.project(p) - [40, 25], atol=1e-9)
    np.testing.assert_allclose(crop.view_depth(p), cam.view_depth(p))
    with pytest.raises(InputError):
        Camera.perspective_view(np.zeros(3), 3.0).cropped((0, 0, 10, 10))


@pytest.mark.parametrize("kwargs, argument", [
    (dict(pose=np.eye(3)), "pose"),
    (dict(pose=np.diag([1.0, 1.0, -1.0, 1.0])), "pose"),
    (dict(width=0), "width"),
    (dict(yfov=1.0), "yfov"),
    (dict(xmag=None, ymag=None), "yfov"),
    (dict(znear=2.0, zfar=1.0), "znear/zfar"),
])
def test_bad_camera_raises_input_error(kwargs, argument):
    args = dict(pose=np.eye(4), width=10, height=10, znear=0.1, zfar=10.0, xmag=1.0, ymag=1.0)
    args.update(kwargs)
    with pytest.raises(InputError) as err:
        Camera(**args)
    assert err.value.argument == argument


def test_bad_points_raise_input_error():
    cam = Camera.orthographic_view(np.zeros(3), 1.0)
    with pytest.raises(InputError, match="points"):
        cam.project(np.zeros((4, 2)))
    with pytest.raises(InputError, match="points"):
        Camera.framing(np.zeros((0, 3)))
