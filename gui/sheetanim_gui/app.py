"""``sheetanim-gui [PATH] [--screenshot OUT.png [--project P] [--frame N]] [--version]``."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path

from sheetanim import __version__

STYLE_SHEET = """
QMainWindow { background: #eceef1; }
QToolBar { background: #f6f7f9; border: none; spacing: 4px; padding: 3px; }
QToolBar#toolsToolbar { border-right: 1px solid #d4d7dc; }
QToolBar#toolsToolbar QToolButton { min-width: 52px; padding: 3px; }
QToolButton:checked { background: #d6e4fb; border: 1px solid #8fb2ee; border-radius: 4px; }
QDockWidget::title { background: #e2e5e9; padding: 4px 6px; font-weight: bold; }
QLabel#panelTitle { font-weight: bold; color: #444a55; padding: 2px; }
QLabel#hint { color: #555c66; }
QStatusBar { background: #f6f7f9; border-top: 1px solid #d4d7dc; }
"""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sheetanim-gui", description="sheetanim's desktop "
                                "application: model sheet, skeleton, strokes, preview, export")
    p.add_argument("path", nargs="?", type=Path,
                   help="a NAME.sheetanim project or a model sheet image to open")
    p.add_argument("--project", type=Path, help="project to open (same as PATH)")
    p.add_argument("--frame", type=int, default=None, help="frame to show, 1-based")
    p.add_argument("--motion", type=Path, help="BVH motion to load after opening")
    p.add_argument("--screenshot", type=Path, metavar="OUT.png",
                   help="open the window offscreen, save a screenshot of it and exit")
    p.add_argument("--version", action="version", version=f"sheetanim-gui {__version__}")
    return p


def _wait(app, condition, seconds: float) -> bool:
    end = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > end:
            return False
        app.processEvents()
        time.sleep(0.01)
    return True


def make_application(argv: list[str] | None = None):
    """The QApplication with sheetanim's look (Fusion, light, tidy toolbars)."""
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication(argv or [sys.argv[0]])
    app.setApplicationName("sheetanim")
    app.setOrganizationName("sheetanim")
    app.setStyle("Fusion")
    app.setStyleSheet(STYLE_SHEET)
    return app


def main(argv: list[str] | None = None) -> int:
    """Run the application (or, with ``--screenshot``, save one); the exit status."""
    args = _parser().parse_args(argv)
    if args.screenshot is not None:
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    app = make_application()
    from sheetanim_gui.main_window import MainWindow
    from sheetanim_gui.recovery import Recovery

    screenshot = args.screenshot is not None
    recovery = Recovery(Path(tempfile.mkdtemp(prefix="sheetanim-gui-"))) if screenshot else None
    window = MainWindow(recovery=recovery)

    def excepthook(kind, value, tb) -> None:  # a bug in a slot: a dialog, not a dead window
        traceback.print_exception(kind, value, tb)
        window.show_error("Unexpected error", f"{kind.__name__}: {value}")

    sys.excepthook = excepthook
    window.show()
    target = args.project or args.path
    if target is not None:
        if target.suffix.lower() in (".png", ".jpg", ".jpeg"):
            window.files.new_from_sheet(target)
        else:
            window.files.open_project(target)
        if screenshot and not _wait(app, lambda: window.doc.is_open or window.last_error, 120):
            print("sheetanim-gui: timed out opening the project", file=sys.stderr)
            return 1
    elif not screenshot:
        window.files.offer_recovery()
    if screenshot:
        _wait(app, lambda: not window.jobs, 60)
    if args.motion is not None and window.doc.is_open:
        window.files.load_motion(args.motion)
    if args.frame is not None:
        window.doc.set_frame(args.frame - 1)
    if screenshot:
        if window.last_error:
            print(f"sheetanim-gui: {window.last_error[0]}: {window.last_error[1]}",
                  file=sys.stderr)
            return 1
        if window.preview.scene() is not None:
            shown = []
            window.preview.shown.connect(shown.append)
            window.preview.refresh()
            _wait(app, lambda: any(not r.draft for r in shown), 60)  # strokes, not a draft
        app.processEvents()
        ok = window.grab().save(str(args.screenshot))
        window.close()
        print(f"{args.screenshot}" if ok else "sheetanim-gui: could not save the screenshot")
        return 0 if ok else 1
    return app.exec()
