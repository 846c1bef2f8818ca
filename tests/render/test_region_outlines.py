import cv2
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.render._region_outlines import RegionPalette, region_outlines

RED, BLUE, GOLD = (200, 40, 40), (40, 60, 200), (230, 190, 60)


def three_colours(noise=0):
    """A red square with a hole, a blue one beside it and a gold disc over both."""
    layer = np.zeros((90, 120, 4), np.uint8)
    layer[10:80, 10:60] = (*RED, 255)
    layer[10:80, 60:110] = (*BLUE, 255)
    layer[30:45, 20:35] = 0
    cv2.circle(layer, (60, 62), 14, (*GOLD, 255), -1)
    if noise:
        jitter = np.random.default_rng(3).integers(-noise, noise + 1, layer.shape[:2] + (3,))
        layer[..., :3] = np.clip(layer[..., :3] + jitter, 0, 255)
    return layer


def raster(regions, shape, scale=4):
    """Own antialiased rasterisation of the regions (sampled curves, even-odd, painted in
    order): filled at ``scale`` times the size, then averaged down.

    OpenCV puts pixel centres at integers, the regions' pixel corners are at integers.
    """
    big = (shape[0] * scale, shape[1] * scale)
    image = np.full((*big, 3), 255, np.uint8)
    for r in range(len(regions)):
        mask = np.zeros(big, np.uint8)
        for polygon in regions.polygons(r):  # even-odd: xor each loop in
            loop = np.zeros(big, np.uint8)
            points = np.rint((polygon * scale - 0.5) * 16).astype(np.int32)
            cv2.fillPoly(loop, [points], 1, lineType=cv2.LINE_8, shift=4)
            mask ^= loop
        image[mask.astype(bool)] = regions.colours[r]
    return cv2.resize(image, shape[::-1], interpolation=cv2.INTER_AREA)


def test_the_palette_is_the_drawn_colours():
    image = three_colours(noise=3)[..., :3]
    image[0, 0] = (0, 255, 0)  # one stray pixel is no fill
    palette = RegionPalette.from_images([image])
    colours = {tuple(int(v) for v in c) for c in palette.colours}
    assert len(colours) == 4  # paper, red, blue, gold
    for rgb in (RED, BLUE, GOLD):
        assert min(np.abs(np.array(c) - rgb).max() for c in colours) <= 8
    labels, origin = palette.labels(three_colours(noise=3))
    assert origin == (10, 10) and labels.shape == (70, 100)
    assert (labels[25:30, 5:10] == labels[5, 5]).all()  # noise joins its colour
    with pytest.raises(InputError):
        palette.labels(np.zeros((4, 4, 3), np.uint8))


def test_neighbouring_regions_share_every_chain():
    layer = three_colours()
    regions = region_outlines(layer, RegionPalette.from_images([layer[..., :3]]))
    assert len(regions) == 4  # underlay, red, blue, gold
    uses = {}
    for r in range(len(regions)):
        for loop in regions.region_loops(r):
            for ref in loop.tolist():
                uses.setdefault(ref if ref >= 0 else ~ref, []).append((r, ref >= 0))
    # Each chain bounds two regions (the underlay counting for the background), walked
    # forwards by one and backwards by the other: the same points on both sides.
    assert all(len(u) == 2 and u[0][0] != u[1][0] and u[0][1] != u[1][1]
               for u in uses.values())
    assert len(uses) == len(regions.offsets) - 1


def test_rasterised_regions_match_the_layer_without_seams():
    layer = three_colours(noise=2)
    regions = region_outlines(layer, RegionPalette.from_images([layer[..., :3]]))
    image = raster(regions, layer.shape[:2])
    inside = layer[..., 3] >= 128
    # No seam inside the figure (its edge pixels are cut by the smoothed outline).
    interior = cv2.erode(inside.astype(np.uint8), np.ones((3, 3))).astype(bool)
    assert not (image == 255).all(axis=2)[interior].any()
    clean = three_colours()
    for rgb in (RED, BLUE, GOLD):
        truth = (clean[..., :3] == rgb).all(axis=2)
        drawn = (np.abs(image.astype(int) - rgb).max(axis=2) <= 8)
        iou = (truth & drawn).sum() / (truth | drawn).sum()
        assert iou > 0.95, (rgb, iou)
    assert not (image != 255).all(axis=2)[~cv2.dilate(inside.astype(np.uint8),
                                                      np.ones((3, 3))).astype(bool)].any()


def test_curves_round_off_the_pixel_staircase():
    layer = three_colours()
    regions = region_outlines(layer, RegionPalette.from_images([layer[..., :3]]))
    # The disc's border is a handful of Béziers, not one point per pixel step.
    assert len(regions.points) < 120
    assert region_outlines(np.zeros((5, 5, 4), np.uint8),
                           RegionPalette.from_images([layer[..., :3]])) is None


def test_specks_join_the_region_round_them():
    layer = np.zeros((60, 60, 4), np.uint8)
    layer[5:55, 5:55] = (*RED, 255)
    for y, x in ((12, 12), (30, 40), (44, 20)):
        layer[y:y + 4, x:x + 4] = (*BLUE, 255)  # 16 px: past the median, under the piece size
    layer[20:28, 20:28] = (*GOLD, 255)  # 64 px stays
    palette = RegionPalette.from_images([three_colours()[..., :3]])
    labels, _ = palette.labels(layer)
    assert len(np.unique(labels)) == 2  # red and gold
    regions = region_outlines(layer, palette)
    assert len(regions) == 3 and regions.colours[2].tolist() == list(GOLD)
