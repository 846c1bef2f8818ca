"""Line art vectorised into strokes: synthetic drawings and the real AnimatedDrawings sheets."""

import cv2
import imageio.v3 as iio
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sheetanim.errors import InputError
from sheetanim.sheet._tracing import ink_mask
from sheetanim.strokes._line_art import line_art_strokes
from sheetanim.strokes._raster import render_strokes
from sheetanim.strokes._sampling import resample_stroke


def skeleton_of(ink):
    return cv2.ximgproc.thinning(ink.astype(np.uint8) * 255,
                                 thinningType=cv2.ximgproc.THINNING_GUOHALL) > 0


def skeleton_coverage(strokes, ink, tolerance=2.0):
    """Share of ink skeleton pixels within ``tolerance`` of a stroke, and under the strokes."""
    skel = skeleton_of(ink)
    rows, cols = np.nonzero(skel)
    dense = np.vstack([resample_stroke(s, 0.5).points for s in strokes])
    d, _ = cKDTree(dense).query(np.column_stack([cols, rows]))
    layer = render_strokes(strokes, (ink.shape[1], ink.shape[0]))
    # "Under" = at least 40% covered: pressure-floor tips are drawn 0.5 px wide, which covers
    # a pixel on their axis exactly half, so a 50% cut would split them by rounding alone.
    return float(np.mean(d <= tolerance)), float(np.mean(layer[..., 3][skel] > 100))


def on_ink(strokes, ink):
    pts = np.rint(np.vstack([s.points for s in strokes])).astype(int)
    pts = np.clip(pts, 0, [ink.shape[1] - 1, ink.shape[0] - 1])
    return float(ink[pts[:, 1], pts[:, 0]].mean())


def drawing(shapes):
    canvas = np.zeros((200, 300), np.uint8)
    for draw in shapes:
        draw(canvas)
    return canvas > 0


def test_a_circle_is_one_closed_stroke():
    ink = drawing([lambda c: cv2.circle(c, (150, 100), 60, 255, 5)])
    strokes = line_art_strokes(ink)
    assert len(strokes) == 1
    (stroke,) = strokes
    assert np.linalg.norm(stroke.points[0] - stroke.points[-1]) < 3.0
    radius = np.linalg.norm(stroke.points - [150, 100], axis=1)
    assert np.all(np.abs(radius - 60) < 1.5)
    assert stroke.length == pytest.approx(2 * np.pi * 60, rel=0.03)
    # Full-pressure width: the line's thicker stretches (cv2 draws it 4 to 7 px wide).
    assert 4.5 <= stroke.width <= 7.5


def test_a_t_junction_keeps_the_bar_whole():
    ink = drawing([lambda c: cv2.line(c, (40, 50), (260, 50), 255, 5),
                   lambda c: cv2.line(c, (150, 50), (150, 180), 255, 5)])
    strokes = line_art_strokes(ink)
    assert len(strokes) == 2
    bar, stem = strokes
    assert bar.length == pytest.approx(220, abs=8)
    assert np.ptp(bar.points[:, 1]) < 2.0
    assert stem.length == pytest.approx(130, abs=8)
    cover, under = skeleton_coverage(strokes, ink)
    assert cover >= 0.95 and under >= 0.98
    assert on_ink(strokes, ink) == 1.0


def test_a_sharp_corner_splits_the_stroke():
    ink = drawing([lambda c: cv2.polylines(c, [np.array([[40, 40], [200, 40], [200, 170]])],
                                           False, 255, 4)])
    strokes = line_art_strokes(ink)
    assert len(strokes) == 2
    assert sorted(round(s.length / 10) for s in strokes) == [13, 16]


def test_pressure_follows_line_width():
    ink = np.zeros((100, 300), bool)
    for x in range(20, 280):
        half = 1 + int(6 * (x - 20) / 260)
        ink[50 - half:50 + half + 1, x] = True
    (stroke,) = line_art_strokes(ink)
    ends = stroke.pressure[[3, -4]] if stroke.points[0, 0] < stroke.points[-1, 0] else \
        stroke.pressure[[-4, 3]]
    assert ends[0] < 0.5 * ends[1]


def test_nothing_drawn_and_bad_input():
    assert line_art_strokes(np.zeros((20, 20), bool)) == ()
    with pytest.raises(InputError):
        line_art_strokes(np.zeros((5,), bool))
    with pytest.raises(InputError):
        line_art_strokes(np.ones((5, 5), bool), image=np.zeros((4, 4, 3), np.uint8))


@pytest.mark.parametrize("name", ["char1", "char2", "char3", "char4"])
def test_real_drawings_are_covered(shared_data, name):
    image = iio.imread(shared_data / "drawings" / "animateddrawings" / name / "texture.png")
    ink = ink_mask(image)
    strokes = line_art_strokes(ink, image=image)
    cover, under = skeleton_coverage(strokes, ink)
    # Measured: within 2 px 0.90 / 0.96 / 0.87 / 0.84, under the drawn strokes 0.98 / 0.96 /
    # 0.91 / 0.90 (char1..4); what is missed is pruned spurs and hair scribbles.
    assert under >= 0.90
    assert cover >= 0.80
    assert on_ink(strokes, ink) >= 0.98
    assert all(s.colour[3] == 1.0 for s in strokes)
