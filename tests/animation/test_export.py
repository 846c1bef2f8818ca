"""Export: what the report says was written."""

from sheetanim.animation._export import ExportOptions, export_animation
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
