"""Autosave and crash recovery.

Every window session autosaves into the user's cache folder (``recovery/``): a project
folder ``NAME-TOKEN.sheetanim`` and a marker ``NAME-TOKEN.json`` naming the project it
stands for. A clean close or a save removes both; markers left behind are sessions that
ended without closing (a crash), offered back on the next start.

Each session holds a lock ``TOKEN.lock`` (:class:`QLockFile`: its pid, host and program) from
its first autosave on. A window only offers markers whose session's lock it can take: an
autosave of a window still open (in this process or another) is never offered as a crash nor
deleted; the lock of a dead process is taken over, and held while the autosave is offered so
two windows starting together do not both offer it.
"""

from __future__ import annotations

import json
import os
import shutil
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QIODevice, QLockFile, QSaveFile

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
        self._lock: QLockFile | None = None
        self._claimed: dict[str, QLockFile] = {}
        #: ``(name, holder)`` of the autosaves :meth:`pending` left alone: their window is open.
        self.open_elsewhere: list[tuple[str, str]] = []

    def _paths(self, name: str) -> tuple[Path, Path]:
        stem = f"{name}-{self._token}"
        return self.folder / f"{stem}.sheetanim", self.folder / f"{stem}.json"

    def save(self, project: Project, original: Path | None) -> Path:
        """Write the autosave of ``project`` (whose own folder is ``original``, if saved)."""
        # The new autosave replaces the last one atomically (save_project swaps folders), and
        # only then are older ones (another project name) removed: a crash at any moment
        # leaves the last complete autosave and its marker.
        autosave, marker = self._paths(project.name)
        if self._lock is None:
            self.folder.mkdir(parents=True, exist_ok=True)
            lock, holder = _try_lock(self.folder / f"{self._token}.lock")
            if lock is None:
                raise OSError(f"cannot lock the autosave {self._token}.lock ({holder})")
            self._lock = lock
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
        entries, self.open_elsewhere = [], []
        for marker in self.folder.glob("*.json"):
            token = marker.stem.rpartition("-")[2]
            if token == self._token:
                continue
            if token not in self._claimed:
                lock, holder = _try_lock(self.folder / f"{token}.lock")
                if lock is None:
                    self.open_elsewhere.append((marker.stem.rpartition("-")[0], holder))
                    continue
                self._claimed[token] = lock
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

    def forget(self, entry: RecoveryEntry) -> None:
        """Delete a left-behind autosave (recovered or declined), and release its lock."""
        entry.marker.unlink(missing_ok=True)
        shutil.rmtree(entry.autosave, ignore_errors=True)
        lock = self._claimed.pop(entry.marker.stem.rpartition("-")[2], None)
        if lock is not None:
            lock.unlock()

    def describe_open_elsewhere(self) -> str | None:
        """One line for the user on the autosaves :meth:`pending` did not offer, or None."""
        if not self.open_elsewhere:
            return None
        names = ", ".join(f"{name} ({holder})" for name, holder in self.open_elsewhere)
        return (f"Not offered for recovery: the autosave of {names} belongs to a sheetanim "
                f"window still open; close that window first")


def _try_lock(path: Path) -> tuple[QLockFile | None, str]:
    """``path`` locked (a dead holder's lock taken over), or None and who holds it."""
    lock = QLockFile(str(path))
    lock.setStaleLockTime(0)  # stale only when its process is gone, however old
    if lock.tryLock(0):
        return lock, ""
    info = lock.getLockInfo()  # (pid, host, program); shorter where the file is unreadable
    if isinstance(info, tuple) and len(info) == 3:
        return None, f"process {info[0]}, {info[2]} on {info[1]}"
    return None, "another process"


def _write_atomically(path: Path, data: bytes) -> None:
    """Write ``path`` through a temporary file renamed over it (a reader never sees half)."""
    file = QSaveFile(str(path))
    if not (file.open(QIODevice.OpenModeFlag.WriteOnly) and file.write(data) == len(data)
            and file.commit()):
        file.cancelWriting()
        raise OSError(f"cannot write {path}: {file.errorString()}")
