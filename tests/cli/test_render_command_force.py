"""``sheetanim render`` refuses a poorly registered project unless ``--force``."""

import json
from pathlib import Path

from sheetanim.cli import main
from sheetanim.cli.render_command import MIN_IOU
from sheetanim.io.project_file import load_project

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
WALK = Path(__file__).resolve().parents[2] / "motions" / "walk.bvh"


def _misplaced_joints(path: Path) -> Path:
    """The example's joints with the side view's squeezed to half size about the head top."""
    joints = json.loads((EXAMPLES / "hero_joints.json").read_text())
    x0, y0 = joints["side"]["head_top"]
    joints["side"] = {name: [x0 + 0.5 * (x - x0), y0 + 0.5 * (y - y0)]
                      for name, (x, y) in joints["side"].items()}
    path.write_text(json.dumps(joints))
    return path


def test_a_poor_registration_stops_render_unless_forced(tmp_path, capsys):
    folder = tmp_path / "bad.sheetanim"
    assert main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(folder), "--joints",
                 str(_misplaced_joints(tmp_path / "joints.json"))]) == 0
    assert main(["register", str(folder)]) == 0
    iou = load_project(folder).registration["iou"]
    assert iou["side"] < MIN_IOU, iou  # measured 0.37 (front 0.69)
    capsys.readouterr()
    base = ["render", str(folder), "--motion", str(WALK), "--size", "48", "--frames", "0:2",
            "--no-progress"]
    assert main([*base, "--out", str(tmp_path / "refused")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "registration is poor" in err[0], err
    assert f"side {iou['side']:.2f}" in err[0] and "--force" in err[0] and "joints" in err[0]
    assert not (tmp_path / "refused").exists()
    assert main([*base, "--out", str(tmp_path / "forced"), "--force"]) == 0
    assert len(list((tmp_path / "forced" / "frames").glob("*.png"))) == 2
    # The round trip of a view (--pose sheet) shows the poor fit: never refused.
    assert main(["render", str(folder), "--pose", "sheet", "--camera", "side", "--out",
                 str(tmp_path / "pose"), "--no-progress"]) == 0
