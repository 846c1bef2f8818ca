import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.cli import main
from sheetanim.io.joint_positions import read_joint_positions
from sheetanim.skeleton import CANONICAL_JOINTS

ROOT = Path(__file__).resolve().parents[2]


def test_motion_json_on_a_bundled_motion(capsys):
    assert main(["motion", str(ROOT / "motions" / "walk.bvh"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out) == {"frames", "fps", "source_joints", "mapping", "unmapped"}
    assert out["frames"] == 33 and out["fps"] == pytest.approx(30)
    assert out["source_joints"] == len(CANONICAL_JOINTS)
    for name in ("pelvis", "left_knee", "right_elbow", "head"):
        assert out["mapping"][name] == name
    assert out["unmapped"] == []


def test_motion_shows_the_mapping_render_uses(shared_data, capsys):
    """FAIR's rig has four spine joints: `motion` lists the ones retargeting (and so `render`
    and the application) picks by the rest offsets, not a guess from the names alone."""
    from sheetanim.io.bvh import read_bvh
    from sheetanim.motion import map_joint_names

    bvh = shared_data / "bvh" / "animateddrawings" / "fair1_dab.bvh"
    assert main(["motion", str(bvh), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    source = read_bvh(bvh)
    used = map_joint_names(source.names, source.parents, offsets=source.offsets)
    assert out["mapping"] == dict(used.mapping) and out["unmapped"] == list(used.unmapped)
    by_name = map_joint_names(source.names, source.parents)
    assert dict(by_name.mapping) != dict(used.mapping)  # this rig tells them apart


def test_motion_positions_and_preview_on_cmu(shared_data, tmp_path, capsys):
    bvh = shared_data / "bvh" / "animateddrawings" / "cmu1_jumping_jacks.bvh"
    npz, png = tmp_path / "pos.npz", tmp_path / "sheet.png"
    assert main(["motion", str(bvh), "--positions", str(npz), "--preview", str(png),
                 "--frames", "8"]) == 0
    text = capsys.readouterr().out
    assert "left_elbow      <- LeftElbow" in text  # this CMU export names joints by joint
    positions, names, _fps = read_joint_positions(npz)
    assert names == CANONICAL_JOINTS and positions.shape[1:] == (len(names), 3)
    head, pelvis = names.index("head"), names.index("pelvis")
    assert np.median(positions[:, head, 1] - positions[:, pelvis, 1]) > 0.4  # Y up, upright
    sheet = iio.imread(png)
    assert sheet.shape == (2 * 256, 4 * 256, 3)
    for r in range(2):
        for c in range(4):
            cell = sheet[r * 256:(r + 1) * 256, c * 256:(c + 1) * 256]
            inked = (np.abs(cell.astype(int) - 255).sum(axis=2) > 150).mean()
            assert 0.005 < inked < 0.2  # every cell shows a figure drawn in curves


def test_bad_file_gives_one_clear_line_and_status_2(tmp_path, capsys):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    assert main(["motion", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "line 4" in err and "Traceback" not in err


def test_a_file_system_fault_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file")
    status = main(["motion", str(ROOT / "motions" / "walk.bvh"), "--positions",
                   str(blocker / "positions.npz")])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("sheetanim: error: ") and "not_a_folder" in err
    assert "Traceback" not in err


def test_an_unexpected_fault_is_one_line_and_a_log(tmp_path, capsys, monkeypatch):
    from sheetanim.cli import motion_command

    def broken(args):
        raise RuntimeError("something the code did not foresee")

    monkeypatch.setattr(motion_command, "run", broken)
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path))
    status = main(["motion", str(ROOT / "motions" / "walk.bvh")])
    err = capsys.readouterr().err.strip()
    assert status == 1 and len(err.splitlines()) == 1, err
    assert "RuntimeError: something the code did not foresee" in err
    logs = list((tmp_path / "sheetanim").glob("crash-*.log"))
    assert len(logs) == 1 and str(logs[0]) in err
    assert "Traceback" in logs[0].read_text() and "foresee" in logs[0].read_text()
