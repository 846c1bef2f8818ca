"""The main window.

Menus, toolbars, the sheet canvas beside the preview, the Layers and Motion panels, the timeline and
the status bar. Every error ends in a dialog.
"""

from __future__ import annotations

import gc
from pathlib import Path

from PySide6.QtCore import QSettings, Qt
from PySide6.QtWidgets import (
    QMainWindow,
    QMessageBox,
    QSplitter,
)

from sheetanim.blas_threads import one_blas_thread
from sheetanim_gui.document import Document
from sheetanim_gui.export import ExportSource, document_source
from sheetanim_gui.export_dialog import ExportDialog
from sheetanim_gui.jobs import Job, error_message
from sheetanim_gui.key_pose_panel import KeyPosePanel
from sheetanim_gui.motion_panel import MotionPanel
from sheetanim_gui.preview import PreviewPanel
from sheetanim_gui.recovery import AUTOSAVE_SECONDS, Recovery
from sheetanim_gui.sheet_canvas import SheetCanvas
from sheetanim_gui.timeline import Timeline
from sheetanim_gui.window_files import MAX_RECENT, FileActions
from sheetanim_gui.window_layout import LAYER_LABELS, STYLE_LABELS, TOOL_LABELS, WindowLayout

__all__ = ["LAYER_LABELS", "MAX_RECENT", "STYLE_LABELS", "TOOL_LABELS", "MainWindow"]


