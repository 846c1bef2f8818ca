"""The main window's file handling.

New, open, save, recent files, loading motions, autosave and crash recovery, unsaved-changes
questions and drag and drop: :class:`FileActions`, composed into
:class:`~sheetanim_gui.main_window.MainWindow`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QSettings, QTimer
from PySide6.QtWidgets import QFileDialog, QMenu, QMessageBox

from sheetanim.errors import SheetanimError
from sheetanim_gui.document_state import new_project, read_sheets
from sheetanim_gui.jobs import Job
from sheetanim_gui.new_project_dialog import NewProjectDialog
from sheetanim_gui.recovery import Recovery, RecoveryEntry

if TYPE_CHECKING:
    from sheetanim_gui.main_window import MainWindow

MAX_RECENT = 8


class FileActions:
    """The window's files: its project's, the recent list, the autosave and its recovery.

    Parameters
    ----------
    window : MainWindow
        The window whose document, jobs, error dialogs and status bar these use.
    settings : QSettings
        Where the recent projects are kept.
    recovery : Recovery
        Where autosaves are written and crashed sessions' found.
    autosave_seconds : float
        Seconds between autosaves.
    """

    def __init__(self, window: MainWindow, settings: QSettings, recovery: Recovery,
                 autosave_seconds: float) -> None:
        self.window = window
        self.doc = window.doc
        self.settings = settings
        self.recovery = recovery
        self._revision = 0
        self._autosaved_revision = 0
        self._recovered = False
        self._recovered_entry: RecoveryEntry | None = None
        self.doc.undo_stack.indexChanged.connect(self._changed)
        self.autosave_timer = QTimer(window)
        self.autosave_timer.timeout.connect(self.autosave)
        self.autosave_timer.start(int(autosave_seconds * 1000))

    def _changed(self, _index: int) -> None:
        self._revision += 1

    def _status(self, text: str, milliseconds: int) -> None:
        self.window.statusBar().showMessage(text, milliseconds)

    @property
    def is_modified(self) -> bool:
        """Whether the open project holds unsaved changes (recovered ones included)."""
        return self.doc.is_open and (self.doc.modified or self._recovered)

    # ------------------------------------------------------------------ files

    def choose_new(self) -> None:
        """Create a project from model-sheet images the user picks."""
        if not self.may_discard():
            return
        dialog = NewProjectDialog(self.window)
        if dialog.exec():
            front, side, joints = dialog.paths()
            self.new_from_sheet(front, side, joints)

    def new_from_sheet(self, front, side=None, joints=None) -> Job:
        """Trace a model sheet into a new, unsaved project (in the background)."""
        def work(control):
            project = new_project(front, side, joints)
            return project, read_sheets(project)

        def done(result) -> None:
            project, sheets = result
            self._open_document(project, None, sheets)
            self._status(
                f"Traced {len(project.views)} view(s) from {Path(front).name}; drag the joints "
                "to fit the drawing, then Register", 8000)

        return self.window.run_job("Tracing the sheet", work, done, "Cannot open the sheet")

    def choose_open(self) -> None:
        """Open a project folder the user picks."""
        if not self.may_discard():
            return
        folder = QFileDialog.getExistingDirectory(self.window, "Open project (NAME.sheetanim)")
        if folder:
            self.open_project(folder)

    def open_project(self, folder) -> Job:
        """Open a project folder (read in the background)."""
        from sheetanim.io.project_file import load_project

        def work(control):
            project = load_project(folder)
            return project, read_sheets(project)

        def done(result) -> None:
            self._open_document(result[0], Path(folder), result[1])
            self._add_recent(Path(folder))

        return self.window.run_job("Opening the project", work, done,
                                   "Cannot open the project")

    def forget_recovered(self) -> None:
        """Drop the recovered autosave the document came from (it is saved or closed)."""
        self._recovered = False
        if self._recovered_entry is not None:
            self.recovery.forget(self._recovered_entry)
            self._recovered_entry = None

    def _open_document(self, project, path, sheets) -> None:
        self.recovery.discard()
        self.forget_recovered()
        self.doc.set_project(project, path, sheets)
        self._revision = self._autosaved_revision = 0

    def save(self) -> bool:
        """Save the project where it was loaded from (else ask where); whether it was saved."""
        if not self.doc.is_open:
            return False
        if self.doc.path is None:
            return self.choose_save_as()
        return self.save_as(self.doc.path)

    def choose_save_as(self) -> bool:
        """Save the project to a folder the user picks; whether it was saved."""
        if not self.doc.is_open:
            return False
        start = str(self.doc.path or Path.cwd() / f"{self.doc.project.name}.sheetanim")
        path, _ = QFileDialog.getSaveFileName(self.window, "Save project as", start,
                                              "sheetanim project (*.sheetanim)")
        return bool(path) and self.save_as(path)

    def save_as(self, path) -> bool:
        """Save into the project folder ``path``; errors are dialogs. True when saved."""
        saved = []
        if self.window.guarded("Cannot save the project",
                               lambda: saved.append(self.doc.save(path))):
            self.forget_recovered()
            self.recovery.discard()
            self._autosaved_revision = self._revision
            self._add_recent(saved[0])
            self.window.update_title()
            self._status(f"Saved {saved[0]}", 5000)
            return True
        return False

    def _add_recent(self, path: Path) -> None:
        recent = [str(path)] + [p for p in self.recent() if p != str(path)]
        self.settings.setValue("recent", recent[:MAX_RECENT])

    def recent(self) -> list[str]:
        """Recently opened project folders, newest first."""
        value = self.settings.value("recent", [])
        return [value] if isinstance(value, str) else list(value or [])

    def fill_recent(self, menu: QMenu) -> None:
        """List the recent projects in ``menu`` (each opens its project)."""
        menu.clear()
        for path in self.recent():
            menu.addAction(Path(path).name,
                           lambda p=path: self.may_discard() and
                           self.open_project(p)).setToolTip(path)
        if not self.recent():
            menu.addAction("No recent projects").setEnabled(False)

    def choose_motion(self) -> None:
        """Load a BVH motion the user picks."""
        if not self.doc.is_open:
            return
        path, _ = QFileDialog.getOpenFileName(self.window, "Load motion", str(Path.cwd()),
                                              "BVH motion (*.bvh)")
        if path:
            self.load_motion(path)

    def load_motion(self, path) -> bool:
        """Load a BVH motion (undoable); errors are dialogs."""
        from sheetanim.io.bvh import read_bvh

        if not self.doc.is_open:
            self.window.show_error("No project", "Open a model sheet before loading a motion.")
            return False
        ok = self.window.guarded("Cannot use this motion",
                                 lambda: self.doc.load_motion(path, read_bvh(path)))
        if ok:
            self._status(f"Loaded {Path(path).name}: {self.doc.frame_count()} frames", 5000)
        return ok

    # ------------------------------------------------------------------ autosave, recovery

    def autosave(self) -> Job | None:
        """Write the recovery copy in the background if anything changed since the last."""
        if not self.doc.is_open or self._revision == self._autosaved_revision \
                or not self.is_modified:
            return None
        try:
            project = self.doc.snapshot()
        except SheetanimError as error:
            self._status(f"Autosave skipped: {error}", 5000)
            return None
        revision, path, recovery = self._revision, self.doc.path, self.recovery

        def done(_) -> None:
            self._autosaved_revision = revision
            self._status("Autosaved", 2000)

        return self.window.run_job("Autosaving", lambda c: recovery.save(project, path), done,
                                   "Autosave failed")

    def offer_recovery(self, ask=None) -> bool:
        """Offer autosaves left by a crash; ``ask(entry) -> bool`` (default a dialog)."""
        entries = self.recovery.pending()
        note = self.recovery.describe_open_elsewhere()
        if note:
            self._status(note, 10000)
        for entry in entries:
            answer = (ask or self._ask_recover)(entry)
            if answer:
                return self.recover(entry)
            self.recovery.forget(entry)
        return False

    def _ask_recover(self, entry: RecoveryEntry) -> bool:
        reply = QMessageBox.question(
            self.window, "Recover unsaved work?",
            f"sheetanim did not close properly last time. Recover {entry.describe()}?",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No)
        return reply == QMessageBox.StandardButton.Yes

    def recover(self, entry: RecoveryEntry) -> bool:
        """Open an autosave as the document (unsaved, pointing at its original folder)."""
        result = []
        if not self.window.guarded("Cannot recover the autosave",
                                   lambda: result.append(self.recovery.load(entry))):
            return False
        project = result[0]
        self.window.guarded("Cannot recover the autosave",
                            lambda: self.doc.set_project(project, entry.project))
        # The recovered project's images live in the autosave: it goes once this is saved.
        self._recovered_entry = entry
        self._recovered = True
        self._revision, self._autosaved_revision = 1, 0
        self.window.update_title()
        self._status(f"Recovered {entry.describe()}: save it to keep it", 8000)
        return True

    # ------------------------------------------------------------------ closing, dropping

    def ask_unsaved(self) -> str:
        """'save', 'discard' or 'cancel' for unsaved changes (a dialog)."""
        reply = QMessageBox.question(
            self.window, "Unsaved changes", f"Save the changes to {self.doc.project.name}?",
            QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel)
        return {QMessageBox.StandardButton.Save: "save",
                QMessageBox.StandardButton.Discard: "discard"}.get(reply, "cancel")

    def may_discard(self) -> bool:
        """Whether the open project may go: nothing unsaved, or the user saved or discarded it."""
        if not self.is_modified:
            return True
        choice = self.ask_unsaved()
        return choice == "discard" or (choice == "save" and self.save())

    def close(self) -> bool:
        """Whether the window may close (asks about unsaved changes); if so, stop autosaving."""
        if not self.may_discard():
            return False
        self.autosave_timer.stop()
        self.recovery.discard()
        self.forget_recovered()
        return True

    def drag_enter(self, event) -> None:
        """Accept drags of sheet images, projects and BVH files."""
        if any(_dropped_kind(u.toLocalFile()) for u in event.mimeData().urls()):
            event.acceptProposedAction()

    def drop(self, event) -> None:
        """Open what was dropped: a motion, a project or sheet images."""
        for url in event.mimeData().urls():
            path = url.toLocalFile()
            kind = _dropped_kind(path)
            if kind == "bvh":
                self.load_motion(path)
            elif kind == "project" and self.may_discard():
                self.open_project(path)
            elif kind == "image" and self.may_discard():
                self.new_from_sheet(path)
            else:
                continue
            event.acceptProposedAction()
            return


def _dropped_kind(path: str) -> str | None:
    suffix = Path(path).suffix.lower()
    if suffix == ".bvh":
        return "bvh"
    if suffix == ".sheetanim":
        return "project"
    if suffix in (".png", ".jpg", ".jpeg"):
        return "image"
    return None
