import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.project import Project
from sheetanim.sheet._views import SheetView, ViewJoints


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
    assert project.registration is None and project.extras == {}
    with pytest.raises(TypeError):
        project.views["side"] = _view("side")  # read-only mappings
    registered = project.with_registration({"iou": {"front": 0.97}})
    assert registered.registration["iou"]["front"] == 0.97 and project.registration is None
    layered = registered.with_extras(strokes={"front": []})
    assert layered.extras == {"strokes": {"front": []}} and layered.joints["front"] is joints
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
])
def test_bad_projects_are_refused(kwargs, argument):
    args = {"name": "hero", "views": {"front": _view()}} | kwargs
    with pytest.raises(InputError) as err:
        Project(**args)
    assert err.value.argument == argument
