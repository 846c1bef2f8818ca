import json
import os
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from sheetanim import __version__
from sheetanim.appearance import BoundDetails, FrameDetail, FrameDrawings, FrameRedraw
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.io.project_file import SCHEMA_VERSION, load_project, save_project
from sheetanim.motion import SkeletonEdit
from sheetanim.project import MotionReference, Project, ProjectLayers
from sheetanim.sheet._tracing import trace_views
from sheetanim.sheet._views import ViewJoints
from sheetanim.strokes import Stroke

LEGACY = Path(__file__).resolve().parents[1] / "data" / "legacy_project" / "legacy.sheetanim"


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


def _current(folder):
    """:func:`_snapshot` of the files project.json names, under their first names."""
    text = (folder / "project.json").read_text()
    return {Path(str(k).replace(".b.", ".")): v for k, v in _snapshot(folder).items()
            if k.name == "project.json" or f'"{k.as_posix()}"' in text} | {
        Path("project.json"): text.replace(".b.", ".").encode()}


def test_round_trip(tmp_path):
    project = _project(tmp_path, registration={"iou": {"front": 0.96}, "pose": [[0, 0, 0, 1]]})
    folder = save_project(project, tmp_path / "hero.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    assert data["schema_version"] == SCHEMA_VERSION == 2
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
    assert loaded.registration == project.registration and loaded.layers.views() == set()

    # Saving a loaded project over its own folder keeps its sources: the new files go beside
    # the old ones (their other names), which stay until the next save.
    before = _snapshot(folder)
    save_project(loaded, folder)
    after = _snapshot(folder)
    files = {k: v for k, v in before.items() if k.name != "project.json"}
    renamed = {k.with_name(f"{k.stem}.b{k.suffix}"): v for k, v in files.items()}
    assert {k: v for k, v in after.items() if k.name != "project.json"} == files | renamed
    assert json.loads(after[Path("project.json")])["views"]["front"]["source"] == \
        "sources/sheet.b.png"
    (folder / "masks" / "stray.png").write_bytes(b"x")  # neither generation's: removed
    save_project(load_project(folder), folder)  # back to the first names, the .b ones kept
    assert _snapshot(folder).keys() == after.keys()
    assert load_project(folder).views["front"].source == str(folder / "sources" / "sheet.png")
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
    with pytest.raises(InputError, match=r"not valid JSON in the project\.json") as err:
        load_project(folder)
    assert err.value.line == 5 and "project.json, line 5" in str(err.value)

    folder = save_project(_project(tmp_path), tmp_path / "again.sheetanim")
    (folder / "masks" / "side.png").unlink()
    with pytest.raises(InputError, match=r"masks/side.png is missing"):
        load_project(folder)
    with pytest.raises(InputError, match=r"no project.json"):
        load_project(tmp_path / "absent.sheetanim")


@pytest.mark.parametrize(("contour", "needle"), [
    (b'[[1.0, 2.0],\n [3.0, \xb3]]', "expected UTF-8 text in the contour"),
    (b"[" * 100_000, "nests brackets more than"),
    (b"[[" + b"1" * 5000 + b", 2]]", "not valid JSON in the contour")])
def test_a_broken_contour_file_is_one_input_error(tmp_path, contour, needle):
    # Non-UTF-8 contours were a UnicodeDecodeError (138 of 3000 project fuzz cases), 100k
    # brackets a RecursionError, 5000 digits a ValueError.
    folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")
    (folder / "contours" / "front.json").write_bytes(contour)
    with pytest.raises(InputError, match=needle) as err:
        load_project(folder)
    assert "front.json" in str(err.value)


@pytest.mark.parametrize(("where", "value"), [("joints", "1e309"), ("joints", "9" * 400),
                                               ("box", "1e309"), ("box", "-" + "9" * 400)])
def test_numbers_out_of_range_in_project_json_are_input_errors(tmp_path, where, value):
    # Found by benchmarks/fuzz_readers.py: 400 digits were an OverflowError, inf a joint.
    folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")

    def edit(data):
        if where == "joints":
            data["joints"]["front"][next(iter(data["joints"]["front"]))] = ["X", 5.0]
        else:
            data["views"]["front"]["box"][2] = "X"

    _edit_json(folder, edit)
    path = folder / "project.json"
    path.write_text(path.read_text().replace('"X"', value, 1))
    with pytest.raises(InputError, match="expected"):
        load_project(folder)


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
    with pytest.raises(InputError, match=r"registered mesh file registration/mesh.npz is missing"):
        load_project(folder)


def _bound(view="frame 3", faces=(5, 6, 7)):
    return BoundDetails(view, [0, 0, 0], list(faces), np.full((3, 3), 1 / 3), np.zeros((3, 3)),
                        [1.0, 1.0, 0.5], [2.5], [[0.1, 0.1, 0.1, 1.0]], 400.0)


def _layers():
    """Every layer, each with something in it."""
    paint = np.zeros((200, 400, 4), np.uint8)
    paint[20:50, 30:90] = (200, 40, 10, 255)
    camera = Camera(np.eye(4), 64, 48, 0.1, 20.0, yfov=0.8)
    return ProjectLayers(
        strokes={"front": [Stroke(np.array([[1.0, 2.0], [3.5, 4.25]]), np.array([0.5, 1.0]),
                                  3.0, (0.2, 0.3, 0.4, 1.0))]},
        details={"side": [Stroke.from_points([[300.0, 50.0], [310.0, 52.0], [320.0, 50.0]])]},
        paint={"front": paint},
        frame_drawings=FrameDrawings((FrameRedraw(3, [7], _bound()),),
                                     (FrameDetail(5, _bound("frame 5", (1, 2, 3))),)),
        edits=(SkeletonEdit(4, "left_wrist", [12.0, 30.0], camera),
               SkeletonEdit(6, "head", [0.0, 1.5, 0.1])),
        style="sketchy", motion=MotionReference("walk.bvh", {"head": "Head", "chest": None}, 12))


def _same_strokes(a, b):
    assert list(a) == list(b)
    for view in a:
        assert len(a[view]) == len(b[view])
        for x, y in zip(a[view], b[view], strict=True):
            np.testing.assert_allclose(x.points, y.points, atol=5e-4)
            np.testing.assert_allclose(x.pressure, y.pressure, atol=5e-5)
            assert abs(x.width - y.width) < 5e-5
            np.testing.assert_allclose(x.colour, y.colour, atol=5e-5)


def _same_bound(a, b):
    assert a.view == b.view and a.pixels_per_metre == b.pixels_per_metre
    for name in ("stroke_index", "faces", "pressure", "widths", "colours"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_allclose(a.barycentric, b.barycentric, atol=1e-7)
    np.testing.assert_allclose(a.offsets, b.offsets, atol=1e-7)


def test_typed_layers_round_trip(tmp_path):
    layers = _layers()
    folder = save_project(_project(tmp_path, layers=layers), tmp_path / "hero.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    assert "extras" not in data and "image_layers" not in data
    assert data["layers"]["paint"] == {"front": "paint/front.png"}
    assert data["layers"]["motion"] == {"bvh": "walk.bvh", "mapping": {"head": "Head",
                                                                       "chest": None},
                                        "frame": 12}
    back = load_project(folder).layers
    for name in ("strokes", "details"):
        _same_strokes(getattr(layers, name), getattr(back, name))
    assert list(back.paint) == ["front"]
    np.testing.assert_array_equal(back.paint["front"], layers.paint["front"])
    assert back.style == "sketchy"
    assert (back.motion.path, dict(back.motion.mapping), back.motion.frame) == (
        "walk.bvh", {"head": "Head", "chest": None}, 12)
    assert [(e.frame, e.joint, e.position.tolist()) for e in back.edits] == [
        (4, "left_wrist", [12.0, 30.0]), (6, "head", [0.0, 1.5, 0.1])]
    cam, got = layers.edits[0].camera, back.edits[0].camera
    assert got.yfov == cam.yfov and (got.width, got.height) == (64, 48)
    np.testing.assert_array_equal(got.pose, cam.pose)
    assert back.edits[1].camera is None
    (redraw,), (detail,) = back.frame_drawings.redraws, back.frame_drawings.details
    assert (redraw.frame, redraw.bones.tolist(), detail.frame) == (3, [7], 5)
    _same_bound(redraw.bound, layers.frame_drawings.redraws[0].bound)
    _same_bound(detail.bound, layers.frame_drawings.details[0].bound)
    # A loaded project saved again (e.g. by `sheetanim register`) writes the same files.
    before = _current(folder)
    save_project(load_project(folder), folder)
    assert _current(folder) == before


def test_malformed_layers_are_refused_naming_the_file(tmp_path):
    folder = save_project(_project(tmp_path, layers=_layers()), tmp_path / "hero.sheetanim")
    cases = [
        (lambda d: d["layers"]["frame_drawings"]["details"][0].update(frame=-2),
         r"frame_drawings\.details\[0\]"),
        (lambda d: d["layers"]["strokes"]["front"][0].update(points=[[1, 2]]),
         r"strokes\.front\[0\]"),
        (lambda d: d["layers"]["edits"][0].pop("camera"), r"edits\[0\].*camera"),
        (lambda d: d["layers"].update(motion={"mapping": {}}), "BVH path"),
        (lambda d: d["layers"]["paint"].update(front="paint/none.png"), "none.png is missing"),
        (lambda d: d["layers"]["details"].update(back=[]), "back"),
    ]
    original = (folder / "project.json").read_text()
    for edit, message in cases:
        data = json.loads(original)
        edit(data)
        (folder / "project.json").write_text(json.dumps(data))
        with pytest.raises(InputError, match=message) as err:
            load_project(folder)
        assert "project.json" in str(err.value)


def test_loads_a_project_saved_before_typed_layers(tmp_path):
    """tests/data/legacy_project was written by main before typed layers (schema 1, every
    layer in ``extras``, the paint as the image layer ``colours_front``)."""
    folder = shutil.copytree(LEGACY, tmp_path / "legacy.sheetanim")
    before = _snapshot(folder)
    project = load_project(folder)
    assert _snapshot(folder) == before  # loading writes nothing
    assert json.loads((folder / "project.json").read_text())["schema_version"] == 1
    assert project.name == "legacy" and list(project.views) == ["front", "side"]
    layers = project.layers
    (stroke,) = layers.strokes["front"]
    assert stroke.points.tolist() == [[40.0, 20.0], [50.0, 30.5], [60.0, 41.0]]
    assert stroke.pressure.tolist() == [0.5, 0.8, 1.0] and stroke.width == 2.5
    assert stroke.colour.tolist() == [0.1, 0.2, 0.3, 1.0]
    (detail,) = layers.details["front"]
    assert detail.points.tolist() == [[55.0, 50.0], [65.0, 50.0]] and detail.width == 1.5
    assert detail.colour.tolist() == [0.8, 0.1, 0.1, 1.0] and list(layers.details) == ["front"]
    assert layers.style == "sketchy"
    wrist, head = layers.edits
    assert (wrist.frame, wrist.joint, wrist.position.tolist()) == (5, "left_wrist", [10, 20])
    assert wrist.camera.is_orthographic and (wrist.camera.width, wrist.camera.xmag) == (64, 1.0)
    np.testing.assert_allclose(wrist.camera.pose[:3, 3], [2.5, 0.0, 4.330127018922])
    assert (head.frame, head.joint, head.position.tolist(), head.camera) == (
        9, "head", [0.0, 1.6, 0.1], None)
    (redraw,), (drawn,) = layers.frame_drawings.redraws, layers.frame_drawings.details
    assert (redraw.frame, redraw.bones.tolist(), drawn.frame) == (3, [4, 5], 7)
    assert redraw.bound.faces.tolist() == [10, 11, 12] and redraw.bound.view == "frame 3"
    assert redraw.bound.widths.tolist() == [2.0, 3.0] and redraw.bound.pixels_per_metre == 200
    assert list(layers.paint) == ["front"]
    paint = layers.paint["front"]
    assert paint.shape == (120, 240, 4) and paint.dtype == np.uint8
    png = np.asarray(Image.open(folder / "layers" / "colours_front.png"))
    np.testing.assert_array_equal(paint, png)
    assert paint[..., 3].any()
    assert layers.motion.path == "motions/walk.bvh" and dict(layers.motion.mapping) == {
        "head": "Head"}
    assert layers.motion.frame == 4
    # Saved again, it is a schema-2 project with the same layers.
    again = load_project(save_project(project, tmp_path / "again.sheetanim")).layers
    for name in ("strokes", "details"):
        _same_strokes(getattr(layers, name), getattr(again, name))
    np.testing.assert_array_equal(again.paint["front"], paint)
    assert (again.style, again.motion.frame, len(again.edits)) == ("sketchy", 4, 2)
    _same_bound(again.frame_drawings.redraws[0].bound, redraw.bound)


def test_schema_1_layers_it_never_held_are_refused(tmp_path):
    folder = shutil.copytree(LEGACY, tmp_path / "legacy.sheetanim")
    data = json.loads((folder / "project.json").read_text())
    data["extras"]["sparkles"] = 1
    (folder / "project.json").write_text(json.dumps(data))
    with pytest.raises(InputError, match=r"unknown layers.*sparkles"):
        load_project(folder)


@pytest.mark.parametrize("link", ["project.json", "sources/sheet.png", "masks/front.png",
                                  "contours"])
def test_a_symbolic_link_inside_a_project_is_refused(tmp_path, link):
    """A project is sealed: a link (to a file or a folder) would let it read, and its next
    save copy in, any file the user can read."""
    folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")
    secret = tmp_path / "elsewhere"
    target = folder / link
    os.replace(target, secret)
    os.symlink(secret, target)
    with pytest.raises(InputError, match="symbolic link") as caught:
        load_project(folder)
    assert link in str(caught.value)


def test_a_project_folder_reached_through_a_link_loads(tmp_path):
    folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")
    (tmp_path / "alias.sheetanim").symlink_to(folder)
    assert load_project(tmp_path / "alias.sheetanim").name == "hero"


def test_sketched_key_poses_are_saved_and_read_back(tmp_path):
    from sheetanim.project import SketchedMotion, SketchedPose

    names = ("pelvis", "chest", "neck")
    poses = tuple(SketchedPose(f, names, [[256, 300], [256, 240 + f], [250, 200]],
                               [[0, 0, 0], [0, 0.3, 0.01 * f], [0, 0.5, -0.1]], {"neck": 1})
                  for f in (0, 30))
    keys = SketchedMotion(poses, 30.0, 190.0, [[0, 300], [100, 290]], [0.0, 0.5], 1.0)
    folder = save_project(_project(tmp_path).with_layers(key_poses=keys),
                          tmp_path / "keys.sheetanim")
    back = load_project(folder).layers.key_poses
    assert [p.frame for p in back.poses] == [0, 30] and back.pixels_per_metre == 190.0
    np.testing.assert_allclose(back.poses[1].positions, poses[1].positions)
    np.testing.assert_allclose(back.path, keys.path)
    assert dict(back.poses[0].thickness) == {"neck": 1}
    assert load_project(LEGACY).layers.key_poses is None  # written before key poses


def test_loads_during_saves_always_find_a_complete_project(tmp_path):
    """A reader thread loads the project in a loop while it is saved 100 times: every load
    gets the old or the new project whole (the folder swap made 52 of 589 loads fail)."""
    import threading

    first = _project(tmp_path)
    moved = Project(name="moved", views=first.views, joints={
        k: ViewJoints(view=k, names=j.names, positions=j.positions + 1.0)
        for k, j in first.joints.items()}, source_images=first.source_images)
    folder = save_project(first, tmp_path / "hero.sheetanim")
    failures, names, done = [], [], threading.Event()

    def reader():
        while not done.is_set():
            try:
                names.append(load_project(folder).name)
            except InputError as exc:
                failures.append(str(exc))

    thread = threading.Thread(target=reader)
    thread.start()
    try:
        for i in range(100):
            save_project(moved if i % 2 == 0 else first, folder)
    finally:
        done.set()
        thread.join()
    assert failures == [], f"{len(failures)} of {len(failures) + len(names)} loads failed"
    assert len(names) >= 20 and set(names) == {"hero", "moved"}
    assert load_project(folder).name == "hero"


def test_saved_modes_follow_the_umask(tmp_path):
    """Folders got 0o700 (mkdtemp) and files 0o600 (mkstemp); now what mkdir and open give."""
    import stat

    old = os.umask(0o027)
    try:
        folder = save_project(_project(tmp_path), tmp_path / "hero.sheetanim")
        save_project(load_project(folder), folder)
    finally:
        os.umask(old)
    modes = {p.relative_to(folder).as_posix(): stat.S_IMODE(p.stat().st_mode)
             for p in [folder, *folder.rglob("*")]}
    assert {m for p, m in modes.items() if (folder / p).is_dir()} == {0o750}
    assert {m for p, m in modes.items() if (folder / p).is_file()} == {0o640}


def test_a_save_failing_half_way_removes_what_it_wrote(tmp_path):
    """The front view's files are written beside the old ones before the side view's source
    turns out missing: the folder is left exactly as it was."""
    base = _project(tmp_path)
    folder = save_project(base, tmp_path / "hero.sheetanim")
    before = _snapshot(folder)
    half = Project(name="hero", views=dict(base.views), joints={}, source_images={
        "front": str(tmp_path / "sheet.png"), "side": str(tmp_path / "gone.png")})
    with pytest.raises(InputError, match="source image of the side view is missing"):
        save_project(half, folder)
    assert _snapshot(folder) == before
