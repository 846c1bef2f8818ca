import cv2
import numpy as np
import pytest

from sheetanim.render._region_outlines import colour_regions


def two_colours():
    """A red square with a hole beside a blue one (40 x 30 px each)."""
    layer = np.zeros((60, 80, 4), np.uint8)
    for x, rgb in ((10, (200, 40, 40)), (40, (40, 60, 200))):
        layer[10:50, x:x + 30] = (*rgb, 255)
    layer[25:35, 20:30] = 0
    return layer


def test_colour_regions_trace_each_colour_with_holes():
    regions = colour_regions(two_colours())
    assert len(regions) == 2
    (red, red_polys), (_blue, blue_polys) = sorted(regions, key=lambda r: -r[0][0])
    assert np.allclose(red[:3], (200 / 255, 40 / 255, 40 / 255), atol=0.01)
    assert len(red_polys) == 2 and len(blue_polys) == 1  # outline + hole
    area = cv2.contourArea(blue_polys[0].astype(np.float32))
    assert area == pytest.approx(29 * 39, rel=0.05)
    assert colour_regions(np.zeros((5, 5, 4), np.uint8)) == []
