"""Drawing on the sheet: pen strokes (mouse and tablet), eraser, brush, fill, picker; saved
into the project."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, Qt
from PySide6.QtGui import QPointingDevice, QTabletEvent
from PySide6.QtWidgets import QApplication

from sheetanim.io.project_file import load_project
from sheetanim.strokes._capture import capture_strokes
from tests.gui.gui_helpers import drag, widget_point


def _contour_run(doc, view="front", start=0, count=40):
    contour = doc.project.views[view].contour
    idx = np.linspace(start, start + len(contour) // 8, count).astype(int) % len(contour)
    return contour[idx]


def test_pen_stroke_is_stored_captured_saved_and_undone(example, tmp_path):
    doc, canvas = example.doc, example.canvas
    example.controls.set_tool("pen")
    run = _contour_run(doc)
    drag(canvas.viewport(), [widget_point(canvas, p) for p in run])
    strokes = doc.view_strokes("strokes", "front")
    assert len(strokes) == 1 and doc.undo_stack.undoText() == "Draw stroke"
    stroke = strokes[0]
    scale = canvas.transform().m11()
    assert np.abs(stroke.points[0] - run[0]).max() < 1.5 / scale
    assert np.allclose(stroke.pressure, 1.0) and stroke.width == canvas.pen_width
    # Drawn along the outline it is a style stroke, not a detail.
    style = capture_strokes(strokes, doc.project.views["front"].contour)
    assert len(style.strokes) == 1 and not style.details
    assert len(canvas._stroke_items[("strokes", "front")]) == 1
    assert example.files.save_as(tmp_path / "hero.sheetanim")
    saved = load_project(tmp_path / "hero.sheetanim").layers.strokes["front"]
    assert len(saved) == 1 and np.allclose(saved[0].points, stroke.points, atol=1e-3)
    example.controls.actions["undo"].trigger()
    assert doc.view_strokes("strokes", "front") == []
    assert canvas._stroke_items[("strokes", "front")] == []


def test_detail_pen_and_side_view_strokes(example):
    doc, canvas = example.doc, example.canvas
    example.controls.set_tool("detail")
    x0, y0, x1, y1 = doc.project.views["side"].box
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    drag(canvas.viewport(), [widget_point(canvas, centre + (d, 0)) for d in range(0, 30, 3)])
    assert len(doc.view_strokes("details", "side")) == 1
    assert doc.view_strokes("details", "front") == []


def test_tablet_pressure_reaches_the_stroke(example):
    doc, canvas = example.doc, example.canvas
    example.controls.set_tool("pen")
    device = QPointingDevice.primaryPointingDevice()
    run = _contour_run(doc, count=12)
    pressures = np.linspace(0.2, 0.9, len(run))
    kinds = ([QTabletEvent.Type.TabletPress] + [QTabletEvent.Type.TabletMove] * (len(run) - 2)
             + [QTabletEvent.Type.TabletRelease])
    for kind, p, pressure in zip(kinds, run, pressures, strict=True):
        pos = QPointF(*widget_point(canvas, p))
        event = QTabletEvent(kind, device, pos, canvas.viewport().mapToGlobal(pos), pressure,
                             0.0, 0.0, 0.0, 0.0, 0.0, Qt.KeyboardModifier.NoModifier,
                             Qt.MouseButton.LeftButton, Qt.MouseButton.LeftButton)
        canvas.tabletEvent(event)
    stroke = doc.view_strokes("strokes", "front")[-1]
    assert stroke.pressure.min() < 0.3 and stroke.pressure.max() > 0.8
    assert np.all(np.diff(stroke.pressure) >= 0)


def test_fill_brush_picker_and_eraser_paint_the_colour_layer(example, tmp_path):
    doc, canvas = example.doc, example.canvas
    layer = doc.colours["front"]
    front = doc.project.views["front"]
    joints = doc.joints["front"]
    shirt = (joints.get("chest") + joints.get("spine")) / 2 + (12, 0)  # on the shirt
    example.controls.set_tool("fill")
    canvas.paint_colour.setRgb(20, 160, 90)
    drag(canvas.viewport(), [widget_point(canvas, shirt)])
    x, y = shirt.astype(int)
    assert tuple(layer[y, x]) == (20, 160, 90, 255)
    filled = int((layer[..., 3] > 0).sum())
    # The shirt only: bounded by the drawing's lines, well inside the figure.
    assert 2000 < filled < 0.5 * front.mask.sum()
    assert doc.undo_stack.undoText() == "Fill"

    example.controls.set_tool("picker")
    example.controls.set_paint_colour(example.canvas.paint_colour.fromRgb(0, 0, 0))
    drag(canvas.viewport(), [widget_point(canvas, shirt)])
    assert canvas.paint_colour.getRgb()[:3] == (20, 160, 90)

    example.controls.set_tool("brush")
    canvas.paint_colour.setRgb(230, 40, 40)
    head = joints.get("head")
    drag(canvas.viewport(), [widget_point(canvas, head + (d, 0)) for d in range(-10, 11, 2)])
    hx, hy = head.astype(int)
    assert tuple(layer[hy, hx]) == (230, 40, 40, 255)

    assert example.files.save_as(tmp_path / "painted.sheetanim")
    assert (tmp_path / "painted.sheetanim" / "paint" / "front.png").is_file()
    loaded = load_project(tmp_path / "painted.sheetanim").layers.paint["front"]
    assert np.array_equal(loaded, layer)

    example.controls.set_tool("eraser")
    drag(canvas.viewport(), [widget_point(canvas, head + (d, 0)) for d in range(-4, 5, 2)])
    assert layer[hy, hx, 3] == 0
    example.controls.actions["undo"].trigger()  # eraser
    example.controls.actions["undo"].trigger()  # brush
    assert layer[hy, hx, 3] == 0 and tuple(layer[y, x]) == (20, 160, 90, 255)
    example.controls.actions["undo"].trigger()  # fill
    assert not layer[..., 3].any()


def test_eraser_removes_strokes_it_touches(example):
    doc, canvas = example.doc, example.canvas
    example.controls.set_tool("pen")
    run = _contour_run(doc)
    drag(canvas.viewport(), [widget_point(canvas, p) for p in run])
    example.controls.set_tool("eraser")
    drag(canvas.viewport(), [widget_point(canvas, run[len(run) // 2])])
    assert doc.view_strokes("strokes", "front") == []
    example.controls.actions["undo"].trigger()
    assert len(doc.view_strokes("strokes", "front")) == 1
    QApplication.processEvents()
