import io
import json

import pytest

from sheetanim.cli import main
from tests.animation_fixtures import motion_file


@pytest.fixture(scope="module")
def project_folder(example, tmp_path_factory):
    from sheetanim.io.project_file import save_project

    project, _, _ = example
    return save_project(project, tmp_path_factory.mktemp("cli_batch") / "hero.sheetanim")


def _shots_file(folder, text):
    path = folder / "SHOTS.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_batch_writes_what_render_writes_and_json_last(project_folder, tmp_path, capsys):
    bvh = motion_file(tmp_path, "walk", fps=60.0)
    path = _shots_file(tmp_path, f'''
[[shot]]
name = "from a bvh"
project = "{project_folder}"
motion = "{bvh.name}"
frames = "0:3"
fps = 24
size = 64
formats = ["png", "mp4"]
out = "out/bvh"

[[shot]]
project = "{project_folder}"
motion = "run"
frames = "0:2"
camera = "side"
size = 64
out = "out/run"
''')
    assert main(["batch", str(path), "--workers", "2", "--json", "--no-progress"]) == 0
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert record["workers"] == 2
    assert [(s["name"], s["frames"], s["rendered"], s["outputs"]) for s in record["shots"]] == [
        ("from a bvh", 3, 3, ["animation.mp4"]), ("shot 2", 2, 2, [])]
    assert main(["render", str(project_folder), "--motion", str(bvh), "--out",
                 str(tmp_path / "single"), "--frames", "0:3", "--fps", "24", "--size", "64",
                 "--format", "png,mp4", "--no-progress"]) == 0
    capsys.readouterr()
    for name in ("animation.mp4", "manifest.json",
                 *(f"frames/frame_{f:06d}.png" for f in range(3))):
        assert (tmp_path / "out/bvh" / name).read_bytes() == \
            (tmp_path / "single" / name).read_bytes(), name
    # Run again: everything is complete, nothing renders.
    assert main(["batch", str(path), "--workers", "1", "--no-progress"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"from a bvh: all complete already; wrote {tmp_path / 'out/bvh'}"
    assert lines[-1].startswith("2 shots on 1 workers in ")


def test_a_bad_shots_file_is_one_line_naming_the_shot(project_folder, tmp_path, capsys):
    path = _shots_file(tmp_path, f'''
[[shot]]
name = "typo"
project = "{project_folder}"
motion = "wlak"
out = "out"
''')
    assert main(["batch", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"sheetanim: error: {path}: shot 1 ('typo') motion: expected ")
    assert len(err.splitlines()) == 1
    path.write_text(path.read_text().replace('"wlak"', '"walk"') + 'camera = "up"\n')
    assert main(["batch", str(path)]) == 2
    assert "shot 1 ('typo') camera: " in capsys.readouterr().err


def test_workers_go_with_the_local_cluster_only(project_folder, tmp_path, capsys):
    path = _shots_file(tmp_path, f'''
[[shot]]
project = "{project_folder}"
motion = "walk"
out = "out"
''')
    assert main(["batch", str(path), "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"]) == 2
    assert "--workers: expected --workers only without --scheduler" in capsys.readouterr().err
    assert main(["batch", str(path), "--workers", "0"]) == 2
    assert "expected at least one worker" in capsys.readouterr().err


def test_each_shot_has_its_own_progress_bar():
    from sheetanim.cli.batch_command import _ShotBars
    from sheetanim.io.shots_file import Shot

    shots = [Shot("walk", "p", "walk", "a", index=1), Shot("run", "p", "run", "b", index=2)]
    stream = io.StringIO()
    bars = _ShotBars(shots, stream)
    bars(shots[1], 0, 4)
    bars(shots[0], 2, 3)
    bars(shots[1], 4, 4)
    bars.close()
    text = stream.getvalue()
    assert "run: 100%" in text and "4/4 frames" in text and "walk:  67%" in text
