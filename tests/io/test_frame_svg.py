import numpy as np
from defusedxml import ElementTree

from sheetanim.io.frame_svg import format_frame_svg, write_frame_svg
from sheetanim.strokes import Stroke

SQUARE = np.array([[10, 10], [40, 10], [40, 50], [10, 50]], np.float64)


def _regions():
    red = (np.array([200, 40, 40, 255]) / 255.0, [SQUARE])
    blue = (np.array([40, 60, 200, 255]) / 255.0, [SQUARE + (30, 0)])
    return [red, blue]


def test_frame_svg_has_colour_paths_under_stroke_paths():
    strokes = [Stroke.from_points([[5, 5], [70, 50]], 2.0)]
    text = format_frame_svg(strokes, (80, 60), _regions())
    root = ElementTree.fromstring(text.encode())
    groups = [g.get("id") for g in root]
    assert groups == ["colour", "strokes"]
    fills = [p.get("fill") for p in root[0]]
    assert fills == ["#c82828", "#283cc8"]  # (200, 40, 40) and (40, 60, 200), in order
    assert root[0][0].get("fill-rule") == "evenodd"
    assert len(root[1]) == 1
    assert '<g id="colour">' not in format_frame_svg(strokes, (80, 60))


def test_frame_svg_is_written_whole(tmp_path):
    path = tmp_path / "frame.svg"
    write_frame_svg(path, [], (80, 60), _regions())
    assert ElementTree.fromstring(path.read_bytes()).get("width") == "80"
    assert [p.name for p in tmp_path.iterdir()] == ["frame.svg"]
