"""Videos encoded while the frames render: the same video as from the frames one by one, no
PNG unless asked, a cancelled video export resumed, the reorder buffer's order and spill."""

import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.animation._export import ExportOptions, export_animation
from sheetanim.animation._stream import VideoStream
from sheetanim.io.frame_writers import VideoWriter, frame_path, read_frames, write_video
from tests.animation_fixtures import walk_job


def _decoded(path):
    return np.stack(list(iio.imiter(path, plugin="FFMPEG")))


@pytest.fixture(scope="module")
def reference(example, tmp_path_factory):
    """PNG frames of the walk and the MP4 encoded from them afterwards, frame by frame."""
    folder = tmp_path_factory.mktemp("reference")
    job = walk_job(example)
    export_animation(job, folder, ExportOptions(("png",)), renderer=example[2])
    paths = [frame_path(folder, "composite", f) for f in range(8)]
    write_video(folder / "after.mp4", read_frames(paths), job.motion.fps)
    return job, folder, _decoded(folder / "after.mp4")


def _hidden(folder):
    return [p.name for p in folder.rglob(".*")]


def test_a_streamed_video_from_two_processes_is_the_video_of_the_frames(example, reference,
                                                                        tmp_path):
    job, folder, after = reference
    report = export_animation(job, tmp_path, ExportOptions(("png", "mp4")), workers=2,
                              renderer=example[2])
    assert report.outputs == ("animation.mp4",) and report.stages["video"] >= 0
    assert np.array_equal(_decoded(tmp_path / "animation.mp4"), after)
    for f in range(8):  # and the PNGs written beside it are the one-process ones
        path = frame_path(tmp_path, "composite", f)
        assert path.read_bytes() == frame_path(folder, "composite", f).read_bytes()
    # The encoded frames are the composites over white (x264's loss only).
    first = iio.imread(frame_path(folder, "composite", 0)).astype(float)
    alpha = first[..., 3:] / 255
    white = first[..., :3] * alpha + 255 * (1 - alpha)
    assert np.abs(after[0].astype(float) - white).mean() < 3.0


def test_a_video_alone_writes_no_frame_files(example, reference, tmp_path):
    job, _, after = reference
    report = export_animation(job, tmp_path, ExportOptions(("mp4",)), workers=2,
                              renderer=example[2])
    assert report.files == ("animation.mp4",) and report.rendered == 8
    assert sorted(p.name for p in tmp_path.iterdir()) == ["animation.mp4", "manifest.json"]
    assert np.array_equal(_decoded(tmp_path / "animation.mp4"), after)


@pytest.mark.parametrize("formats", [("mp4",), ("png", "mp4")])
def test_a_cancelled_video_export_resumes_with_what_the_video_still_needs(example, reference,
                                                                          tmp_path, formats):
    job, _, after = reference

    def stop_after_four(done, total):
        if done == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        export_animation(job, tmp_path, ExportOptions(formats), renderer=example[2],
                         progress=stop_after_four)
    assert not (tmp_path / "animation.mp4").exists() and not _hidden(tmp_path)
    seen = []
    report = export_animation(job, tmp_path, ExportOptions(formats), renderer=example[2],
                              progress=lambda done, total: seen.append(done))
    # Without PNGs every frame renders again; with them only the chunks not complete (the
    # others are read back from the PNGs).
    assert report.rendered == (8 if formats == ("mp4",) else 8 - 4)
    assert seen[-1] == 8 and seen == sorted(seen)
    assert np.array_equal(_decoded(tmp_path / "animation.mp4"), after)
    before = (tmp_path / "animation.mp4").stat().st_mtime_ns
    again = export_animation(job, tmp_path, ExportOptions(formats), renderer=example[2])
    assert again.rendered == 0 and again.outputs == ("animation.mp4",)
    assert (tmp_path / "animation.mp4").stat().st_mtime_ns == before  # finished: kept


def test_the_reorder_buffer_sends_frames_in_order_and_spills_past_its_budget(tmp_path):
    shades = [np.full((16, 16, 3), 20 * k, np.uint8) for k in range(8)]
    writer = VideoWriter(tmp_path / "a.mp4", 24.0)
    stream = VideoStream([writer], range(8), range(1, 8), lambda f: shades[0], tmp_path,
                         buffer_bytes=2 * shades[0].nbytes)
    for k in (5, 3, 7, 2, 6):
        stream.put(k, shades[k])
    assert len([p for p in tmp_path.glob(".frame_spill_*")]) == 3  # two held in memory
    stream.put(4, shades[4])
    stream.put(1, shades[1])  # frame 0 was read back at once (not rendered)
    outputs = []
    stream.finish(outputs)
    assert outputs == ["a.mp4"] and not list(tmp_path.glob(".frame_spill_*"))
    means = _decoded(tmp_path / "a.mp4").mean(axis=(1, 2, 3))
    assert np.allclose(means, [20 * k for k in range(8)], atol=2.0)


def test_an_aborted_stream_leaves_nothing(tmp_path):
    writer = VideoWriter(tmp_path / "a.gif", 24.0)
    stream = VideoStream([writer], range(4), range(4), lambda f: None, tmp_path,
                         buffer_bytes=0)
    stream.put(2, np.zeros((8, 8, 3), np.uint8))
    stream.put(0, np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(Exception, match="misses frame 1"):
        stream.finish([])
    stream.abort()
    assert list(tmp_path.iterdir()) == []
