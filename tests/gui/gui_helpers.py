"""Helpers for the GUI tests: example files, windows, synthetic mouse drags."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from pathlib import Path

from PySide6.QtCore import QPointF, QSettings, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication

REPO = Path(__file__).resolve().parents[2]
SHEET = REPO / "examples" / "hero_sheet.png"
JOINTS = REPO / "examples" / "hero_joints.json"
WALK = REPO / "motions" / "walk.bvh"


def make_window(tmp_path: Path, recovery_folder: Path | None = None):
    from sheetanim_gui.app import make_application
    from sheetanim_gui.main_window import MainWindow
    from sheetanim_gui.recovery import Recovery

    make_application()
    window = MainWindow(settings=QSettings(str(tmp_path / "settings.ini"),
                                           QSettings.Format.IniFormat),
                        recovery=Recovery(recovery_folder or tmp_path / "recovery"))
    window.files.ask_unsaved = lambda: "discard"  # a modal question would block the test
    window.show()
    return window


def close_window(window) -> None:
    window.files.ask_unsaved = lambda: "discard"
    window.close()
    QApplication.processEvents()


def drag(widget, points, button=Qt.MouseButton.LeftButton) -> None:
    """Press at the first widget point, move through the others, release at the last."""
    points = [QPointF(*p) for p in points]

    def send(kind, p, buttons):
        event = QMouseEvent(kind, p, widget.mapToGlobal(p), button, buttons,
                            Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(widget, event)

    send(QMouseEvent.Type.MouseButtonPress, points[0], button)
    for p in points[1:]:
        event = QMouseEvent(QMouseEvent.Type.MouseMove, p, widget.mapToGlobal(p),
                            Qt.MouseButton.NoButton, button, Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(widget, event)
    send(QMouseEvent.Type.MouseButtonRelease, points[-1], Qt.MouseButton.NoButton)


def widget_point(canvas, scene_xy):
    """Viewport pixel of a scene point."""
    p = canvas.mapFromScene(QPointF(*scene_xy))
    return (p.x(), p.y())
