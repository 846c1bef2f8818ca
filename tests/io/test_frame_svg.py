import re

import numpy as np
import pytest
from defusedxml import ElementTree

from sheetanim.io._svg_numbers import format_numbers
from sheetanim.io.frame_svg import format_frame_svg, write_frame_svg
from sheetanim.render import RegionPalette, region_outlines
from sheetanim.strokes import Stroke
from tests.render.test_region_outlines import three_colours


def _regions(layer):
    return region_outlines(layer, RegionPalette.from_images([layer[..., :3]]))


def test_frame_svg_has_curved_colour_paths_under_stroke_paths():
    layer = three_colours()
    strokes = [Stroke.from_points([[5, 5], [70, 50]], 2.0)]
    text = format_frame_svg(strokes, (120, 90), _regions(layer))
    root = ElementTree.fromstring(text.encode())
    assert [g.get("id") for g in root] == ["colour", "strokes"]
    paths = list(root[0])
    assert [p.get("id") for p in paths] == ["underlay", "region1", "region2", "region3"]
    assert [p.get("fill") for p in paths[1:]] == ["#283cc8", "#c82828", "#e6be3c"]
    assert paths[0].get("fill") == paths[1].get("fill")  # the largest region's colour
    for path in paths:
        assert path.get("fill-rule") == "evenodd"
        assert re.fullmatch(r"(M [-\d. ]+ C[-\d. ]+ Z ?)+", path.get("d"))
    assert len(root[1]) == 1
    assert '<g id="colour">' not in format_frame_svg(strokes, (120, 90))


def test_neighbours_are_written_with_the_same_numbers():
    text = format_frame_svg([], (120, 90), _regions(three_colours()))
    root = ElementTree.fromstring(text.encode())
    points = {}
    for path in root[0]:
        numbers = [float(v) for v in re.findall(r"-?[\d.]+", path.get("d"))]
        points[path.get("id")] = {tuple(p) for p in np.reshape(numbers, (-1, 2)).tolist()}
    # Red and blue meet along a shared chain: its points and handles are in both paths.
    assert len(points["region1"] & points["region2"]) >= 4


def test_the_rasterised_svg_looks_like_the_layer():
    try:
        import cairosvg
    except (ImportError, OSError):  # not installed, or no cairo library on the system
        pytest.skip("cairosvg cannot rasterise here")
    import imageio.v3 as iio

    layer = three_colours(noise=2)
    text = format_frame_svg([], (120, 90), _regions(layer))
    image = iio.imread(cairosvg.svg2png(bytestring=text.encode(), background_color="white"))
    import cv2

    inside = layer[..., 3] >= 128
    interior = cv2.erode(inside.astype(np.uint8), np.ones((3, 3))).astype(bool)
    assert not (image[..., :3] >= 250).all(axis=2)[interior].any()  # no seam
    close = np.abs(image[..., :3].astype(int) - layer[..., :3]).max(axis=2) <= 12
    assert close[interior].mean() > 0.97


def test_frame_svg_is_written_whole(tmp_path):
    path = tmp_path / "frame.svg"
    write_frame_svg(path, [], (120, 90), _regions(three_colours()))
    assert ElementTree.fromstring(path.read_bytes()).get("width") == "120"
    assert [p.name for p in tmp_path.iterdir()] == ["frame.svg"]


def test_numbers_are_written_as_python_would():
    values = np.array([0.0, -0.0, -0.0004, 1.5, -2.0, 10.0, 100.25, 1234567.125, 0.1])
    assert format_numbers(values) == "0 0 0 1.5 -2 10 100.25 1234567.125 0.1"
    assert format_numbers(np.array([[1.25, 3.0]]), 1) == "1.2 3"
    assert format_numbers(np.zeros(0)) == ""
