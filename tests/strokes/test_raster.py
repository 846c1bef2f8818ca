"""Raster strokes: coverage, anti-aliasing, pressure width, scale, compositing."""

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.strokes._raster import render_strokes, stroke_outline
from sheetanim.strokes._stroke import Stroke


def horizontal(width=4.0, colour=(0.2, 0.4, 0.6, 1.0), y=20.5, pressure=None):
    points = np.column_stack([np.linspace(10, 90, 41), np.full(41, y)])
    pressure = np.ones(41) if pressure is None else pressure
    return Stroke(points, pressure, width, colour)


def test_a_line_covers_its_width_with_soft_edges():
    layer = render_strokes([horizontal()], (100, 40))
    assert layer.shape == (40, 100, 4) and layer.dtype == np.uint8
    column = layer[:, 50, 3].astype(int)
    # Rows 19..21 lie inside 18.5..22.5; rows 18 and 22 are half covered.
    assert column[19:22].tolist() == [255, 255, 255]
    assert abs(column[18] - 128) <= 20 and abs(column[22] - 128) <= 20
    assert column[:17].max() == 0 and column[24:].max() == 0
    assert column.sum() / 255 == pytest.approx(4.0, abs=0.1)
    np.testing.assert_array_equal(layer[20, 50, :3], [51, 102, 153])
    assert layer[20, 5, 3] == 0  # beyond the round cap
    assert layer[20, 8, 3] == 255  # inside the round cap


def test_scale_multiplies_the_resolution():
    layer = render_strokes([horizontal()], (100, 40), scale=2.5)
    assert layer.shape == (100, 250, 4)
    assert layer[:, 125, 3].sum() / 255 == pytest.approx(10.0, abs=0.2)


def test_pressure_sets_the_width():
    stroke = horizontal(width=8.0, pressure=np.linspace(0.25, 1.0, 41))
    layer = render_strokes([stroke], (100, 40))
    thin, thick = (layer[:, x, 3].sum() / 255 for x in (15, 85))
    assert thin == pytest.approx(8 * (0.25 + 0.75 * 5 / 80), abs=0.3)
    assert thick == pytest.approx(8 * (0.25 + 0.75 * 75 / 80), abs=0.3)


def test_diagonal_edges_are_anti_aliased():
    stroke = Stroke.from_points([[5, 5], [95, 60]], width=3.0)
    alpha = render_strokes([stroke], (100, 64))[..., 3]
    partial = np.count_nonzero((alpha > 0) & (alpha < 255))
    assert partial > 150
    # Along the line the coverage is the width whatever the angle.
    assert alpha[:, 50].sum() / 255 == pytest.approx(3.0 * np.hypot(90, 55) / 90, abs=0.15)


def test_strokes_composite_in_order():
    under = horizontal(colour=(1, 0, 0, 1))
    over = horizontal(colour=(0, 0, 1, 0.5))
    layer = render_strokes([under, over], (100, 40))
    np.testing.assert_array_equal(layer[20, 50], [128, 0, 128, 255])
    alone = render_strokes([over], (100, 40))
    np.testing.assert_array_equal(alone[20, 50], [0, 0, 255, 128])


def test_outline_encloses_the_stroke():
    outline = stroke_outline(horizontal())
    assert outline[:, 1].min() == pytest.approx(18.5) and outline[:, 1].max() == 22.5
    assert outline[:, 0].min() == pytest.approx(8.0, abs=0.1)


def test_bad_input():
    with pytest.raises(InputError):
        render_strokes([], (0, 10))
    with pytest.raises(InputError):
        render_strokes([], (10, 10), scale=-1)
    with pytest.raises(InputError):
        render_strokes(["stroke"], (10, 10))
    assert render_strokes([], (10, 10)).max() == 0
