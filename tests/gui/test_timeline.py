"""The timeline's keyboard commands, fps and loop toggle, driven with key events."""

from __future__ import annotations

from PySide6.QtCore import Qt

from tests.gui.gui_helpers import WALK


def _shown_with_walk(window, qtbot):
    """The window shown and active with the bundled walk (33 frames) loaded."""
    assert window.files.load_motion(WALK)
    window.show()
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow, timeout=10000)
    return window.timeline


def test_keys_step_jump_and_play(example, qtbot):
    timeline, doc = _shown_with_walk(example, qtbot), example.doc
    timeline.slider.setFocus()
    for key, frame in ((Qt.Key.Key_Right, 1), (Qt.Key.Key_Period, 2), (Qt.Key.Key_Left, 1),
                       (Qt.Key.Key_Comma, 0), (Qt.Key.Key_Comma, 0), (Qt.Key.Key_End, 32),
                       (Qt.Key.Key_Right, 32), (Qt.Key.Key_Home, 0)):
        qtbot.keyClick(timeline.slider, key)
        assert doc.frame == frame, key
    assert timeline.label.text() == "frame 1 / 33"
    qtbot.keyClick(timeline.slider, Qt.Key.Key_Space)
    assert timeline.play.isChecked() and timeline.timer.isActive()
    qtbot.waitUntil(lambda: doc.frame >= 3, timeout=10000)
    qtbot.keyClick(timeline.slider, Qt.Key.Key_Space)
    assert not timeline.play.isChecked() and not timeline.timer.isActive()
    stopped = doc.frame
    qtbot.wait(200)
    assert doc.frame == stopped
    # A step while playing pauses there.
    qtbot.keyClick(timeline.slider, Qt.Key.Key_Space)
    at = doc.frame
    qtbot.keyClick(timeline.slider, Qt.Key.Key_Left)
    assert not timeline.play.isChecked() and doc.frame == at - 1


def test_space_on_the_sheet_pans_instead_of_playing(example, qtbot):
    timeline = _shown_with_walk(example, qtbot)
    example.canvas.setFocus()
    qtbot.keyPress(example.canvas, Qt.Key.Key_Space)
    assert example.canvas._space and not timeline.play.isChecked()
    qtbot.keyRelease(example.canvas, Qt.Key.Key_Space)
    assert not example.canvas._space


def test_timeline_shows_the_fps_and_plays_once_without_loop(example, qtbot):
    timeline, doc = _shown_with_walk(example, qtbot), example.doc
    assert timeline.fps_label.text() == f"{doc.motion().fps:g} fps"
    assert timeline.loop.isChecked()
    timeline.go_last()
    timeline._step()
    assert doc.frame == 0  # looping wraps
    timeline.loop.setChecked(False)
    doc.set_frame(30)
    timeline.toggle_play()
    qtbot.waitUntil(lambda: not timeline.play.isChecked(), timeout=10000)
    assert doc.frame == 32  # stopped on the last frame
    timeline.toggle_play()  # played again from the start
    assert timeline.play.isChecked() and doc.frame <= 1
    timeline.toggle_play()
