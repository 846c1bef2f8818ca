"""Stroke, CapturedStroke and StrokeStyle: validation and derived values."""

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.strokes._stroke import CapturedStroke, Stroke, StrokeStyle


def test_stroke_holds_frozen_arrays_and_length():
    stroke = Stroke.from_points([[0, 0], [3, 4], [3, 10]], width=3.0)
    assert stroke.length == pytest.approx(11.0)
    assert stroke.pressure.tolist() == [1.0, 1.0, 1.0]
    with pytest.raises(ValueError):
        stroke.points[0, 0] = 5.0


@pytest.mark.parametrize("points, pressure, width, colour", [
    ([[0, 0]], [1.0], 2.0, (0, 0, 0, 1)),                    # one point
    ([[0, 0], [np.nan, 1]], [1.0, 1.0], 2.0, (0, 0, 0, 1)),  # NaN
    ([[0, 0], [1, 1]], [1.0, 1.5], 2.0, (0, 0, 0, 1)),       # pressure > 1
    ([[0, 0], [1, 1]], [1.0], 2.0, (0, 0, 0, 1)),            # pressure count
    ([[0, 0], [1, 1]], [1.0, 1.0], 0.0, (0, 0, 0, 1)),       # width
    ([[0, 0], [1, 1]], [1.0, 1.0], 2.0, (0, 0, 2, 1)),       # colour
])
def test_stroke_refuses_bad_input(points, pressure, width, colour):
    with pytest.raises(InputError):
        Stroke(np.array(points, dtype=float), np.array(pressure), width, colour)


def test_transformed_moves_rigidly():
    stroke = Stroke.from_points([[1, 0], [2, 0]])
    turned = stroke.transformed(np.array([[0, -1], [1, 0]]), np.array([10, 0]))
    np.testing.assert_allclose(turned.points, [[10, 1], [10, 2]])
    assert turned.length == pytest.approx(stroke.length)


def test_captured_stroke_checks_indices():
    stroke = Stroke.from_points([[0, 0], [1, 0], [2, 0]])
    CapturedStroke(stroke, 5, 3, np.array([0, 1, 2]))
    with pytest.raises(InputError):
        CapturedStroke(stroke, 5, 3, np.array([0, 1, 3]))
    with pytest.raises(InputError):
        CapturedStroke(stroke, 5, 3, np.array([0, 1]))


def test_style_segment_wraps_round_the_contour():
    contour = np.column_stack([np.arange(10.0), np.zeros(10)])
    stroke = Stroke.from_points([[8, 0], [9, 0], [0, 0], [1, 0]])
    captured = CapturedStroke(stroke, 8, 4, np.arange(4))
    style = StrokeStyle(contour, 1.0, (captured,))
    np.testing.assert_allclose(style.segment(captured)[:, 0], [8, 9, 0, 1])
    with pytest.raises(InputError):
        StrokeStyle(contour[:2], 1.0, ())


def test_with_samples_keeps_width_and_colour_and_freezes():
    stroke = Stroke(np.array([[0.0, 0.0], [4.0, 0.0], [8.0, 1.0]]), np.array([0.2, 0.5, 1.0]),
                    3.0, (0.1, 0.2, 0.3, 0.9))
    points = np.array([[1.0, 1.0], [5.0, 2.0]])
    other = stroke.with_samples(points, stroke.pressure[1:])
    assert other.width == 3.0 and np.array_equal(other.colour, stroke.colour)
    assert np.array_equal(other.points, points) and other.pressure.tolist() == [0.5, 1.0]
    assert other.length == pytest.approx(np.hypot(4, 1)) and stroke.length > other.length
    assert not other.points.flags.writeable and not other.pressure.flags.writeable
