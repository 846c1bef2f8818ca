"""Stroke list JSON: round trip, defaults, and clear errors on bad files."""

import json

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.strokes_json import read_strokes_json, write_strokes_json
from sheetanim.strokes._stroke import Stroke


def test_round_trip(tmp_path):
    strokes = [Stroke(np.array([[0.5, 1.25], [10.0, 20.0], [30.125, 5.0]]),
                      np.array([0.2, 1.0, 0.5]), 3.5, (0.2, 0.4, 0.6, 0.8)),
               Stroke.from_points([[1, 1], [2, 2]])]
    path = tmp_path / "strokes.json"
    write_strokes_json(path, strokes)
    back = read_strokes_json(path)
    assert len(back) == 2
    for a, b in zip(strokes, back, strict=True):
        np.testing.assert_allclose(a.points, b.points, atol=1e-3)
        np.testing.assert_allclose(a.pressure, b.pressure, atol=1e-4)
        np.testing.assert_allclose(a.colour, b.colour, atol=1e-4)
        assert a.width == pytest.approx(b.width)


def test_defaults_and_wrapped_list(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"strokes": [{"points": [[0, 0], [5, 5]]}]}))
    (stroke,) = read_strokes_json(path)
    assert stroke.pressure.tolist() == [1.0, 1.0] and stroke.width == 2.0


@pytest.mark.parametrize("text, needle", [
    ("", "not valid JSON"),
    ("{", "not valid JSON"),
    ('{"a": 1}', "list of stroke objects"),
    ('[{"pressure": [1]}]', "stroke 0"),
    ('[{"points": [[0, 0]]}]', "stroke 0"),
    ('[{"points": [[0, 0], [1, 1]]}, {"points": [[0, 0], [NaN, 1]]}]', "NaN"),
    ('[{"points": [[0, 0], [1e999, 1]]}]', "finite"),
    ('[{"points": [[0, 0], [1e308, 1]]}]', "within 1e"),
    ('[{"points": [[0, 0], [' + "9" * 400 + ', 1]]}]', "expected numbers"),
    ('[{"points": [[0, 0], [1, 1]], "width": 1e300}]', "width within"),
    ('[{"points": [[0, 0], [1, 1]], "pressure": [0, 2]}]', "pressure"),
    ('[{"points": [[0, 0], [1, 1]], "colour": "red"}]', "stroke 0"),
    ('[{"points": "abc"}]', "stroke 0"),
    ('[{"points": [[0, 0], [1, 1]]}, {"points": [[0, 0]]}]', "stroke 1"),
])
def test_bad_files_are_refused(tmp_path, text, needle):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(InputError, match=needle) as info:
        read_strokes_json(path)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError):
        read_strokes_json(tmp_path / "none.json")
