import json

import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.sprite_atlas import frame_durations_ms, sprite_pages, write_sprite_sheets


def _frames(count, size=(40, 30)):
    return [np.full((size[1], size[0], 4), (n, 10, 20, 255), np.uint8) for n in range(count)]


def test_durations_add_up_to_the_clip():
    d = frame_durations_ms(48, 24.0)
    assert set(d) == {41, 42} and sum(d) == 2000
    assert frame_durations_ms(3, 24.0, hold=2) == [83, 84, 83]


def test_cells_keep_their_size_and_the_sheet_grows():
    pages = sprite_pages(300, (512, 512), max_side=8192)
    # 16 columns of 512 px fit in 8192: 256 frames on the first page, 44 on a second.
    assert [len(p) for p in pages] == [256, 44]
    assert pages[0][17] == (17, 512, 512) and pages[1][0] == (256, 0, 0)
    assert sprite_pages(5, (20, 10), max_side=50) == [[(0, 0, 0), (1, 20, 0), (2, 0, 10),
                                                       (3, 20, 10), (4, 0, 20)]]


def test_atlas_in_the_texturepacker_aseprite_layout(tmp_path):
    frames = _frames(7)
    names = [f"frame_{n:06d}.png" for n in range(7)]
    written = write_sprite_sheets(tmp_path, iter(frames), names, frame_durations_ms(7, 24.0),
                                  version="test")
    assert written == ["sprite_sheet.png", "sprite_sheet.json"]
    sheet = iio.imread(tmp_path / "sprite_sheet.png")
    atlas = json.loads((tmp_path / "sprite_sheet.json").read_text())
    assert list(atlas["frames"]) == names
    meta = atlas["meta"]
    assert meta["image"] == "sprite_sheet.png" and meta["format"] == "RGBA8888"
    assert (meta["size"]["w"], meta["size"]["h"]) == (sheet.shape[1], sheet.shape[0])
    assert meta["frameTags"] == [{"name": "animation", "from": 0, "to": 6,
                                  "direction": "forward"}]
    for n, name in enumerate(names):
        entry = atlas["frames"][name]
        r = entry["frame"]
        assert (r["w"], r["h"]) == (40, 30)  # the frames' own size
        assert entry["sourceSize"] == {"w": 40, "h": 30} and entry["rotated"] is False
        assert entry["duration"] in (41, 42)
        assert np.array_equal(sheet[r["y"]:r["y"] + r["h"], r["x"]:r["x"] + r["w"]], frames[n])


def test_more_frames_than_a_page_go_to_further_pages(tmp_path):
    names = [f"f{n}.png" for n in range(9)]
    written = write_sprite_sheets(tmp_path, _frames(9), names, [40] * 9, max_side=80)
    # 2 columns x 2 rows of 40x30 within 80 px: pages of 4, 4 and 1.
    assert written == ["sprite_sheet.png", "sprite_sheet.json", "sprite_sheet_1.png",
                       "sprite_sheet_1.json", "sprite_sheet_2.png", "sprite_sheet_2.json"]
    last = json.loads((tmp_path / "sprite_sheet_2.json").read_text())
    assert list(last["frames"]) == ["f8.png"]
    assert last["meta"]["related_multi_packs"] == ["sprite_sheet.json", "sprite_sheet_1.json"]


def test_frames_of_another_size_are_refused(tmp_path):
    frames = _frames(2) + _frames(1, size=(20, 20))
    with pytest.raises(InputError, match="40x30"):
        write_sprite_sheets(tmp_path, frames, ["a", "b", "c"], [40] * 3)
