import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.motion import SkeletonEdit
from sheetanim.project import MotionReference, Project, ProjectLayers
from sheetanim.sheet._views import SheetView, ViewJoints
from sheetanim.strokes import Stroke


def _view(name="front"):
    mask = np.zeros((20, 10), bool)
    mask[5:15, 2:8] = True
    contour = np.array([[2.5, 5.5], [2.5, 14.5], [7.5, 14.5], [7.5, 5.5]])
    return SheetView(name=name, image_size=(40, 30), box=(0, 0, 10, 20), mask=mask,
                     contour=contour, source="sheet.png")


def test_project_holds_views_joints_and_open_layers():
    joints = ViewJoints("front", ("pelvis", "head"), [[5.0, 10.0], [np.nan, np.nan]])
    project = Project(name="hero", views={"front": _view()}, joints={"front": joints},
                      source_images={"front": "sheet.png"})
    assert project.registration is None and project.layers.views() == set()
    assert project.layers.motion is None and not project.layers.frame_drawings
    with pytest.raises(TypeError):
        project.views["side"] = _view("side")  # read-only mappings
    registered = project.with_registration({"iou": {"front": 0.97}})
    assert registered.registration["iou"]["front"] == 0.97 and project.registration is None
    stroke = Stroke.from_points([[1.0, 2.0], [3.0, 4.0]])
    layered = registered.with_layers(strokes={"front": [stroke]}, style="long")
    assert layered.layers.strokes["front"] == (stroke,) and layered.layers.style == "long"
    assert layered.joints["front"] is joints and registered.layers.strokes == {}
    moved = project.with_joints({"front": ViewJoints("front", ("pelvis",), [[1.0, 2.0]])})
    assert moved.joints["front"].get("pelvis").tolist() == [1.0, 2.0]


@pytest.mark.parametrize("kwargs, argument", [
    ({"name": ""}, "name"),
    ({"name": "a/b"}, "name"),
    ({"views": {}}, "views"),
    ({"views": {"side": _view("side")}}, "views"),
    ({"views": {"front": _view("side")}}, "views"),
    ({"joints": {"side": ViewJoints("side", ("pelvis",), [[1.0, 1.0]])}}, "joints"),
    ({"joints": {"front": ViewJoints("side", ("pelvis",), [[1.0, 1.0]])}}, "joints"),
    ({"source_images": {"side": "x.png"}}, "source_images"),
    ({"registration": [1, 2]}, "registration"),
    ({"layers": {"strokes": {}}}, "layers"),
    ({"layers": ProjectLayers(details={"side": [Stroke.from_points([[0, 0], [1, 1]])]})},
     "layers"),
])
def test_bad_projects_are_refused(kwargs, argument):
    args = {"name": "hero", "views": {"front": _view()}} | kwargs
    with pytest.raises(InputError) as err:
        Project(**args)
    assert err.value.argument == argument


def test_layers_are_typed_and_read_only():
    paint = np.zeros((4, 6, 4), np.uint8)
    stroke = Stroke.from_points([[1.0, 2.0], [3.0, 4.0]])
    edit = SkeletonEdit(2, "head", [0.0, 1.6, 0.0])
    layers = ProjectLayers(strokes={"front": [stroke], "side": []}, paint={"front": paint},
                           edits=[edit], motion=MotionReference("walk.bvh", {"head": None}, 3))
    assert dict(layers.strokes) == {"front": (stroke,)}  # views without strokes left out
    assert layers.edits == (edit,) and layers.frame_drawings.redraws == ()
    assert layers.views() == {"front"} and layers.motion.frame == 3
    paint[0, 0] = 255  # the layer holds a copy
    assert not layers.paint["front"].any() and not layers.paint["front"].flags.writeable
    with pytest.raises(TypeError):
        layers.motion.mapping["head"] = "Head"


@pytest.mark.parametrize("kwargs, argument", [
    ({"strokes": {"back": []}}, "strokes"),
    ({"details": {"front": [[[0, 0], [1, 1]]]}}, "details"),
    ({"paint": {"front": np.zeros((4, 6, 3), np.uint8)}}, "paint"),
    ({"paint": {"front": np.zeros((4, 6, 4))}}, "paint"),
    ({"paint": {"colours_front": np.zeros((4, 6, 4), np.uint8)}}, "paint"),
    ({"frame_drawings": {"redraws": []}}, "frame_drawings"),
    ({"edits": [{"frame": 1}]}, "edits"),
    ({"style": 3}, "style"),
    ({"motion": {"bvh": "walk.bvh"}}, "motion"),
])
def test_bad_layers_are_refused(kwargs, argument):
    with pytest.raises(InputError) as err:
        ProjectLayers(**kwargs)
    assert err.value.argument == argument


@pytest.mark.parametrize("args, argument", [
    (("",), "motion.path"),
    (("walk.bvh", {"head": 3}), "motion.mapping"),
    (("walk.bvh", {}, -1), "motion.frame"),
    (("walk.bvh", {}, True), "motion.frame"),
])
def test_bad_motion_references_are_refused(args, argument):
    with pytest.raises(InputError) as err:
        MotionReference(*args)
    assert err.value.argument == argument
