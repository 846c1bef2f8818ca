"""Drawing over generated frames in the preview: the pen redraws one frame's strokes, the
detail pen adds a detail shown in every frame; the preview shows the sheet's colours."""

from __future__ import annotations

import numpy as np

from tests.gui.gui_helpers import drag

FRAME = 10


def _layers(window, qtbot, frame):
    """The pipeline layers the preview drew ``frame`` with, for the document as it is now
    (its final frame: styled, not the draft shown while the strokes are drawn)."""
    preview = window.preview
    results = []
    preview.shown.connect(results.append)
    try:
        window.doc.set_frame(frame)
        preview.refresh()
        source = preview.source()

        def drawn():
            return [r for r in results if r.request.frame == frame
                    and r.request.source is source and r.layers is not None and not r.draft]

        qtbot.waitUntil(lambda: bool(drawn()), timeout=60000)
        return drawn()[-1]
    finally:
        preview.shown.disconnect(results.append)


def _draw(window, qtbot, points, count):
    display = window.preview.display
    drag(display, [(p.x(), p.y()) for p in (display.to_widget(x, y) for x, y in points)])
    qtbot.waitUntil(lambda: count() == 1 and window.preview.binding == 0, timeout=30000)
    assert window.last_error is None, window.last_error


def test_a_stroke_redrawn_over_a_frame_replaces_that_frame_s_lines(registered, qtbot):
    doc = registered.doc
    before = {f: _layers(registered, qtbot, f).layers for f in (FRAME - 1, FRAME + 1, FRAME)}
    curve = max(before[FRAME].geometry.curves, key=lambda c: len(c.points))
    # A stroke beside the frame's longest curve, where no line is drawn yet.
    points = curve.points[: len(curve.points) // 2][::3] + (6.0, 0.0)
    px = np.floor(points).astype(int)
    assert (before[FRAME].lines[px[:, 1], px[:, 0], 3] > 0).mean() < 0.3
    registered.controls.set_tool("pen")
    assert registered.preview.display.draw_tool == "pen"
    _draw(registered, qtbot, points, lambda: len(doc.frame_drawings.redraws))
    redraw = doc.frame_drawings.redraws[0]
    assert redraw.frame == FRAME and redraw.bones.tolist() == [curve.bone]
    assert doc.undo_stack.undoText() == f"Redraw strokes at frame {FRAME + 1}"
    assert doc.snapshot().layers.frame_drawings.redraws == (redraw,)
    after = _layers(registered, qtbot, FRAME)
    assert (after.layers.lines[px[:, 1], px[:, 0], 3] > 0).mean() > 0.8
    assert "redrawn" in registered.preview.display.caption
    assert registered.preview.clear_redraws.isEnabled()
    for f in (FRAME - 1, FRAME + 1):
        assert np.array_equal(_layers(registered, qtbot, f).layers.lines, before[f].lines)
    registered.controls.actions["undo"].trigger()
    assert not doc.frame_drawings.redraws
    again = _layers(registered, qtbot, FRAME).layers
    assert np.array_equal(again.lines, before[FRAME].lines)


def test_a_detail_drawn_on_a_frame_shows_in_other_frames(registered, qtbot):
    doc = registered.doc
    # The example's own details so far: the inner lines of its line art (mouth, seams).
    later = _layers(registered, qtbot, FRAME + 8).layers
    shown = _layers(registered, qtbot, FRAME).layers  # drawn on from here
    before = {FRAME: shown.details, FRAME + 8: later.details}
    ys, xs = np.nonzero(shown.geometry.buffers.mask)
    chest = np.array([np.median(xs), ys.min() + 0.42 * (ys.max() - ys.min())])
    points = chest + np.array([[-8.0, 0.0], [-3.0, 3.0], [3.0, 3.0], [8.0, 0.0]])
    registered.controls.set_tool("detail")
    _draw(registered, qtbot, points, lambda: len(doc.frame_drawings.details))
    assert doc.frame_drawings.details[0].frame == FRAME
    assert doc.undo_stack.undoText() == f"Draw detail at frame {FRAME + 1}"
    for frame in (FRAME, FRAME + 8):
        details = _layers(registered, qtbot, frame).layers.details
        drawn = (details[..., 3] > 0).sum() - (0 if before[frame] is None
                                               else (before[frame][..., 3] > 0).sum())
        assert drawn > 20, frame


def test_the_preview_shows_the_sheet_colours(registered, qtbot):
    result = _layers(registered, qtbot, 3)
    mask = result.layers.geometry.buffers.mask
    rgb = result.image.astype(int)
    chroma = rgb.max(axis=-1) - rgb.min(axis=-1)
    assert (chroma[mask] > 40).sum() > 2000  # coloured, not grey lines on white
    pixmap = registered.preview.display.image
    assert pixmap is not None and pixmap.pixelColor(0, 0).getRgb()[:3] == (255, 255, 255)
