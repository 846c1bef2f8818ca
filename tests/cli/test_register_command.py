import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.cli import main
from sheetanim.io.project_file import load_project

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def registered(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("register")
    project = tmp / "hero.sheetanim"
    assert main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(project), "--joints",
                 str(EXAMPLES / "hero_joints.json")]) == 0
    return tmp, project


def test_register_json_masks_and_overlays(registered, capsys):
    tmp, project = registered
    capsys.readouterr()
    assert main(["register", str(project), "--json", "--masks", str(tmp / "masks"),
                 "--overlay", str(tmp / "overlay")]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out) == {"iou", "joint_error_px", "seconds", "binding", "warnings"}
    assert out["binding"]["passed"] and not out["binding"]["bad"]
    assert out["binding"]["parts"]["right_elbow"]["span"] >= 0.8
    assert out["iou"]["front"] >= 0.95 and out["iou"]["side"] >= 0.9
    assert set(out["joint_error_px"]) == {"front", "side"}
    sheet = iio.imread(EXAMPLES / "hero_sheet.png")
    truth = {v: iio.imread(EXAMPLES / "hero_masks" / f"{v}.png") > 127 for v in ("front", "side")}
    for view in ("front", "side"):
        mask = iio.imread(tmp / "masks" / f"{view}.png")
        assert mask.shape == sheet.shape[:2] and set(np.unique(mask)) <= {0, 255}
        ours = mask > 127
        # The registered silhouette covers the drawn body of that view and not the other one.
        assert (ours & truth[view]).sum() / truth[view].sum() > 0.97
        other = truth["side" if view == "front" else "front"]
        assert (ours & other).sum() == 0
        overlay = iio.imread(tmp / "overlay" / f"{view}.png")
        assert overlay.ndim == 3 and overlay.shape[0] > 200
        magenta = (overlay[..., 0] > 200) & (overlay[..., 1] < 80) & (overlay[..., 2] > 150)
        assert magenta.sum() > 500  # the registered outline is drawn
        # The binding check's banner above it, in green when the binding passed.
        green = (overlay[:40, :, 1] > 100) & (overlay[:40, :, 0] < 90) & (overlay[:40, :, 2] < 90)
        assert green.sum() > 50
    stored = load_project(project)
    assert stored.registration["iou"]["front"] == pytest.approx(out["iou"]["front"], abs=1e-4)
    assert stored.registered_mesh is not None
    assert set(stored.registration["poses"]) == {"front", "side"}


def test_register_refuses_a_folder_that_is_not_a_project(tmp_path, capsys):
    assert main(["register", str(tmp_path / "nothing.sheetanim")]) == 2
    assert "project.json" in capsys.readouterr().err
