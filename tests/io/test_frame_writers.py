import imageio.v2 as iio2
import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.frame_writers import (
    frame_path,
    read_manifest,
    remove_stale_temporaries,
    sprite_sheet,
    write_frame_layers,
    write_manifest,
    write_verified_png,
    write_video,
)


def _two_colours():
    layer = np.zeros((60, 80, 4), np.uint8)
    layer[10:50, 10:40] = (200, 40, 40, 255)
    layer[10:50, 40:70] = (40, 60, 200, 255)
    layer[25:35, 20:30] = 0  # a hole in the red part
    return layer


def test_frame_layers_png_and_paths(tmp_path):
    image = _two_colours()
    written = write_frame_layers(tmp_path, 7, image, {"lines": image, "colour": None})
    assert written[-1] == frame_path(tmp_path, "composite", 7)
    assert frame_path(tmp_path, "lines", 7).name == "frame_000007.png"
    assert np.array_equal(iio.imread(written[-1]), image)
    assert not frame_path(tmp_path, "colour", 7).exists()
    with pytest.raises(InputError):
        frame_path(tmp_path, "shadows", 1)


def test_videos_stream_every_frame(tmp_path):
    frames = [np.dstack([np.full((33, 47, 3), 20 * i, np.uint8),
                         np.full((33, 47), 255, np.uint8)]) for i in range(9)]
    assert write_video(tmp_path / "a.mp4", frames, 12) == 9
    reader = iio2.get_reader(tmp_path / "a.mp4")
    assert reader.count_frames() == 9 and reader.get_meta_data()["fps"] == 12
    assert write_video(tmp_path / "a.gif", frames, 10) == 9
    gif = iio.imread(tmp_path / "a.gif", index=None)
    assert gif.shape[:3] == (9, 33, 47)
    assert abs(int(gif[8, 5, 5, 0]) - 160) < 24 and gif[8, 5, 5, 0] > gif[4, 5, 5, 0]
    with pytest.raises(InputError):
        write_video(tmp_path / "a.avi", frames, 10)
    with pytest.raises(InputError):
        write_video(tmp_path / "b.mp4", [], 10)
    assert not (tmp_path / "b.mp4").exists()


@pytest.mark.parametrize("fps", [1e300, 1e-300, float("nan"), float("inf"), 0, 0.5, 241])
def test_video_frame_rates_outside_1_to_240_are_refused(tmp_path, fps):
    with pytest.raises(InputError, match="frame rate"):
        write_video(tmp_path / "a.mp4", [np.zeros((8, 8, 4), np.uint8)], fps)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["a.mp4", "a.gif"])
def test_a_failed_encode_is_an_error_and_leaves_nothing(tmp_path, name):
    # x264 refuses frames over 16384 px wide, ffmpeg's GIF encoder over 65535: each encoder
    # fails after the frames were piped to it (once leaving an empty file behind, renamed into
    # place and counted as written).
    width = 17000 if name.endswith("mp4") else 70000
    (tmp_path / name).write_bytes(b"previous")
    with pytest.raises(InputError, match="video encoder"):
        write_video(tmp_path / name, [np.zeros((2, width, 4), np.uint8)] * 3, 24)
    assert [p.name for p in tmp_path.iterdir()] == [name]
    assert (tmp_path / name).read_bytes() == b"previous"


def test_a_verified_png_reads_back_as_the_image(tmp_path):
    image = np.random.default_rng(1).integers(0, 256, (7, 9, 4), dtype=np.uint8)
    write_verified_png(tmp_path / "sheet.png", image)
    assert np.array_equal(iio.imread(tmp_path / "sheet.png"), image)
    assert [p.name for p in tmp_path.iterdir()] == ["sheet.png"]


def test_sprite_sheet_tiles_in_rows():
    frames = [np.full((10, 20, 4), (i, 0, 0, 255), np.uint8) for i in range(5)]
    sheet = sprite_sheet(iter(frames), 5, columns=2)
    assert sheet.shape == (30, 40, 4)
    assert sheet[15, 25, 0] == 3 and sheet[25, 5, 0] == 4 and sheet[25, 25, 3] == 0
    small = sprite_sheet(frames, 5, columns=5, max_side=50)
    assert small.shape == (30, 40, 4)  # two 20 px columns fit: cells keep their size


def test_manifest_round_trip_and_stale_temporaries(tmp_path):
    write_manifest(tmp_path, "abc", (10, 20), [10, 11, 12, 15], ["animation.mp4"])
    record = read_manifest(tmp_path)
    assert record["done"] == {10, 11, 12, 15} and record["frames"] == [10, 20]
    assert record["outputs"] == ["animation.mp4"]
    (tmp_path / "manifest.json").write_text("{broken")
    assert read_manifest(tmp_path) is None
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames" / ".frame_000001.png.x1.png").write_bytes(b"half")
    (tmp_path / "frames" / "frame_000000.png").write_bytes(b"whole")
    assert remove_stale_temporaries(tmp_path) == 1
    assert [p.name for p in (tmp_path / "frames").iterdir()] == ["frame_000000.png"]


def _gif_delays_ms(path):
    from PIL import Image

    with Image.open(path) as gif:
        delays = []
        for n in range(gif.n_frames):
            gif.seek(n)
            delays.append(gif.info["duration"])
    return delays


def _mp4_rate_and_frames(path):
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    count = sum(1 for _ in reader)
    return meta["fps"], count


def _ramp(count, size=(24, 32)):
    return [np.full((*size, 4), (n * 7 % 256, 80, 160, 255), np.uint8) for n in range(count)]


@pytest.mark.parametrize(("fps", "hold"), [(120.0, 1), (60.0, 1), (24.0, 1), (24.0, 2),
                                           (25.0, 1)])
def test_gif_delays_are_whole_hundredths_of_20_ms_or_more_and_keep_the_duration(
        tmp_path, fps, hold):
    count = 60
    path = tmp_path / "a.gif"
    write_video(path, _ramp(count), fps, hold=hold)
    delays = _gif_delays_ms(path)
    assert min(delays) >= 20 and all(d % 10 == 0 for d in delays), delays[:8]
    assert sum(delays) == pytest.approx(1000 * count * hold / fps, abs=10)


def test_mp4_is_at_the_exact_rate_and_holds_drawings_on_twos(tmp_path):
    path = tmp_path / "a.mp4"
    write_video(path, _ramp(10), 30.0)
    assert _mp4_rate_and_frames(path) == (30.0, 10)
    write_video(path, _ramp(10), 24.0, hold=2)
    assert _mp4_rate_and_frames(path) == (24.0, 20)
