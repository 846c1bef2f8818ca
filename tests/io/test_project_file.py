import json
import os

import cv2
import numpy as np
import pytest
from PIL import Image

from sheetanim import __version__
from sheetanim.errors import InputError
from sheetanim.io.project_file import SCHEMA_VERSION, load_project, save_project
from sheetanim.project import Project
from sheetanim.sheet._tracing import trace_views
from sheetanim.sheet._views import ViewJoints


def _sheet(tmp_path):
    """A front + side sheet on disk, traced."""
    image = np.full((200, 400, 3), 250, np.uint8)
    cv2.ellipse(image, (100, 100), (40, 80), 0, 0, 360, (0, 0, 0), 3)
    cv2.ellipse(image, (300, 100), (25, 80), 0, 0, 360, (0, 0, 0), 3)
    path = tmp_path / "sheet.png"
    Image.fromarray(image).save(path)
    return path, trace_views(image, source=str(path))


def _project(tmp_path, **kwargs):
    path, views = _sheet(tmp_path)
    joints = {"front": ViewJoints("front", ("pelvis", "head", "left_toe"),
                                  [[100.0, 120.25], [101.5, 40.0], [np.nan, np.nan]]),
              "side": ViewJoints("side", ("pelvis",), [[300.0, 121.0]])}
    return Project(name="hero", views=views, joints=joints,
                   source_images={k: str(path) for k in views}, **kwargs)


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def test_round_trip(tmp_path):
    project = _project(tmp_path, registration={"iou": {"front": 0.96}, "pose": [[0, 0, 0, 1]]},
                       extras={"strokes": {"front": [[1, 2], [3, 4]]}})
    folder = save_project(project, tmp_path / "hero.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    assert data["schema_version"] == SCHEMA_VERSION == 1
    assert data["created_by"] == f"sheetanim {__version__}"
    assert data["views"]["front"]["source"] == "sources/sheet.png"  # one file for both views
    assert (folder / "sources" / "sheet.png").read_bytes() == (tmp_path / "sheet.png").read_bytes()
    assert (folder / "masks" / "front.png").is_file() and (folder / "masks" / "side.png").is_file()
    assert data["joints"]["front"]["left_toe"] is None

    loaded = load_project(folder)
    assert loaded.name == "hero" and list(loaded.views) == ["front", "side"]
    for name, view in project.views.items():
        got = loaded.views[name]
        assert np.array_equal(got.mask, view.mask) and np.array_equal(got.box, view.box)
        assert np.array_equal(got.image_size, view.image_size)
        assert np.abs(got.contour - view.contour).max() <= 5e-4
        assert got.source == str(folder / "sources" / "sheet.png") == loaded.source_images[name]
        a, b = project.joints[name], loaded.joints[name]
        assert a.names == b.names and np.array_equal(a.positions, b.positions, equal_nan=True)
    assert loaded.registration == project.registration and loaded.extras == project.extras

    # Saving a loaded project over its own folder keeps its sources (copied before the swap).
    before = _snapshot(folder)
    save_project(loaded, folder)
    assert _snapshot(folder) == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_separate_source_images_are_copied_per_view(tmp_path):
    project = _project(tmp_path)
    side = tmp_path / "side.jpg"
    side.write_bytes((tmp_path / "sheet.png").read_bytes())  # any bytes: copied verbatim
    project = Project(name="p", views=dict(project.views), joints={},
                      source_images={"front": str(tmp_path / "sheet.png"), "side": str(side)})
    folder = save_project(project, tmp_path / "p.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    assert data["views"]["front"]["source"] == "sources/front.png"
    assert data["views"]["side"]["source"] == "sources/side.jpg"


def test_failed_save_leaves_the_existing_project_untouched(tmp_path):
    folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")
    before = _snapshot(folder)
    with pytest.raises(InputError, match="registration"):
        save_project(_project(tmp_path, registration={"bad": object()}), folder)
    missing = _project(tmp_path)
    (tmp_path / "sheet.png").rename(tmp_path / "moved.png")
    with pytest.raises(InputError, match="source image of the front view is missing"):
        save_project(missing, folder)
    assert _snapshot(folder) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hero.sheetanim", "moved.png"]


def test_save_refuses_to_replace_what_is_not_a_project(tmp_path):
    other = tmp_path / "photos.sheetanim"
    other.mkdir()
    (other / "holiday.jpg").write_bytes(b"precious")
    with pytest.raises(InputError, match="not a sheetanim project"):
        save_project(_project(tmp_path), other)
    assert (other / "holiday.jpg").read_bytes() == b"precious"


def _edit_json(folder, edit):
    path = folder / "project.json"
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data, indent=2))


