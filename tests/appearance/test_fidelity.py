"""Round-trip fidelity measures on synthetic drawings."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sheetanim.appearance._fidelity import (
    colour_agreement,
    near_share,
    round_trip_fidelity,
    silhouette_iou,
)
from sheetanim.errors import InputError


def _figure(fill=(200, 40, 40), outline=True, centre=(100, 110), size=(200, 220)):
    """A filled ellipse with a 3 px black outline on white; its RGBA frame and mask."""
    w, h = size
    rgb = np.full((h, w, 3), 255, np.uint8)
    mask = np.zeros((h, w), np.uint8)
    cv2.ellipse(mask, centre, (60, 90), 0, 0, 360, 1, -1)
    rgb[mask > 0] = fill
    if outline:
        cv2.ellipse(rgb, centre, (60, 90), 0, 0, 360, (0, 0, 0), 3)
        cv2.line(rgb, (centre[0] - 30, centre[1]), (centre[0] + 30, centre[1]), (0, 0, 0), 3)
    rgba = np.dstack([rgb, np.where(mask > 0, 255, 0).astype(np.uint8)])
    rgba[..., :3] = np.where(mask[..., None] > 0, rgb, 0)
    return rgb, mask > 0, rgba


def test_a_frame_equal_to_the_drawing_scores_one():
    rgb, mask, rgba = _figure()
    f = round_trip_fidelity(rgb, mask, rgba)
    assert f.iou == 1.0 and f.colour_share > 0.99
    assert f.line_recall > 0.99 and f.line_precision > 0.99


def test_lines_moved_and_missing_lose_recall_and_precision():
    rgb, mask, _ = _figure()
    _, _, moved = _figure(centre=(100, 140))  # the figure 30 px lower
    f = round_trip_fidelity(rgb, mask, moved)
    assert f.iou < 0.8 and f.line_recall < 0.6 and f.line_precision < 0.6
    _, _, bare = _figure(outline=False)
    f = round_trip_fidelity(rgb, mask, bare)
    assert f.iou == 1.0 and f.line_recall == 0.0 and f.line_precision == 1.0


def test_interior_recall_counts_the_lines_inside_the_outline_only():
    rgb, mask, rgba = _figure()
    assert round_trip_fidelity(rgb, mask, rgba).interior_recall > 0.99
    # The frame without the stripe across the middle: all its outline, none of its inside.
    _, _, plain = _figure()
    plain[105:116, 60:141, :3] = (200, 40, 40)
    f = round_trip_fidelity(rgb, mask, plain)
    assert f.interior_recall < 0.1 and f.line_recall > 0.7
    assert f.interior_precision == 1.0


def test_colour_share_counts_fill_pixels_within_delta_e():
    rgb, mask, rgba = _figure()
    _, _, near = _figure(fill=(204, 44, 40))
    _, _, blue = _figure(fill=(40, 40, 200))
    assert round_trip_fidelity(rgb, mask, near).colour_share > 0.99
    assert round_trip_fidelity(rgb, mask, blue).colour_share < 0.01
    # The colour layer, when given, is what is compared (lines do not count as fill).
    assert round_trip_fidelity(rgb, mask, rgba, colour=blue).colour_share < 0.01
    assert colour_agreement(rgb, rgb).max() == 0.0


def test_helpers_and_bad_input():
    a = np.zeros((10, 10), bool)
    a[2:5, 2:5] = True
    b = np.roll(a, 1, axis=1)
    assert silhouette_iou(a, b) == pytest.approx(6 / 12)
    assert near_share(a, b, 1.0) == 1.0 and near_share(a, np.zeros_like(a), 1.0) == 0.0
    assert near_share(np.zeros_like(a), b, 1.0) == 1.0
    rgb, mask, rgba = _figure()
    with pytest.raises(InputError):
        round_trip_fidelity(rgb, mask, rgba[:-1])
    with pytest.raises(InputError):
        silhouette_iou(a, b[:-1])


def test_palette_share_finds_blurred_boundaries():
    from sheetanim.appearance._fidelity import palette_share

    rgb = np.full((100, 100, 3), 255, np.uint8)
    rgb[10:90, 10:50] = (200, 30, 30)
    rgb[10:90, 50:90] = (30, 30, 200)
    mask = np.zeros((100, 100), bool)
    mask[10:90, 10:90] = True
    sharp = np.dstack([rgb, np.where(mask, 255, 0).astype(np.uint8)])
    assert palette_share(rgb, mask, sharp) == 1.0
    blurred = sharp.copy()
    blurred[..., :3] = cv2.blur(rgb, (31, 1))
    assert palette_share(rgb, mask, blurred) < 0.8


def test_fidelity_picture_shows_drawing_frame_and_where_they_differ():
    from sheetanim.appearance._fidelity import fidelity_picture

    rgb, mask, _ = _figure()
    _, _, moved = _figure(centre=(100, 140), fill=(40, 40, 200))
    picture = fidelity_picture(rgb, mask, moved)
    assert picture.shape == (220, 600, 3)
    np.testing.assert_array_equal(picture[:, :200], rgb)
    diff = picture[:, 400:]
    assert (diff == (230, 40, 40)).all(axis=2).any()  # frame only
    assert (diff == (40, 80, 230)).all(axis=2).any()  # drawing only
    assert (diff == (240, 210, 0)).all(axis=2).any()  # fill colour off
