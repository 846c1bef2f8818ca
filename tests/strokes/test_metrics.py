"""Fidelity, coverage, overlaps and style distance on shapes with known strokes."""

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.render._bone_curves import BoneCurve
from sheetanim.strokes._capture import capture_strokes
from sheetanim.strokes._metrics import coverage, fidelity, stroke_overlaps, style_distance
from sheetanim.strokes._stroke import Stroke


def circle_points(radius=100.0, a0=0.0, a1=2 * np.pi, count=400, endpoint=True):
    t = np.linspace(a0, a1, count, endpoint=endpoint)
    return 200 + radius * np.column_stack([np.cos(t), np.sin(t)])


def curve():
    return BoneCurve(bone=0, kind="silhouette", points=circle_points(endpoint=False),
                     closed=True)


def arc(a0, a1, radius=100.0):
    return Stroke.from_points(circle_points(radius, a0, a1, 80))


def test_strokes_on_the_curve_score_one():
    strokes = [arc(0, 2.2), arc(2.0, 4.3), arc(4.1, 2 * np.pi + 0.1)]
    assert fidelity(strokes, [curve()]) == 1.0
    assert coverage(strokes, [curve()]) == 1.0


def test_half_covered_and_off_the_curve():
    assert coverage([arc(0, np.pi)], [curve()]) == pytest.approx(0.5, abs=0.01)
    # 1.5 px off counts, 3 px off does not.
    assert fidelity([arc(0, 1, radius=101.5)], [curve()]) == 1.0
    assert fidelity([arc(0, 1, radius=103.0)], [curve()]) == 0.0
    half = [arc(0, 1), arc(1, 2, radius=110.0)]
    assert fidelity(half, [curve()]) == pytest.approx(100 / 210, abs=0.01)  # by length
    assert fidelity([], [curve()]) == 0.0 and coverage([], [curve()]) == 0.0


def test_overlaps_along_the_curve():
    strokes = [arc(0.0, 1.0), arc(0.8, 2.0), arc(2.05, 3.0), arc(4.0, 5.0)]
    overlaps = stroke_overlaps(strokes, [curve()], spacing=1.0)
    assert np.isnan(overlaps[0]) and np.isnan(overlaps[3])
    assert overlaps[1] == pytest.approx(20.0, abs=2.0)  # 0.2 rad of a 100 px circle
    assert overlaps[2] == 0.0


def test_style_distance_of_a_style_with_itself_is_zero():
    strokes = [arc(0.0, 1.0), arc(0.8, 2.0), arc(1.8, 3.0), arc(2.9, 4.5)]
    style = capture_strokes(strokes, circle_points(endpoint=False), spacing=2.0)
    same = style_distance([c.stroke for c in style.strokes], [curve()], style)
    assert same.median_length_difference == 0 and same.mean_length_difference == 0
    assert same.length_ks_statistic == 0
    assert same.overlap_difference == pytest.approx(0.0, abs=0.05)
    # The metric's overlap is the captured O_avg, in pixels.
    assert same.mean_overlap_captured == pytest.approx(style.average_overlap * 2.0, rel=0.05)


def test_style_distance_sees_other_lengths_and_overlaps():
    strokes = [arc(0.0, 1.0), arc(0.8, 2.0), arc(1.8, 3.0)]
    style = capture_strokes(strokes, circle_points(endpoint=False), spacing=2.0)
    shorter = [arc(a, a + 0.5) for a in np.arange(0, 3, 0.45)]
    dist = style_distance(shorter, [curve()], style)
    assert dist.median_length_difference == pytest.approx(1 - 0.5 / 1.2, abs=0.01)
    assert dist.length_ks_statistic == 1.0
    assert dist.mean_overlap_output == pytest.approx(5.0, abs=2.0)
    assert dist.overlap_difference > 0.5
    with pytest.raises(InputError):
        style_distance([], [curve()], style)
