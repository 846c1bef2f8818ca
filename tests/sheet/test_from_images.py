"""A model sheet traced from its image files, as ``sheetanim init`` and New Project do."""

import json

import numpy as np
import pytest
from PIL import Image

from sheetanim.errors import InputError
from sheetanim.io.sheet_image import read_sheet_image
from sheetanim.sheet import (
    SheetView,
    place_joints,
    read_source_images,
    trace_sheet_images,
    trace_views,
)
from tests.sheet.test_tracing import blank_sheet, draw_figure

#: Every joint a joints file must give for the figure of :func:`front_side_sheet`.
FRONT_JOINTS = {
    "pelvis": [250, 250], "chest": [250, 170], "head": [250, 86],
    "left_shoulder": [290, 140], "right_shoulder": [210, 140],
    "left_elbow": [335, 145], "right_elbow": [165, 145],
    "left_wrist": [380, 150], "right_wrist": [120, 150],
    "left_hip": [280, 280], "right_hip": [220, 280],
    "left_knee": [280, 340], "right_knee": [220, 340],
    "left_ankle": [280, 400], "right_ankle": [220, 400]}


def _save(path, image):
    Image.fromarray(image).save(path)
    return path


def front_side_sheet(tmp_path):
    image = blank_sheet(900, 480)
    draw_figure(image, 250, 40, 380, thickness=4)
    draw_figure(image, 680, 40, 380, side=True, thickness=4)
    return _save(tmp_path / "sheet.png", image)


def test_one_image_traces_both_views_and_places_every_joint(tmp_path):
    path = front_side_sheet(tmp_path)
    joints = tmp_path / "joints.json"
    joints.write_text(json.dumps({"front": FRONT_JOINTS}))
    sheet = trace_sheet_images(path, joints=joints)

    expected = trace_views(read_sheet_image(path), source=str(path))
    assert list(sheet.views) == ["front", "side"]
    for name, view in sheet.views.items():
        assert isinstance(view, SheetView)
        assert np.array_equal(view.box, expected[name].box)
        assert np.array_equal(view.contour, expected[name].contour)
        assert np.isfinite(sheet.joints[name].positions).all()
    assert sheet.source_images == {"front": str(path), "side": str(path)}
    assert sheet.joints["front"].get("left_wrist").tolist() == [380.0, 150.0]  # the file's
    # The side view, absent from the file, is placed from its mask and the front's joints.
    assert np.array_equal(sheet.joints["side"].positions,
                          place_joints(sheet.views["side"], front=sheet.joints["front"]).positions)
    assert all(w.startswith(("front view: ", "side view: ")) for w in sheet.warnings)


def test_two_images_with_a_box_each_view_from_its_own_image(tmp_path):
    front, side = blank_sheet(), blank_sheet(900, 480)
    draw_figure(front, 250, 40, 380)
    draw_figure(side, 680, 40, 380, side=True)
    draw_figure(side, 250, 40, 380)  # another character, left out by the box
    f, s = _save(tmp_path / "f.png", front), _save(tmp_path / "s.png", side)
    sheet = trace_sheet_images(f, s, boxes={"side": (500, 0, 900, 480)})
    assert tuple(sheet.views["side"].box) == (500, 0, 900, 480)
    assert sheet.source_images == {"front": str(f), "side": str(s)}
    assert sheet.views["side"].source == str(s)

    images = read_source_images(sheet.views, sheet.source_images)
    assert [i.views for i in images] == [("front",), ("side",)]
    assert [i.path for i in images] == [str(f.resolve()), str(s.resolve())]
    assert np.array_equal(images[1].pixels, read_sheet_image(s))
    assert not images[1].pixels.flags.writeable


def test_read_source_images_reads_a_shared_file_once_and_falls_back_to_the_view_source(
        tmp_path):
    path = front_side_sheet(tmp_path)
    sheet = trace_sheet_images(path)
    (image,) = read_source_images(sheet.views)  # each view's own source
    assert image.views == ("front", "side") and image.pixels.shape == (480, 900, 4)

    views = {"front": trace_views(read_sheet_image(path), views=None)["front"]}  # no source
    with pytest.raises(InputError, match="front view has no source image"):
        read_source_images(views, {})


def test_bad_boxes_and_joints_of_a_missing_view_are_refused(tmp_path):
    front = blank_sheet()
    draw_figure(front, 250, 40, 380)
    path = _save(tmp_path / "front.png", front)
    with pytest.raises(InputError, match="front view too") as err:
        trace_sheet_images(path, boxes={"side": (0, 0, 100, 100)})
    assert err.value.argument == "boxes"

    joints = tmp_path / "joints.json"
    joints.write_text(json.dumps({"front": {}, "side": {}}))
    with pytest.raises(InputError):  # required joints missing: the reader says so
        trace_sheet_images(path, joints=joints)
    joints.write_text(json.dumps({"front": FRONT_JOINTS, "side": FRONT_JOINTS}))
    with pytest.raises(InputError, match="side view, which the sheet does not have"):
        trace_sheet_images(path, joints=joints)
