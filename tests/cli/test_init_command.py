import json
from pathlib import Path

import numpy as np
from PIL import Image

from sheetanim.cli import main
from sheetanim.io.project_file import load_project
from tests.sheet.test_from_images import FRONT_JOINTS, front_side_sheet
from tests.sheet.test_tracing import blank_sheet, draw_figure

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _save(path, image):
    Image.fromarray(image).save(path)
    return str(path)


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _front_side_sheet(tmp_path):
    return str(front_side_sheet(tmp_path))


def _joints_file(tmp_path):
    front = FRONT_JOINTS
    side = {name: [680 + (x - 250) * 0.1, y] for name, (x, y) in front.items()}
    joints = {"front": front, "side": side}
    path = tmp_path / "joints.json"
    path.write_text(json.dumps(joints))
    return str(path)


def test_init_from_one_sheet_with_both_views(tmp_path, capsys):
    out = tmp_path / "hero.sheetanim"
    assert main(["init", _front_side_sheet(tmp_path), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "2 views" in text and "front" in text and "side" in text and "joints" in text
    project = load_project(out)
    assert project.name == "hero" and list(project.views) == ["front", "side"]
    assert project.views["front"].box[2] == project.views["side"].box[0]
    for name, view in project.views.items():
        assert abs(view.height_px - 380) < 10
        assert np.isfinite(project.joints[name].get("pelvis")).all()  # placed automatically


def test_init_from_two_images_with_given_joints_and_a_box(tmp_path, capsys):
    front, side = blank_sheet(), blank_sheet(900, 480)
    draw_figure(front, 250, 40, 380)
    draw_figure(side, 680, 40, 380, side=True)
    draw_figure(side, 250, 40, 380)  # another character, left out by the box
    out = tmp_path / "pair.sheetanim"
    args = ["init", _save(tmp_path / "f.png", front), _save(tmp_path / "s.png", side),
            "-o", str(out), "--joints", _joints_file(tmp_path), "--box-side", "500,0,900,480"]
    assert main(args) == 0
    project = load_project(out)
    assert project.joints["front"].get("left_wrist").tolist() == [380.0, 150.0]
    assert project.joints["side"].get("left_wrist").tolist() == [693.0, 150.0]
    assert tuple(project.views["side"].box) == (500, 0, 900, 480)
    assert (out / "sources" / "front.png").is_file() and (out / "sources" / "side.png").is_file()


def test_existing_project_is_kept_without_force_and_on_errors(tmp_path, capsys):
    sheet = _front_side_sheet(tmp_path)
    out = tmp_path / "hero.sheetanim"
    assert main(["init", sheet, "-o", str(out)]) == 0
    before = _snapshot(out)
    capsys.readouterr()
    assert main(["init", sheet, "-o", str(out)]) == 2
    assert "--force" in capsys.readouterr().err

    corrupt = tmp_path / "corrupt.png"
    corrupt.write_bytes(open(sheet, "rb").read()[:300])
    blank = _save(tmp_path / "blank.png", blank_sheet())
    two = blank_sheet(900, 480)
    draw_figure(two, 250, 40, 380)
    draw_figure(two, 650, 40, 380)
    two = _save(tmp_path / "two.png", two)
    big = _save(tmp_path / "big.png", np.full((10, 20000, 3), 255, np.uint8))
    for bad, expected in ((str(corrupt), "corrupt or truncated"), (blank, "nothing drawn"),
                          (big, "8000 px"), (str(tmp_path / "absent.png"), "no such file")):
        assert main(["init", bad, "-o", str(out), "--force"]) == 2
        err = capsys.readouterr().err
        assert expected in err and "Traceback" not in err
    assert main(["init", two, sheet, "-o", str(out), "--force"]) == 2
    assert "two characters in one view" in capsys.readouterr().err
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []

    assert main(["init", blank, "-o", str(tmp_path / "wrong_name")]) == 2
    assert "NAME.sheetanim" in capsys.readouterr().err


def _hero_joints(tmp_path, change):
    """The bundled example's joints file, ``change(front)`` applied to its front view."""
    joints = json.loads((EXAMPLES / "hero_joints.json").read_text())
    joints["front"] = change(joints["front"])
    path = tmp_path / "joints.json"
    path.write_text(json.dumps(joints))
    return str(path)


def test_numbers_in_messages_print_as_numbers(tmp_path, capsys):
    # Outside the image (joints files refuse beyond 1e6 px): it printed np.float64(50000.0).
    joints = _hero_joints(tmp_path, lambda front: {**front, "pelvis": [5e4, 5e4]})
    assert main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(tmp_path / "p.sheetanim"),
                 "--joints", joints]) == 2
    err = capsys.readouterr().err
    assert "pelvis (50000.0, 50000.0)" in err and "np." not in err


def test_swapped_joints_are_one_warning_line(tmp_path, capsys):
    def swapped(front):
        other = {"left": "right", "right": "left"}
        return {"_".join([other.get(k.split("_")[0], k.split("_")[0]), *k.split("_")[1:]]): v
                for k, v in front.items()}

    joints = _hero_joints(tmp_path, swapped)
    assert main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(tmp_path / "p.sheetanim"),
                 "--joints", joints]) == 0
    err = capsys.readouterr().err.splitlines()
    warned = [line for line in err if "left and right look swapped" in line]
    assert warned and all(line.startswith("sheetanim: warning: ") for line in warned)
    assert not [line for line in err if "Warning:" in line or "read_joints_file(" in line]


def test_init_names_the_joints_it_placed_unsure_of(tmp_path, capsys):
    import cv2

    from sheetanim.sheet import trace_sheet_images, unsure_joints

    # A figure with its arms drawn against the body: the arms' joints are a guess.
    image = np.full((500, 300, 3), 255, np.uint8)
    cv2.circle(image, (150, 60), 40, (0, 0, 0), -1)
    cv2.ellipse(image, (150, 210), (60, 110), 0, 0, 360, (0, 0, 0), -1)
    cv2.rectangle(image, (105, 300), (140, 480), (0, 0, 0), -1)
    cv2.rectangle(image, (160, 300), (195, 480), (0, 0, 0), -1)
    path = _save(tmp_path / "armless.png", image)
    assert main(["init", path, "-o", str(tmp_path / "u.sheetanim")]) == 0
    lines = [line.strip() for line in capsys.readouterr().out.splitlines()
             if "unsure, check first:" in line]
    unsure = unsure_joints(trace_sheet_images(path).joints["front"])
    assert {"left_wrist", "right_wrist"} <= set(unsure)
    assert lines == [f"unsure, check first: {', '.join(unsure)}"]
