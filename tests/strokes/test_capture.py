"""Capture attributes (SheetAnim 5.2): segments C_i, indices n_ij, overlaps O_i, O_avg."""

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.strokes._capture import (
    arc_relation,
    capture_strokes,
    covering_arc,
    stroke_overlap,
)
from sheetanim.strokes._stroke import Stroke

RADIUS = 100.0
CENTRE = np.array([200.0, 200.0])


def circle(count=720, radius=RADIUS):
    t = np.linspace(0, 2 * np.pi, count, endpoint=False)
    return CENTRE + radius * np.column_stack([np.cos(t), np.sin(t)])


def arc_stroke(a0, a1, radius=RADIUS + 2.0, count=40):
    t = np.linspace(a0, a1, count)
    return Stroke.from_points(CENTRE + radius * np.column_stack([np.cos(t), np.sin(t)]))


def test_covering_arc_takes_the_short_way_round():
    assert covering_arc(np.array([3, 5, 9]), 100) == (3, 7)
    assert covering_arc(np.array([98, 99, 0, 2]), 100) == (98, 5)
    assert covering_arc(np.array([98, 2]), 100, closed=False) == (2, 97)
    assert arc_relation((0, 10), (8, 10), 100) == (2, -2)
    assert arc_relation((0, 10), (13, 5), 100) == (0, 3)
    assert arc_relation((95, 10), (7, 5), 100) == (0, 2)


def test_segment_and_indices_follow_the_stroke():
    style = capture_strokes([arc_stroke(0.5, 1.3)], circle(), spacing=2.0)
    (cap,) = style.strokes
    samples = len(style.contour)
    assert samples == pytest.approx(2 * np.pi * RADIUS / 2.0, abs=1)
    # The arc 0.5..1.3 rad is 80 px of contour: 40 steps of 2 px, 41 samples.
    assert cap.segment_length == pytest.approx(41, abs=1)
    angle0 = np.arctan2(*(style.contour[cap.segment_start] - CENTRE)[::-1])
    assert angle0 == pytest.approx(0.5, abs=0.03)
    assert cap.sample_indices[0] == 0 and cap.sample_indices[-1] == cap.segment_length - 1
    assert np.all(np.diff(cap.sample_indices) >= 0)
    # Each stroke sample sits 2 px outside its contour sample.
    seg = style.segment(cap)
    gap = np.linalg.norm(cap.stroke.points - seg[cap.sample_indices], axis=1)
    assert np.all(gap < 3.0)
    assert cap.stroke.length == pytest.approx(0.8 * (RADIUS + 2), rel=0.01)


def test_segment_wraps_past_the_contour_start():
    style = capture_strokes([arc_stroke(-0.3, 0.3)], circle(), spacing=2.0)
    (cap,) = style.strokes
    assert cap.segment_length == pytest.approx(31, abs=1)
    assert cap.segment_start > len(style.contour) // 2
    assert cap.sample_indices.max() == cap.segment_length - 1


def test_overlap_and_running_average():
    strokes = [arc_stroke(0.2, 1.0), arc_stroke(0.9, 1.6), arc_stroke(1.4, 2.2),
               arc_stroke(3.0, 3.5),  # far from the previous: no overlap counted
               arc_stroke(3.52, 4.0)]  # abuts the previous: counted with overlap 0
    style = capture_strokes(strokes, circle(), spacing=2.0, overlap_range_px=8.0)
    overlaps = [c.overlap for c in style.strokes]
    assert overlaps[0] == 0
    assert overlaps[1] == pytest.approx(0.1 * RADIUS / 2.0, abs=1.5)
    assert overlaps[2] == pytest.approx(0.2 * RADIUS / 2.0, abs=1.5)
    assert overlaps[3] == 0 and overlaps[4] == 0
    assert style.average_overlap == pytest.approx(
        (overlaps[1] + overlaps[2] + overlaps[4]) / 3)


def test_far_strokes_are_details():
    detail = Stroke.from_points([[190, 190], [210, 210]])
    style = capture_strokes([arc_stroke(0, 1), detail, arc_stroke(0.9, 2)], circle(),
                            max_distance_px=8.0)
    assert len(style.strokes) == 2 and style.details == (detail,)
    # The detail does not break the chain of neighbours: stroke 2 follows stroke 1.
    assert style.strokes[1].overlap >= 2


def test_strokes_that_only_meet_end_to_end_do_not_overlap():
    # Both snap their shared end to one contour sample: abutting, not overlapping.
    style = capture_strokes([arc_stroke(0, 1), arc_stroke(1, 2)], circle())
    assert style.strokes[1].overlap == 0 and style.average_overlap == 0.0
    assert stroke_overlap((0, 10), (9, 10), 100) == (0, 0)
    assert stroke_overlap((0, 10), (8, 10), 100) == (2, -2)


def test_strays_on_a_thin_part_stay_on_the_drawn_side():
    # A finger 6 px thick: a stroke along its middle, a few samples nearer the far side.
    finger = np.array([[0, 0], [200, 0], [200, 6], [0, 6]], dtype=float)
    y = np.full(80, 2.6)
    y[[20, 40, 41]] = 3.6
    stroke = Stroke.from_points(np.column_stack([np.linspace(20, 180, 80), y]))
    (cap,) = capture_strokes([stroke], finger, spacing=2.0).strokes
    assert cap.segment_length * 2.0 == pytest.approx(160, abs=6)


def test_single_sample_segment_is_widened():
    style = capture_strokes([Stroke.from_points([[302.0, 200.0], [302.0, 200.4]])], circle())
    assert style.strokes[0].segment_length == 2


def test_bad_input():
    with pytest.raises(InputError):
        capture_strokes([np.zeros((3, 2))], circle())
    with pytest.raises(InputError):
        capture_strokes([], circle(), spacing=0)
    with pytest.raises(InputError):
        capture_strokes([], circle()[:2])
