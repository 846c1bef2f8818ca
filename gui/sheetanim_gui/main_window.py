"""The main window.

Menus, toolbars, the sheet canvas beside the preview, the Layers and Motion panels, the timeline and
the status bar. Every error ends in a dialog.
"""

from __future__ import annotations

import gc
from pathlib import Path

from PySide6.QtCore import QSettings, Qt, QTimer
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
from sheetanim_gui.motion_panel import MotionPanel
from sheetanim_gui.preview import PreviewPanel
from sheetanim_gui.recovery import AUTOSAVE_SECONDS, Recovery, RecoveryEntry
from sheetanim_gui.sheet_canvas import SheetCanvas
from sheetanim_gui.timeline import Timeline
from sheetanim_gui.window_files import MAX_RECENT, FileActions
from sheetanim_gui.window_layout import LAYER_LABELS, STYLE_LABELS, TOOL_LABELS, WindowLayout

__all__ = ["LAYER_LABELS", "MAX_RECENT", "STYLE_LABELS", "TOOL_LABELS", "MainWindow"]


class MainWindow(WindowLayout, FileActions, QMainWindow):
    """The application window around one :class:`Document`."""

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
        self.settings = settings or QSettings("sheetanim", "sheetanim-gui")
        self.recovery = recovery or Recovery()
        self.doc = Document(self)
        self.jobs: set[Job] = set()
        self.last_error: tuple[str, str] | None = None
        self._dialogs: list = []
        self._revision = 0
        self._autosaved_revision = 0
        self._recovered = False
        self._recovered_entry: RecoveryEntry | None = None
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
        self.motion_panel = MotionPanel(self.doc)
        self.motion_panel.loadRequested.connect(self.choose_motion)
        self.motion_panel.error.connect(self.show_error)
        self.timeline = Timeline(self.doc)
        self._build_actions()
        self._build_menus()
        self._build_toolbars()
        self._build_docks()
        self._build_status()

        self.canvas.status.connect(lambda text: self.statusBar().showMessage(text, 3000))
        self.preview.status.connect(lambda text: self.statusBar().showMessage(text, 5000))
        self.preview.error.connect(self.show_error)
        self.canvas.colourPicked.connect(self.set_paint_colour)
        self.doc.undo_stack.cleanChanged.connect(self._update_title)
        self.doc.undo_stack.indexChanged.connect(self._changed)
        self.doc.pathChanged.connect(self._update_title)
        self.doc.projectChanged.connect(self._project_opened)
        self.doc.registrationChanged.connect(self._show_iou)
        self.doc.styleChanged.connect(self._show_style)
        self.autosave_timer = QTimer(self)
        self.autosave_timer.timeout.connect(self.autosave)
        self.autosave_timer.start(int(autosave_seconds * 1000))
        self._project_opened()

    # ------------------------------------------------------------------ state display

    def _changed(self, _index: int) -> None:
        self._revision += 1

    def _update_title(self, *_) -> None:
        name = "untitled" if not self.doc.is_open else (
            self.doc.path.name if self.doc.path else f"{self.doc.project.name} (unsaved)")
        self.setWindowTitle(f"{name}[*] — sheetanim")
        self.setWindowModified(self.is_modified)

    @property
    def is_modified(self) -> bool:
        """Whether the open project holds unsaved changes (recovered ones included)."""
        return self.doc.is_open and (self.doc.modified or self._recovered)

    def _project_opened(self) -> None:
        has = self.doc.is_open
        for name in ("save", "save_as", "register", "motion", "export"):
            self.actions[name].setEnabled(has)
        self._show_style(self.doc.style)
        self._show_iou()
        self._update_title()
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
        reg = self.doc.registration
        if reg is None:
            self.iou_label.setText("Not registered")
        else:
            self.iou_label.setText("IoU " + "  ".join(f"{v} {i:.3f}"
                                                      for v, i in reg.iou().items()))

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
        self._busy(what)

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

    def _busy(self, what: str) -> None:
        self.busy_label.setText(what + "…")
        self.busy.show()

    def _end(self, job: Job) -> None:
        self.jobs.discard(job)
        if not self.jobs:
            self.busy.hide()
            self.busy_label.setText("")

    # ------------------------------------------------------------------ character, export

    def register(self) -> Job | None:
        """Register the template to the sheet in the background; shows the outline and IoU."""
        if not self.doc.is_open:
            return None
        from sheetanim_gui.mesh_outline import register_views

        views, joints = dict(self.doc.project.views), dict(self.doc.joints)
        self.actions["register"].setEnabled(False)

        def done(state) -> None:
            self.actions["register"].setEnabled(True)
            self.doc.set_registration(state)
            self.statusBar().showMessage(
                f"Registered in {state.record.get('seconds', 0):.1f} s", 6000)

        job = self.run_job("Registering", lambda c: register_views(views, joints), done,
                           "Registration failed")
        job.signals.failed.connect(lambda _: self.actions["register"].setEnabled(True))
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
        if not self._may_discard():
            event.ignore()
            return
        self.autosave_timer.stop()
        self.preview.shutdown()
        self.recovery.discard()
        self._forget_recovered()
        event.accept()

    def _about(self) -> None:
        QMessageBox.about(self, "About sheetanim",
                          "<b>sheetanim</b><br>Turn a character model sheet and a motion into "
                          "hand-drawn 2D animation.")

