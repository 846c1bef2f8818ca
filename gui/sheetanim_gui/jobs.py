"""Long work off the GUI thread.

A :class:`Job` runs a function on the global QThreadPool and reports its result, failure or progress
back through Qt signals (delivered on the GUI thread).

A job that renders makes its own :class:`~sheetanim.render.FrameRenderer` inside its
function, on the worker thread, and closes it there: a renderer's EGL context is bound to the
thread that created it.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, QRunnable, QThreadPool, Signal

from sheetanim.errors import SheetanimError


class Cancelled(Exception):
    """Raised inside a job's function when its job was cancelled."""


class JobSignals(QObject):
    """The signals a :class:`Job` reports through, delivered on the GUI thread."""

    finished = Signal(object)   # the function's result
    failed = Signal(str)        # a message for the user
    cancelled = Signal()
    progress = Signal(int, int)  # done, total


class JobControl:
    """What a job's function gets: progress reporting and the cancel flag."""

    def __init__(self, signals: JobSignals) -> None:
        self._signals = signals
        self._cancel = threading.Event()

    def progress(self, done: int, total: int) -> None:
        """Report ``done`` of ``total`` steps."""
        self._signals.progress.emit(done, total)

    def cancel(self) -> None:
        """Ask the job to stop at its next check."""
        self._cancel.set()

    @property
    def is_cancelled(self) -> bool:
        """Whether the job was asked to stop."""
        return self._cancel.is_set()

    def check(self) -> None:
        """Raise :class:`Cancelled` when the job was cancelled."""
        if self._cancel.is_set():
            raise Cancelled


def error_message(error: BaseException) -> str:
    """What the user reads: a sheetanim error's own text, or the exception without traceback."""
    if isinstance(error, SheetanimError):
        return str(error)
    return f"{type(error).__name__}: {error}"


class Job(QRunnable):
    """``function(control) -> result`` on the thread pool; connect to ``signals`` first."""

    def __init__(self, function: Callable[[JobControl], Any]) -> None:
        super().__init__()
        self.setAutoDelete(False)  # the Python object owns it; the pool must not delete it
        self.signals = JobSignals()
        self.control = JobControl(self.signals)
        self._function = function

    def run(self) -> None:
        """Run the function on a pool thread and report how it ended."""
        try:
            result = self._function(self.control)
        except Cancelled:
            self.signals.cancelled.emit()
        except Exception as error:  # every failure reaches the user as a dialog
            if not isinstance(error, SheetanimError):
                traceback.print_exc()
            self.signals.failed.emit(error_message(error))
        else:
            self.signals.finished.emit(result)

    def start(self) -> Job:
        """Queue the job on the global thread pool; the job."""
        QThreadPool.globalInstance().start(self)
        return self