def test_newer_broken_and_incomplete_projects_are_refused_without_changes(tmp_path):
    folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")

    def newer(data):
        data["schema_version"], data["created_by"] = 7, "sheetanim 9.0"
    _edit_json(folder, newer)
    before = _snapshot(folder)
    with pytest.raises(InputError) as err:
        load_project(folder)
    message = str(err.value)
    assert "project.json" in message and "newer sheetanim" in message
    assert "schema_version 7" in message and f"schema_version {SCHEMA_VERSION}" in message
    assert _snapshot(folder) == before

    text = (folder / "project.json").read_text().splitlines()
    text[3] = text[3].rstrip(",")  # drop a comma on line 4
    (folder / "project.json").write_text("\n".join(text))
    with pytest.raises(InputError, match="broken JSON at column") as err:
        load_project(folder)
    assert err.value.line == 5 and "project.json, line 5" in str(err.value)

    folder = save_project(_project(tmp_path), tmp_path / "again.sheetanim")
    (folder / "masks" / "side.png").unlink()
    with pytest.raises(InputError, match="masks/side.png is missing"):
        load_project(folder)
    with pytest.raises(InputError, match="no project.json"):
        load_project(tmp_path / "absent.sheetanim")


def test_an_interrupted_swap_is_explained(tmp_path):
    folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")
    os.rename(folder, tmp_path / ".hero.sheetanim.old-abc123")  # a crash between the renames
    with pytest.raises(InputError, match=r"\.hero\.sheetanim\.old-abc123.*interrupted save"):
        load_project(folder)


def test_registered_mesh_is_saved_beside_the_json_and_read_back(tmp_path):
    from sheetanim.template import load_template

    mesh = load_template()
    project = _project(tmp_path).with_registration({"iou": {"front": 0.97}}, mesh)
    folder = save_project(project, tmp_path / "hero.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    assert data["registration"] == {"iou": {"front": 0.97}, "mesh": "registration/mesh.npz"}
    back = load_project(folder)
    assert back.registration["iou"] == {"front": 0.97}
    np.testing.assert_allclose(back.registered_mesh.vertices, mesh.vertices, atol=1e-6)
    np.testing.assert_array_equal(back.registered_mesh.faces, mesh.faces)
    assert back.registered_mesh.skeleton.names == mesh.skeleton.names
    (folder / "registration" / "mesh.npz").unlink()
    with pytest.raises(InputError, match="registered mesh file registration/mesh.npz is missing"):
        load_project(folder)


def test_image_layers_are_pngs_beside_project_json(tmp_path):
    colours = np.zeros((8, 12, 4), np.uint8)
    colours[2:5, 3:9] = (200, 40, 10, 255)
    project = _project(tmp_path, extras={"colours": colours, "style": "long"})
    folder = save_project(project, tmp_path / "hero.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    assert data["image_layers"] == {"colours": "layers/colours.png"}
    assert data["extras"] == {"style": "long"}
    loaded = load_project(folder)
    assert loaded.extras["style"] == "long"
    assert np.array_equal(loaded.extras["colours"], colours)
    # A loaded project saved again (e.g. by `sheetanim register`) keeps its layers.
    save_project(loaded, folder)
    assert np.array_equal(load_project(folder).extras["colours"], colours)
    with pytest.raises(InputError, match="image layer"):
        save_project(_project(tmp_path, extras={"../x": colours}), tmp_path / "bad.sheetanim")
    with pytest.raises(InputError, match="image layer"):
        save_project(_project(tmp_path, extras={"c": colours.astype(float)}),
                     tmp_path / "bad.sheetanim")


def test_frame_drawings_are_stored_as_records_and_read_back_as_objects(tmp_path):
    from sheetanim.animation._redraws import EXTRAS_KEY, FrameDetail, FrameDrawings, FrameRedraw
    from sheetanim.appearance._details import BoundDetails

    bound = BoundDetails("frame 3", [0, 0, 0], [5, 6, 7], np.full((3, 3), 1 / 3),
                         np.zeros((3, 3)), [1.0, 1.0, 0.5], [2.5], [[0.1, 0.1, 0.1, 1.0]], 400.0)
    drawings = FrameDrawings((FrameRedraw(3, [7], bound),), (FrameDetail(5, bound),))
    folder = save_project(_project(tmp_path, extras={EXTRAS_KEY: drawings, "style": "long"}),
                          tmp_path / "hero.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    assert data["schema_version"] == 1
    assert data["extras"][EXTRAS_KEY]["redraws"][0]["bones"] == [7]
    loaded = load_project(folder).extras[EXTRAS_KEY]
    assert isinstance(loaded, FrameDrawings)
    assert loaded.redraws[0].frame == 3 and loaded.details[0].frame == 5
    assert loaded.details[0].bound.faces.tolist() == [5, 6, 7]
    # A project without frame drawings (every earlier schema 1 file) reads as before.
    del data["extras"][EXTRAS_KEY]
    (folder / "project.json").write_text(json.dumps(data))
    assert EXTRAS_KEY not in load_project(folder).extras
    data["extras"][EXTRAS_KEY] = {"details": [{"frame": -2}]}
    (folder / "project.json").write_text(json.dumps(data))
    with pytest.raises(InputError, match=r"details\[0\]"):
        load_project(folder)