class MainWindow(QMainWindow):
    """The application window around one :class:`Document`.

    Its controls are :attr:`controls` (a :class:`WindowLayout`: actions, menus, toolbars, docks,
    status bar, tool and paint settings), its file handling :attr:`files` (a
    :class:`FileActions`: new, open, save, recent files, motions, autosave and recovery).
    """

    def __init__(self, settings: QSettings | None = None, recovery: Recovery | None = None,
                 autosave_seconds: float = AUTOSAVE_SECONDS) -> None:
        super().__init__()
        # The preview's two threads and the background jobs all run numpy at once.
        one_blas_thread()
        # What is loaded by now (Qt, numpy, scipy, numba: ~200k objects) lives as long as the
        # window: kept out of the cycle collector, whose full passes over it took 50-90 ms,
        # the slowest preview frames.
        gc.collect()
        gc.freeze()
        self.doc = Document(self)
        self.jobs: set[Job] = set()
        self.last_error: tuple[str, str] | None = None
        self._dialogs: list = []
        self.export_dialog: ExportDialog | None = None
        self.setWindowTitle("sheetanim")
        self.setAcceptDrops(True)
        self.resize(1440, 900)

        self.canvas = SheetCanvas(self.doc)
        self.preview = PreviewPanel(self.doc)
        split = QSplitter(Qt.Orientation.Horizontal)
        split.addWidget(self.canvas)
        split.addWidget(self.preview)
        # About even: the preview's square frame then fills its panel's height.
        split.setStretchFactor(0, 1)
        split.setStretchFactor(1, 1)
        split.setSizes([540, 560])
        self.setCentralWidget(split)
        self.files = FileActions(self, settings or QSettings("sheetanim", "sheetanim-gui"),
                                 recovery or Recovery(), autosave_seconds)
        self.motion_panel = MotionPanel(self.doc)
        self.motion_panel.loadRequested.connect(self.files.choose_motion)
        self.motion_panel.error.connect(self.show_error)
        self.timeline = Timeline(self.doc)
        self.key_poses = KeyPosePanel(self.doc)
        self.key_poses.error.connect(self.show_error)
        self.key_poses.status.connect(lambda text: self.statusBar().showMessage(text, 5000))
        self.preview.add_stage(self.key_poses.stage)
        self.controls = WindowLayout(self, self.files)

        self.canvas.status.connect(lambda text: self.statusBar().showMessage(text, 3000))
        self.preview.status.connect(lambda text: self.statusBar().showMessage(text, 5000))
        self.preview.error.connect(self.show_error)
        self.canvas.colourPicked.connect(self.controls.set_paint_colour)
        self.doc.undo_stack.cleanChanged.connect(self.update_title)
        self.doc.pathChanged.connect(self.update_title)
        self.doc.projectChanged.connect(self._project_opened)
        self.doc.registrationChanged.connect(self._show_iou)
        self.doc.styleChanged.connect(self.controls.show_style)
        self._project_opened()

    # ------------------------------------------------------------------ state display

    def update_title(self, *_) -> None:
        """Name the open project in the title, marked when it holds unsaved changes."""
        name = "untitled" if not self.doc.is_open else (
            self.doc.path.name if self.doc.path else f"{self.doc.project.name} (unsaved)")
        self.setWindowTitle(f"{name}[*] — sheetanim")
        self.setWindowModified(self.files.is_modified)

    def _project_opened(self) -> None:
        has = self.doc.is_open
        for name in ("save", "save_as", "register", "motion", "export"):
            self.controls.actions[name].setEnabled(has)
        self.controls.show_style(self.doc.style)
        self._show_iou()
        self.update_title()
        reg = self.doc.registration
        if reg is not None and reg.outlines is None:
            views = dict(self.doc.project.views)
            from sheetanim_gui.mesh_outline import outline_registration

            self.run_job("Outlining the mesh", lambda c: outline_registration(reg, views),
                         self._outlines_ready(reg))

    def _outlines_ready(self, reg):
        def done(outlines) -> None:
            if self.doc.registration is reg:
                self.doc.set_outlines(outlines)
        return done

    def _show_iou(self) -> None:
        self.controls.show_iou(self.doc.registration)

    # ------------------------------------------------------------------ errors and jobs

    def show_error(self, title: str, message: str) -> None:
        """A window-modal error dialog (never blocks the event loop)."""
        self.last_error = (title, message)
        box = QMessageBox(QMessageBox.Icon.Warning, title, message,
                          QMessageBox.StandardButton.Ok, self)
        box.setWindowModality(Qt.WindowModality.WindowModal)
        box.finished.connect(lambda _: self._dialogs.remove(box))
        self._dialogs.append(box)
        box.open()

    def guarded(self, title: str, action) -> bool:
        """Run ``action()``; a failure becomes an error dialog. True when it succeeded."""
        try:
            action()
        except Exception as error:  # every error is a dialog, never a closed window
            self.show_error(title, error_message(error))
            return False
        return True

    def run_job(self, what: str, function, done, failed_title: str | None = None) -> Job:
        """Run ``function(control)`` in the background; ``done(result)`` on this thread."""
        job = Job(function)
        self.jobs.add(job)
        self.controls.show_busy(what)

        def finish(result) -> None:
            self._end(job)
            self.guarded(failed_title or f"{what} failed", lambda: done(result))

        def fail(message: str) -> None:
            self._end(job)
            self.show_error(failed_title or f"{what} failed", message)

        job.signals.finished.connect(finish)
        job.signals.failed.connect(fail)
        job.signals.cancelled.connect(lambda: self._end(job))
        return job.start()

    def _end(self, job: Job) -> None:
        self.jobs.discard(job)
        if not self.jobs:
            self.controls.show_idle()

    # ------------------------------------------------------------------ character, export

    def register(self) -> Job | None:
        """Register the template to the sheet in the background; shows the outline and IoU."""
        if not self.doc.is_open:
            return None
        from sheetanim_gui.mesh_outline import register_views

        views, joints = dict(self.doc.project.views), dict(self.doc.joints)
        self.controls.actions["register"].setEnabled(False)

        def done(state) -> None:
            self.controls.actions["register"].setEnabled(True)
            self.doc.set_registration(state)
            self.statusBar().showMessage(
                f"Registered in {state.record.get('seconds', 0):.1f} s", 6000)

        job = self.run_job("Registering", lambda c: register_views(views, joints), done,
                           "Registration failed")
        job.signals.failed.connect(
            lambda _: self.controls.actions["register"].setEnabled(True))
        return job

    def export_source(self) -> ExportSource:
        """The document's state for an export.

        A snapshot, the corrected motion and the sheet with its painted colours.
        """
        return document_source(self.doc)

    def open_export(self) -> ExportDialog | None:
        """Open the export dialog; None when there is nothing to export yet."""
        scene = self.preview.scene()
        if scene is None:
            self.show_error("Nothing to export", "Load a motion first (File > Load Motion).")
            return None
        if self.doc.registration is None:
            self.show_error("Register the character first",
                            "Exported frames draw the registered mesh with the sheet's colours "
                            "and details: choose Character > Register Mesh (Ctrl+R), then "
                            "export.")
            return None
        folder = (self.doc.path.parent if self.doc.path else Path.cwd()) / \
            f"{self.doc.project.name}_frames"
        dialog = ExportDialog(self.export_source, scene.motion.frames, scene.motion.fps,
                              folder, float(self.preview.azimuth.value()),
                              self.preview.styled.isChecked(), self)
        dialog.error.connect(self.show_error)
        dialog.exported.connect(lambda files: self.statusBar().showMessage(
            f"Exported {len(files)} files to {dialog.settings().folder}", 8000))
        self.export_dialog = dialog
        dialog.open()
        return dialog

    def closeEvent(self, event) -> None:
        """Close unless the user keeps unsaved changes; stop autosave and the preview."""
        if not self.files.close():
            event.ignore()
            return
        self.preview.shutdown()
        event.accept()

    def dragEnterEvent(self, event) -> None:
        """Accept drags of sheet images, projects and BVH files."""
        self.files.drag_enter(event)

    def dropEvent(self, event) -> None:
        """Open what was dropped: a motion, a project or sheet images."""
        self.files.drop(event)

    def show_about(self) -> None:
        """The About box."""
        QMessageBox.about(self, "About sheetanim",
                          "<b>sheetanim</b><br>Turn a character model sheet and a motion into "
                          "hand-drawn 2D animation.")

