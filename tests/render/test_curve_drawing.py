"""Preview drawing of boundary curves and render buffers."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.render._bone_curves import OCCLUDING, SILHOUETTE, BoneCurve, FrameCurves
from sheetanim.render._curve_drawing import (
    bone_colours,
    bone_id_image,
    depth_image,
    draw_bone_curves,
    faint_mask,
)
from sheetanim.render._renderer import FrameBuffers


def _frame():
    square = np.array([[10.5, 10.5], [30.5, 10.5], [30.5, 30.5], [10.5, 30.5]])
    line = np.array([[5.5, 40.5], [45.5, 40.5], [45.5, 46.5]])
    return FrameCurves((BoneCurve(2, SILHOUETTE, square, True),
                        BoneCurve(0, OCCLUDING, line, False)), 50, 48)


def test_bone_colours_are_distinct():
    c = bone_colours(24)
    assert c.shape == (24, 3) and c.dtype == np.uint8
    assert len({tuple(x) for x in c}) == 24


def test_curves_are_drawn_in_their_bone_colour_where_they_run():
    colours = np.array([[255, 0, 0], [0, 255, 0], [0, 0, 255]], dtype=np.uint8)
    image = draw_bone_curves(_frame(), colours=colours, thickness=1)
    assert image.shape == (48, 50, 3)
    # Anti-aliased lines through pixel centres: close to the bone colour there.
    near = lambda pixel, colour: np.abs(pixel.astype(int) - colour).max() < 40  # noqa: E731
    assert near(image[10, 20], [0, 0, 255])  # top of the square
    assert near(image[20, 30], [0, 0, 255])  # its closing right side
    assert near(image[40, 25], [255, 0, 0])  # the open line
    np.testing.assert_array_equal(image[20, 20], [255, 255, 255])  # inside: untouched
    # Open curves are not closed: no diagonal back from (45.5, 46.5) to (5.5, 40.5).
    assert (image[42:45, 20:30] == 255).all()


def test_drawing_scales_to_another_size_and_over_a_background():
    big = draw_bone_curves(_frame(), size=(100, 96), thickness=2,
                           background=np.zeros((96, 100, 3), np.uint8))
    assert big.shape == (96, 100, 3) and big[81, 50].any() and not big[50, 50].any()
    with pytest.raises(InputError, match="background"):
        draw_bone_curves(_frame(), background=np.zeros((5, 5, 3), np.uint8))
    with pytest.raises(InputError, match="colours"):
        draw_bone_curves(_frame(), colours=np.zeros((2, 3), np.uint8))


def test_buffer_pictures():
    depth = np.full((4, 4), np.inf, np.float32)
    depth[1, 1], depth[2, 2] = 1.0, 2.0
    ids = np.full((4, 4), -1, np.int16)
    ids[1, 1], ids[2, 2] = 0, 3
    buf = FrameBuffers(depth, ids)
    d = depth_image(buf)
    assert d[1, 1, 0] > d[2, 2, 0] > 0 and d[0, 0, 0] == 0
    b = bone_id_image(buf)
    np.testing.assert_array_equal(b[2, 2], bone_colours(4)[3])
    assert (b[0, 0] == 255).all()
    assert faint_mask(buf)[1, 1, 0] < 255 and (faint_mask(buf)[0, 0] == 255).all()
