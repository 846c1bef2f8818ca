import json

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.stick_figure_file import (
    StickFigureFile,
    parse_stick_json,
    parse_stick_svg,
    read_stick_figures,
    stick_figures_record,
    write_stick_figures,
)
from sheetanim.motion import STICK_JOINTS, stick_parent_names
from tests.stick_figures import drawn, walk_points


def _record(frames=2):
    figures = [drawn(walk_points(f), frame=i) for i, f in enumerate(range(0, 8 * frames, 8))]
    return {"pixels_per_metre": 200, "bone_lengths": {"left_knee": 0.41},
            "frames": [{"joints": {n: list(p) for n, p in zip(f.names, f.points, strict=True)},
                        "thickness": {"left_wrist": 2}} for f in figures]}


def test_json_reads_frames_lengths_scale_and_thickness(tmp_path):
    path = tmp_path / "stick.json"
    path.write_text(json.dumps(_record()))
    stick = read_stick_figures(path)
    assert stick.pixels_per_metre == 200.0 and stick.bone_lengths == {"left_knee": 0.41}
    assert [f.frame for f in stick.frames] == [0, 1]
    first = stick.frames[0]
    assert first.names == STICK_JOINTS
    assert first.thickness[first.index("left_wrist")] == 2
    again = tmp_path / "again.json"
    write_stick_figures(again, stick)
    back = read_stick_figures(again)
    np.testing.assert_allclose(back.frames[1].points, stick.frames[1].points)
    assert stick_figures_record(back) == stick_figures_record(stick)


@pytest.mark.parametrize(("edit", "message"), [
    (lambda r: r["frames"][1]["joints"].pop("right_ankle"),
     "frame 1: joint right_ankle is missing"),
    (lambda r: r["frames"][0]["joints"].__setitem__("head", [1, None]), "frame 0: joint head"),
    (lambda r: r.__setitem__("colour", 1), "unknown key 'colour'"),
    (lambda r: r["frames"][0].__setitem__("thickness", {"head": 1.5}), "stroke count"),
    (lambda r: r.__setitem__("pixels_per_metre", -3), "pixels_per_metre: expected a positive"),
    (lambda r: r.__setitem__("frames", []), "non-empty"),
])
def test_bad_json_is_one_line_naming_file_frame_and_joint(tmp_path, edit, message):
    record = _record()
    edit(record)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(record))
    with pytest.raises(InputError, match=message) as caught:
        read_stick_figures(path)
    assert str(path) in str(caught.value) and "\n" not in str(caught.value)


def test_nan_is_refused():
    with pytest.raises(InputError, match="NaN is not a number"):
        parse_stick_json('{"frames": [{"joints": {"pelvis": [NaN, 1]}}]}')


def _svg(figure, group=True, extra=""):
    parents = stick_parent_names(figure.names)
    lines = []
    for name, parent in zip(figure.names, parents, strict=True):
        if parent is None:
            continue
        (x1, y1), (x2, y2) = figure.points[figure.index(parent)], figure.points[figure.index(name)]
        strokes = ' data-strokes="3"' if name == "left_wrist" else ""
        lines.append(f'<polyline id="{name}" points="{x1},{y1} {x2},{y2}"{strokes}/>')
    body = "".join(lines)
    body = f"<g>{body}</g><g>{body}</g>" if group else body
    return (f'<svg xmlns="http://www.w3.org/2000/svg" data-pixels-per-metre="180"{extra}>'
            f"{body}</svg>").encode()


def test_svg_polylines_are_bones_named_by_their_end_joint(tmp_path):
    figure = drawn(walk_points())
    stick = parse_stick_svg(_svg(figure))
    assert isinstance(stick, StickFigureFile) and len(stick.frames) == 2
    assert stick.pixels_per_metre == 180.0
    np.testing.assert_allclose(stick.frames[1].points, figure.points)
    assert stick.frames[0].thickness[figure.index("left_wrist")] == 3
    path = tmp_path / "stick.svg"
    path.write_bytes(_svg(figure, group=False))
    assert len(read_stick_figures(path).frames) == 1


def test_bad_svg_is_refused():
    figure = drawn(walk_points())
    with pytest.raises(InputError, match="transform"):
        parse_stick_svg(_svg(figure, extra=' transform="scale(2)"'))
    with pytest.raises(InputError, match="names no bone"):
        parse_stick_svg(b'<svg xmlns="http://www.w3.org/2000/svg"><line x1="0"/></svg>')
    with pytest.raises(InputError, match="unsafe XML"):
        parse_stick_svg(b'<?xml version="1.0"?><!DOCTYPE s [<!ENTITY e "x">]>'
                        b'<svg xmlns="http://www.w3.org/2000/svg">&e;</svg>')
    missing = _svg(figure).replace(b'<polyline id="left_ankle"', b'<polyline id="tail"', 1)
    with pytest.raises(InputError, match="frame 0: bone 'tail'"):
        parse_stick_svg(missing)
