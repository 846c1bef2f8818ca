"""Pose corrections in the preview: a joint dragged at a frame holds from that frame on."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF

from tests.gui.gui_helpers import WALK, drag


def _shown(window):
    results = []
    window.preview.shown.connect(results.append)
    return results


def _frame_image(window, qtbot, results, frame):
    """The preview's plain-lines render of ``frame`` of the current motion (waits for it)."""
    results.clear()
    window.doc.set_frame(frame)
    window.preview.refresh()
    scene = window.preview.scene()

    def drawn():
        return [r for r in results if r.request.frame == frame and r.request.scene is scene]

    qtbot.waitUntil(lambda: bool(drawn()), timeout=30000)
    return drawn()[0].image


def test_dragging_a_joint_in_the_preview_corrects_from_that_frame_on(example, qtbot):
    assert example.files.load_motion(WALK)
    doc, preview = example.doc, example.preview
    results = _shown(example)
    before = {f: _frame_image(example, qtbot, results, f) for f in (5, 20, 10)}
    positions = doc.motion().positions.copy()
    preview.correct.setChecked(True)
    display = preview.display
    assert display.correcting and "left_wrist" in display.handles
    wrist = display.handles["left_wrist"]
    start = display.to_widget(*wrist)
    end = start + QPointF(0, -40)
    drag(display, [(start.x(), start.y()), (start.x(), start.y() - 20), (end.x(), end.y())])
    assert len(doc.edits) == 1 and doc.undo_stack.undoText() == \
        "Correct left wrist at frame 11"
    edit = doc.edits[0]
    assert edit.frame == 10 and edit.joint == "left_wrist"
    target = np.array(display.to_image(end))
    assert np.allclose(edit.position, target)
    # Stored in the project, and the wrist reaches the dragged pixel at frame 10.
    assert doc.snapshot().layers.edits == (edit,)
    edited = doc.motion()
    wrist_index = edited.skeleton.index("left_wrist")
    seen = preview.frame_camera(10).project(edited.positions[10, wrist_index][None])[0]
    assert np.linalg.norm(seen - target) < 1.0
    assert np.allclose(edited.positions[:10], positions[:10])
    assert np.abs(edited.positions[10:, wrist_index] - positions[10:, wrist_index]).max() > 0.05
    after = {f: _frame_image(example, qtbot, results, f) for f in (5, 20, 10)}
    assert np.array_equal(after[5], before[5])
    assert (after[10] != before[10]).any() and (after[20] != before[20]).any()
    example.controls.actions["undo"].trigger()
    assert doc.edits == () and np.allclose(doc.motion().positions, positions)
    assert np.array_equal(_frame_image(example, qtbot, results, 10), before[10])
    example.controls.actions["redo"].trigger()
    assert len(doc.edits) == 1


def test_corrections_survive_save_and_open(example, qtbot, tmp_path):
    from sheetanim.motion._skeleton_edits import SkeletonEdit

    assert example.files.load_motion(WALK)
    doc = example.doc
    doc.add_edit(SkeletonEdit(4, "right_ankle", (250.0, 470.0), example.preview.frame_camera(4)))
    moved = doc.motion().positions.copy()
    assert example.files.save_as(tmp_path / "hero.sheetanim"), example.last_error
    example.files.open_project(tmp_path / "hero.sheetanim")
    qtbot.waitUntil(lambda: not example.jobs, timeout=60000)
    assert len(example.doc.edits) == 1 and example.doc.edits[0].joint == "right_ankle"
    assert np.allclose(example.doc.motion().positions, moved)
