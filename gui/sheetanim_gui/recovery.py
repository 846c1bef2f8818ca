"""Autosave and crash recovery.

Every window session autosaves into the user's cache folder (``recovery/``): a project
folder ``NAME-TOKEN.sheetanim`` and a marker ``NAME-TOKEN.json`` naming the project it
stands for. A clean close or a save removes both; markers left behind are sessions that
ended without closing (a crash), offered back on the next start.
"""

from __future__ import annotations

import json
import os
import shutil
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QIODevice, QSaveFile

from sheetanim.io.project_file import load_project, save_project
from sheetanim.project import Project

#: Seconds between autosaves.
AUTOSAVE_SECONDS = 60


def default_folder() -> Path:
    """``$SHEETANIM_GUI_CACHE`` or the platform cache folder's ``sheetanim/recovery``."""
    if os.environ.get("SHEETANIM_GUI_CACHE"):
        return Path(os.environ["SHEETANIM_GUI_CACHE"]) / "recovery"
    from PySide6.QtCore import QStandardPaths

    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.GenericCacheLocation)
    return Path(base or Path.home() / ".cache") / "sheetanim" / "recovery"


@dataclass(frozen=True)
class RecoveryEntry:
    """An autosave left by a session that did not close: where it is and what it was."""

    marker: Path
    autosave: Path
    project: Path | None
    name: str
    saved_at: float

    def describe(self) -> str:
        """When the autosave was written and of which project, for the user."""
        when = time.strftime("%Y-%m-%d %H:%M", time.localtime(self.saved_at))
        where = str(self.project) if self.project else "an unsaved project"
        return f"{self.name} ({where}), autosaved {when}"


class Recovery:
    """The autosave of this session, and the autosaves other sessions left."""

    def __init__(self, folder: Path | None = None) -> None:
        self.folder = default_folder() if folder is None else Path(folder)
        self._token = uuid.uuid4().hex[:10]

    def _paths(self, name: str) -> tuple[Path, Path]:
        stem = f"{name}-{self._token}"
        return self.folder / f"{stem}.sheetanim", self.folder / f"{stem}.json"

    def save(self, project: Project, original: Path | None) -> Path:
        """Write the autosave of ``project`` (whose own folder is ``original``, if saved)."""
        # The new autosave replaces the last one atomically (save_project swaps folders), and
        # only then are older ones (another project name) removed: a crash at any moment
        # leaves the last complete autosave and its marker.
        autosave, marker = self._paths(project.name)
        save_project(project, autosave)
        record = {"autosave": str(autosave), "project": None if original is None
                  else str(original), "name": project.name, "saved_at": time.time()}
        _write_atomically(marker, json.dumps(record).encode())
        self.discard(keep=(autosave, marker))
        return autosave

    def discard(self, keep: tuple[Path, ...] = ()) -> None:
        """Remove this session's autosaves (after a save or a clean close), but ``keep``."""
        for marker in self.folder.glob(f"*-{self._token}.json"):
            if marker not in keep:
                marker.unlink(missing_ok=True)
        for folder in self.folder.glob(f"*-{self._token}.sheetanim"):
            if folder not in keep:
                shutil.rmtree(folder, ignore_errors=True)

    def pending(self) -> list[RecoveryEntry]:
        """Autosaves other sessions left behind, newest first."""
        entries = []
        for marker in self.folder.glob("*.json"):
            if marker.stem.endswith(f"-{self._token}"):
                continue
            try:
                record = json.loads(marker.read_text(encoding="utf-8"))
                entries.append(RecoveryEntry(
                    marker, Path(record["autosave"]),
                    None if record.get("project") is None else Path(record["project"]),
                    str(record["name"]), float(record["saved_at"])))
            except (OSError, ValueError, KeyError, TypeError):
                continue  # a marker cut short by the crash itself: nothing to offer
        return sorted(entries, key=lambda e: -e.saved_at)

    @staticmethod
    def load(entry: RecoveryEntry) -> Project:
        """The project saved in ``entry``'s autosave."""
        return load_project(entry.autosave)

    @staticmethod
    def forget(entry: RecoveryEntry) -> None:
        """Delete a left-behind autosave (recovered or declined)."""
        entry.marker.unlink(missing_ok=True)
        shutil.rmtree(entry.autosave, ignore_errors=True)


def _write_atomically(path: Path, data: bytes) -> None:
    """Write ``path`` through a temporary file renamed over it (a reader never sees half)."""
    file = QSaveFile(str(path))
    if not (file.open(QIODevice.OpenModeFlag.WriteOnly) and file.write(data) == len(data)
            and file.commit()):
        file.cancelWriting()
        raise OSError(f"cannot write {path}: {file.errorString()}")
