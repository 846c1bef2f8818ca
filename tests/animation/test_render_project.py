import pytest

from sheetanim.animation import render_project
from sheetanim.cli import main
from sheetanim.errors import InputError
from tests.animation_fixtures import EXAMPLES, motion_file


@pytest.fixture(scope="module")
def project_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("python") / "hero.sheetanim"
    assert main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(folder), "--joints",
                 str(EXAMPLES / "hero_joints.json")]) == 0
    assert main(["register", str(folder)]) == 0
    return folder


def test_the_python_call_renders_what_the_command_renders(project_folder, tmp_path):
    bvh = motion_file(tmp_path, fps=60.0)
    report = render_project(project_folder, bvh, tmp_path / "py", size=48, frames="0:3",
                            fps=24, formats="png,xdts", smoothing=False)
    assert report.frames == report.rendered == 3 and "setup" in report.stages
    assert "animation.xdts" in report.outputs
    assert main(["render", str(project_folder), "--motion", str(bvh), "--out",
                 str(tmp_path / "cli"), "--size", "48", "--frames", "0:3", "--fps", "24",
                 "--format", "png,xdts", "--no-smoothing", "--no-progress"]) == 0
    for f in range(3):
        name = f"frames/frame_{f:06d}.png"
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_bad_options_are_input_errors(project_folder, tmp_path):
    bvh = motion_file(tmp_path, fps=30.0)
    for options in ({"size": 4}, {"fps": 1e300}, {"formats": "png,avi"}, {"camera": "up"},
                    {"framing": "tight"}):
        with pytest.raises(InputError):
            render_project(project_folder, bvh, tmp_path / "bad", frames="0:1", **options)
