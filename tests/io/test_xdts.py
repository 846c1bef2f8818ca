import itertools

import pytest

from sheetanim.errors import InputError
from sheetanim.io.xdts import IDENTIFIER, exposure_sheet, read_xdts, write_xdts


def _validate(document):
    """The structure OpenToonz's reader (xdtsio.cpp) and the published schema expect."""
    assert set(document) == {"header", "timeTables", "version"} and document["version"] == 5
    assert set(document["header"]) == {"cut", "scene"}
    for table in document["timeTables"]:
        assert {"duration", "name", "timeTableHeaders"} <= set(table)
        assert table["duration"] >= 1
        (header,) = table["timeTableHeaders"]
        (field,) = table["fields"]
        assert header["fieldId"] == field["fieldId"] == 0  # the cell field
        for track in field["tracks"]:
            assert 0 <= track["trackNo"] < len(header["names"])
            frames = [f["frame"] for f in track["frames"]]
            assert frames == sorted(frames) and frames[0] >= 0
            for entry in track["frames"]:
                (data,) = entry["data"]
                assert data["id"] == 0 and len(data["values"]) == 1
                assert isinstance(data["values"][0], str)
            assert track["frames"][-1]["data"][0]["values"] == ["SYMBOL_NULL_CELL"]
            assert track["frames"][-1]["frame"] == table["duration"]


def _exposed(track, duration):
    """Each frame's cell, the way OpenToonz expands a track (a cell holds to the next)."""
    cells, entries = [], track["frames"]
    for entry, after in itertools.pairwise(entries):
        cells += [entry["data"][0]["values"][0]] * (after["frame"] - entry["frame"])
    return cells[:duration]


def test_on_twos_each_drawing_is_exposed_two_frames(tmp_path):
    document = exposure_sheet([("frames", [10, 11, 12])], hold=2)
    _validate(document)
    table = document["timeTables"][0]
    assert table["duration"] == 6 and table["timeTableHeaders"][0]["names"] == ["frames"]
    track = table["fields"][0]["tracks"][0]
    assert _exposed(track, 6) == ["10", "10", "11", "11", "12", "12"]
    path = tmp_path / "a.xdts"
    write_xdts(path, document)
    assert path.read_text().splitlines()[0] == IDENTIFIER
    assert read_xdts(path) == document


def test_layers_are_columns_bottom_first():
    document = exposure_sheet([("colour", [0, 1]), ("lines", [0, 1])])
    _validate(document)
    tracks = document["timeTables"][0]["fields"][0]["tracks"]
    assert [t["trackNo"] for t in tracks] == [0, 1]
    assert document["timeTables"][0]["timeTableHeaders"][0]["names"] == ["colour", "lines"]


def test_bad_sheets_are_refused(tmp_path):
    for tracks, hold in (([], 1), ([("a", [1]), ("b", [1, 2])], 1), ([("a", [1])], 0)):
        with pytest.raises(InputError):
            exposure_sheet(tracks, hold)
    (tmp_path / "x.xdts").write_text('{"version": 5}')
    with pytest.raises(InputError, match="exchangeDigitalTimeSheet"):
        read_xdts(tmp_path / "x.xdts")
