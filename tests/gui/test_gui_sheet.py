"""Main window on the example sheet: skeleton, joint drags with undo, registration, errors."""

from __future__ import annotations

import numpy as np

from sheetanim.skeleton import CANONICAL_JOINTS
from tests.gui.gui_helpers import SHEET, drag, widget_point


def test_example_sheet_opens_with_the_skeleton_on_both_views(example):
    doc = example.doc
    assert list(doc.project.views) == ["front", "side"]
    assert len(doc.sheets) == 1 and doc.sheets[0].views == ("front", "side")
    for view in ("front", "side"):
        joints = example.canvas._joint_items[view]
        assert set(joints) == set(CANONICAL_JOINTS)
        # Handles sit on the joints file's positions (front: as given).
        p = doc.joints[view].get("left_elbow")
        assert abs(joints["left_elbow"].pos().x() - p[0]) < 1e-6
    given = doc.project.joints["front"].get("left_elbow")
    assert np.allclose(doc.joints["front"].get("left_elbow"), given)
    # left blue, right red, centre green
    items = example.canvas._joint_items["front"]
    assert items["left_wrist"].brush().color().blue() > 200
    assert items["right_wrist"].brush().color().red() > 200
    assert items["pelvis"].brush().color().green() > 150
    assert not example.files.is_modified


def test_dragging_a_joint_is_one_undoable_action(example, qtbot):
    doc, canvas = example.doc, example.canvas
    start = doc.joints["front"].get("left_elbow").copy()
    a = widget_point(canvas, start)
    b = widget_point(canvas, start + (30, 20))
    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    drag(canvas.viewport(), [a, mid, b])
    moved = doc.joints["front"].get("left_elbow")
    scale = canvas.transform().m11()
    assert np.allclose(moved, start + (30, 20), atol=1.5 / scale)
    assert doc.undo_stack.count() == 1 and example.files.is_modified
    assert "left elbow" in doc.undo_stack.undoText()
    # Bones follow the joint.
    line = next(ln for ln, p, c in canvas._bone_items["front"] if c == "left_elbow")
    assert abs(line.line().p2().x() - moved[0]) < 1e-6
    example.controls.actions["undo"].trigger()
    assert np.allclose(doc.joints["front"].get("left_elbow"), start)
    assert abs(canvas._joint_items["front"]["left_elbow"].pos().x() - start[0]) < 1e-6
    assert not example.files.is_modified
    example.controls.actions["redo"].trigger()
    assert np.allclose(doc.joints["front"].get("left_elbow"), moved)


def test_register_shows_the_mesh_outline_and_iou(example, qtbot):
    example.register()
    qtbot.waitUntil(lambda: not example.jobs, timeout=120000)
    assert example.last_error is None
    reg = example.doc.registration
    assert reg is not None and reg.iou()["front"] > 0.9
    assert "IoU front 0.9" in example.controls.iou_label.text()
    outline = max(reg.outlines["front"], key=len)
    # The outline hugs the drawn figure: its box is close to the traced view's contour box.
    contour = example.doc.project.views["front"].contour
    assert np.abs(outline.min(0) - contour.min(0)).max() < 25
    assert np.abs(outline.max(0) - contour.max(0)).max() < 25
    assert len(example.canvas.layers["mesh"].childItems()) == 2
    example.controls.actions["undo"].trigger()
    assert example.doc.registration is None
    assert not example.canvas.layers["mesh"].childItems()
    assert example.controls.iou_label.text() == "Not registered"


def test_errors_are_dialogs_and_the_window_stays(window, qtbot, tmp_path):
    (tmp_path / "notes.sheetanim").mkdir()
    window.files.open_project(tmp_path / "notes.sheetanim")
    qtbot.waitUntil(lambda: window.last_error is not None, timeout=30000)
    title, message = window.last_error
    assert title == "Cannot open the project" and "project.json" in message
    assert "Traceback" not in message and window.isVisible()
    window.last_error = None
    window.files.new_from_sheet(tmp_path / "missing.png")
    qtbot.waitUntil(lambda: window.last_error is not None, timeout=30000)
    assert "no such file" in window.last_error[1]
    assert window.isVisible() and not window.doc.is_open


def test_bad_motion_file_is_a_dialog(example, tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT hips\n{\n")
    assert not example.files.load_motion(bad)
    assert example.last_error[0] == "Cannot use this motion"
    assert str(bad) in example.last_error[1] and example.doc.motion_state is None


def test_closing_with_unsaved_changes_asks(example):
    doc = example.doc
    doc.move_joint("front", "head", doc.joints["front"].get("head") + 5)
    asked = []
    example.files.ask_unsaved = lambda: asked.append(1) or "cancel"
    example.close()
    assert asked and example.isVisible()


def test_layer_visibility_toggles(example):
    layers = example.controls.layer_list
    items = {layers.item(i).data(256): layers.item(i) for i in range(layers.count())}
    from PySide6.QtCore import Qt

    items["skeleton"].setCheckState(Qt.CheckState.Unchecked)
    assert not example.canvas.layers["skeleton"].isVisible()
    items["skeleton"].setCheckState(Qt.CheckState.Checked)
    assert example.canvas.layers["skeleton"].isVisible()
    assert SHEET.is_file()


def test_joints_placed_unsure_of_are_ringed_until_moved(window, qtbot, tmp_path):
    import cv2

    from sheetanim.sheet import unsure_joints

    # A figure with its arms drawn against the body: its arm joints are placed unsure of.
    image = np.full((500, 300, 3), 255, np.uint8)
    cv2.circle(image, (150, 60), 40, (0, 0, 0), -1)
    cv2.ellipse(image, (150, 210), (60, 110), 0, 0, 360, (0, 0, 0), -1)
    cv2.rectangle(image, (105, 300), (140, 480), (0, 0, 0), -1)
    cv2.rectangle(image, (160, 300), (195, 480), (0, 0, 0), -1)
    path = tmp_path / "armless.png"
    cv2.imwrite(str(path), image)
    window.files.new_from_sheet(path)
    qtbot.waitUntil(lambda: window.doc.is_open or window.last_error, timeout=60000)
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)
    doc, canvas = window.doc, window.canvas
    items = canvas._joint_items["front"]
    unsure = set(unsure_joints(doc.joints["front"]))
    assert "left_wrist" in unsure
    assert {n for n, item in items.items() if item.ring.isVisible()} == unsure
    assert "unsure" in items["left_wrist"].toolTip()
    start = doc.joints["front"].get("left_wrist").copy()
    drag(canvas.viewport(), [widget_point(canvas, start), widget_point(canvas, start + (20, 0))])
    assert not items["left_wrist"].ring.isVisible()
    assert items["right_wrist"].ring.isVisible() == ("right_wrist" in unsure)
