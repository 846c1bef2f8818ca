import json

import numpy as np
import pytest

from sheetanim.cli import main
from sheetanim.io.bvh import read_bvh
from sheetanim.motion import STICK_JOINTS, retarget
from tests.animation_fixtures import registered_folder
from tests.stick_figures import drawn, walk_points


def _stick(path, frames=(0, 8, 16, 24), **extra):
    figures = [drawn(walk_points(f, azimuth=20.0), frame=i) for i, f in enumerate(frames)]
    record = {"pixels_per_metre": 200.0, **extra,
              "frames": [{"joints": {n: [float(x), float(y)] for n, (x, y) in
                                     zip(f.names, f.points, strict=True)}} for f in figures]}
    path.write_text(json.dumps(record))
    return path


def test_json_prints_metres_in_the_camera_frame(tmp_path, capsys):
    stick = _stick(tmp_path / "stick.json")
    assert main(["pose", str(stick), "--json", "--keys-every", "0.5"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["seconds"] == 1.5 and len(out["frames"]) == 4
    joints = out["frames"][0]["joints"]
    assert set(joints) == set(STICK_JOINTS) and joints["pelvis"] == [0.0, 0.0, 0.0]
    truth = walk_points(0, azimuth=20.0)
    assert joints["head"][1] == pytest.approx(truth[STICK_JOINTS.index("head"), 1], abs=1e-6)
    assert main(["pose", str(stick)]) == 0
    assert "4 key poses over 3 s" in capsys.readouterr().out


def test_a_bad_stick_figure_is_one_line_naming_frame_and_joint(tmp_path, capsys):
    stick = _stick(tmp_path / "bad.json")
    record = json.loads(stick.read_text())
    record["frames"][2]["joints"]["left_elbow"] = record["frames"][2]["joints"]["left_shoulder"]
    stick.write_text(json.dumps(record))
    assert main(["pose", str(stick)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(stick) in err
    assert "frame 2: joints left_shoulder and left_elbow lie on one point" in err
    record["frames"][2]["joints"]["left_elbow"] = [900.0, 900.0]
    stick.write_text(json.dumps(record))
    assert main(["pose", str(stick)]) == 2
    assert "frame 2: joint left_elbow: its bone is drawn" in capsys.readouterr().err


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    return registered_folder(tmp_path_factory.mktemp("pose"))


def test_the_key_poses_bvh_loads_back_and_renders(project, tmp_path):
    stick = _stick(tmp_path / "stick.json")
    bvh = tmp_path / "keys.bvh"
    assert main(["pose", str(stick), "--bvh", str(bvh), "--fps", "12"]) == 0
    data = read_bvh(bvh)
    assert data.frames == 3 * 12 + 1 and data.fps == pytest.approx(12.0)
    motion = retarget(data).motion
    knee = motion.skeleton.index("left_knee")
    assert np.isfinite(motion.positions).all() and motion.positions[0, knee, 1] > 0.3
    out = tmp_path / "render"
    assert main(["render", str(project), "--motion", str(bvh), "--out", str(out), "--size",
                 "80", "--frames", "0:3", "--no-progress"]) == 0
    assert len(list((out / "frames").iterdir())) == 3
