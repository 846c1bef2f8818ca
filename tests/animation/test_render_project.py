import subprocess
import sys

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


def test_redraws_on_frames_move_with_the_resampling(example):
    from sheetanim.animation import (
        bind_frame_redraw,
        iter_animation_frames,
        job_from_project,
        retimed_drawings,
    )
    from sheetanim.appearance import FrameDrawings
    from sheetanim.motion import default_motion
    from sheetanim.render import CameraPath
    from sheetanim.strokes import Stroke

    project, image, renderer = example
    walk = default_motion("walk", project.registered_mesh.skeleton)  # 30 fps
    job = job_from_project(project, walk, size=(96, 96), frames=(0, 8), lines=False,
                           camera=CameraPath.fixed(0.0), sheet_image=image, renderer=renderer)
    geometry = next(iter_animation_frames(job, range(6, 7), renderer=renderer)).geometry
    curve = max(geometry.curves, key=lambda c: len(c.points))
    stroke = Stroke.from_points(curve.points[:8] + (3.0, 0.0), 3.0, (1.0, 0.0, 0.0, 1.0))
    redraw = bind_frame_redraw([stroke], 6, geometry.vertices, project.registered_mesh,
                               geometry.camera, renderer, geometry.curves)
    drawn = project.with_layers(frame_drawings=FrameDrawings((redraw,)))
    assert retimed_drawings(drawn, 60 / 30).layers.frame_drawings.redraws[0].frame == 12
    assert retimed_drawings(drawn, 24 / 30).layers.frame_drawings.redraws[0].frame == 5
    assert retimed_drawings(drawn, 1.0) is drawn


def test_importing_the_render_api_loads_no_solver_or_viewer():
    # A render's start: these cost 0.2-0.6 s each to import and a render of a file uses none.
    code = ("import sys, sheetanim.animation\n"
            "print(sorted({'scipy.optimize', 'scipy.interpolate', 'scipy.stats', 'pyrender',"
            " 'hypothesis'} & set(sys.modules)))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert run.stdout.strip() == "[]", run.stderr
