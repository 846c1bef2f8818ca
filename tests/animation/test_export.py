"""Export: what the report says was written, and only verified outputs."""

import os

import pytest

from sheetanim.animation._export import ExportOptions, export_animation
from sheetanim.errors import InputError
from sheetanim.io.folder_lock import folder_lock
from sheetanim.io.frame_writers import read_manifest
from tests.animation_fixtures import walk_job


def test_the_report_lists_the_frames_of_each_format_then_the_outputs(example, tmp_path):
    job = walk_job(example, frames=(2, 5))
    options = ExportOptions(formats=("png", "svg", "gif"), layers=True)
    report = export_animation(job, tmp_path, options, renderer=example[2])
    frames = [f"frame_{f:06d}" for f in (2, 3, 4)]
    assert report.files == (*(f"frames/{f}.png" for f in frames),
                            *(f"svg/{f}.svg" for f in frames), "animation.gif")
    assert all((tmp_path / name).is_file() for name in report.files)
    # Per-layer PNGs are written too, but are not among the formats' files.
    assert (tmp_path / "lines" / f"{frames[0]}.png").is_file()
    again = export_animation(job, tmp_path, ExportOptions(), renderer=example[2])
    assert again.files == tuple(f"frames/{f}.png" for f in frames)


def test_the_manifest_lists_only_the_outputs_written_and_verified(example, tmp_path):
    # A folder where the GIF goes: the MP4 is written and verified, the GIF fails.
    (tmp_path / "animation.gif").mkdir()
    job = walk_job(example, frames=(0, 3))
    with pytest.raises(IsADirectoryError):
        export_animation(job, tmp_path, ExportOptions(formats=("png", "mp4", "gif")),
                         renderer=example[2])
    manifest = read_manifest(tmp_path)
    assert manifest["done"] == {0, 1, 2} and manifest["outputs"] == ["animation.mp4"]
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("fps", [1e300, float("nan"), 0.0, 500])
def test_a_video_frame_rate_outside_1_to_240_is_refused_at_entry(fps):
    with pytest.raises(InputError, match="--fps"):
        ExportOptions(formats=("mp4",), fps=fps)


def test_a_second_export_into_a_held_folder_names_the_holder(example, tmp_path):
    job = walk_job(example, frames=(0, 2))
    with folder_lock(tmp_path), pytest.raises(InputError, match=f"process {os.getpid()}"):
        export_animation(job, tmp_path, ExportOptions(), renderer=example[2])
    assert not (tmp_path / "frames").exists()  # refused before rendering anything
    assert export_animation(job, tmp_path, ExportOptions(), renderer=example[2]).rendered == 2


def test_the_report_lists_the_openraster_frames(example, tmp_path):
    from sheetanim.animation import ExportOptions, export_animation
    from tests.animation_fixtures import walk_job

    job = walk_job(example, frames=(0, 2), size=48)
    report = export_animation(job, tmp_path, ExportOptions(("png", "ora", "xdts")),
                              renderer=example[2])
    assert report.files == ("frames/frame_000000.png", "frames/frame_000001.png",
                            "ora/frame_000000.ora", "ora/frame_000001.ora", "animation.xdts")
    assert all((tmp_path / f).is_file() for f in report.files)
