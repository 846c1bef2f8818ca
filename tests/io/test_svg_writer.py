"""SVG writer: valid documents, round trip through the reader, outline mode."""

import xml.dom.minidom

import cv2
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.strokes_svg import parse_strokes_svg, read_strokes_svg
from sheetanim.io.svg_writer import format_strokes_svg, write_strokes_svg
from sheetanim.strokes._stroke import Stroke


def strokes():
    t = np.linspace(0, np.pi, 30)
    arc = np.column_stack([100 + 40 * np.cos(t), 80 + 40 * np.sin(t)])
    return [Stroke(arc, 0.3 + 0.7 * np.sin(t), 4.0, (0.8, 0.1, 0.2, 0.9)),
            Stroke.from_points([[10.5, 10.25], [60.0, 12.0]], width=2.0)]


def test_round_trip_through_the_reader(tmp_path):
    path = tmp_path / "frame.svg"
    original = strokes()
    write_strokes_svg(path, original, (200, 150))
    back = read_strokes_svg(path)
    assert not back.warnings and len(back.strokes) == 2
    for a, b in zip(original, back.strokes, strict=True):
        np.testing.assert_allclose(a.points, b.points, atol=1e-3)
        np.testing.assert_allclose(a.pressure, b.pressure, atol=1e-3)
        assert b.width == pytest.approx(a.width, abs=1e-3)
        np.testing.assert_allclose(a.colour, b.colour, atol=3e-3)
    assert back.view_box.tolist() == [0, 0, 200, 150]


def test_a_second_parser_reads_it():
    text = format_strokes_svg(strokes(), (200, 150), background="white")
    assert text.startswith('<?xml version="1.0" encoding="UTF-8"')
    doc = xml.dom.minidom.parseString(text.encode())
    root = doc.documentElement
    assert root.tagName == "svg" and root.getAttribute("xmlns") == "http://www.w3.org/2000/svg"
    assert (root.getAttribute("width"), root.getAttribute("height")) == ("200", "150")
    assert root.getAttribute("viewBox") == "0 0 200 150"
    paths = doc.getElementsByTagName("path")
    assert len(paths) == 2
    assert paths[0].getAttribute("stroke") == "#cc1a33"
    # Mean drawn width: 4 * mean pressure.
    mean = 4.0 * np.mean(0.3 + 0.7 * np.sin(np.linspace(0, np.pi, 30)))
    assert float(paths[0].getAttribute("stroke-width")) == pytest.approx(mean, abs=1e-3)
    assert paths[0].getAttribute("stroke-linecap") == "round"


def test_outline_mode_is_a_filled_shape_around_the_stroke():
    text = format_strokes_svg(strokes(), (200, 150), mode="outline")
    doc = xml.dom.minidom.parseString(text.encode())
    path = doc.getElementsByTagName("path")[0]
    assert path.getAttribute("stroke") == "none" and path.getAttribute("fill") == "#cc1a33"
    values = path.getAttribute("d").replace("M", "").replace("L", "").replace("Z", "").split()
    outline = np.array(values, dtype=np.float32).reshape(-1, 2)
    for point in strokes()[0].points[1:-1]:
        inside = cv2.pointPolygonTest(outline, (float(point[0]), float(point[1])), True)
        assert inside > 0.5
    # Filled shapes are not strokes to the reader.
    with pytest.raises(InputError, match="no stroke"):
        parse_strokes_svg(text.encode())


def test_bad_arguments():
    with pytest.raises(InputError):
        format_strokes_svg(strokes(), (200, 150), mode="fancy")
    with pytest.raises(InputError):
        format_strokes_svg(strokes(), (0, 150))
    with pytest.raises(InputError):
        format_strokes_svg([np.zeros((2, 2))], (10, 10))
