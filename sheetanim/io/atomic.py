"""Atomic file replacement: write to a temporary file beside the target, then rename.

A reader never sees a half-written file, and an interrupted write leaves the old file intact.
The temporary is flushed to disk (``fsync``) before the rename and the folder after it, so a
power loss leaves either the old file or the complete new one, never an empty file under the
name. The file gets the mode a plain ``open()`` would give (``0o666`` less the umask), not the
``0o600`` of :func:`tempfile.mkstemp`.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when the block succeeds.

    The temporary keeps ``suffix`` so libraries that pick a format by extension still work.
    Whatever the block wrote is fsynced before the rename, and the folder after it.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix or target.suffix,
                               dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~current_umask())
    finally:
        os.close(fd)
    try:
        yield Path(tmp)
        fsync_path(tmp)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    fsync_path(target.parent)


def write_atomically(path: str | os.PathLike, write: Callable[[IO[bytes]], None]) -> None:
    """Open a temporary file for binary writing, let ``write`` fill it, then rename it."""
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        write(handle)


def fsync_path(path: str | os.PathLike) -> None:
    """Flush a file's or a folder's contents to disk (a folder: the names it holds).

    Folders cannot be fsynced on some systems (Windows): there the rename is all there is.
    """
    is_dir = os.path.isdir(path)
    try:
        fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if is_dir else 0))
    except OSError:
        if is_dir:
            return
        raise
    try:
        os.fsync(fd)
    except OSError:
        if not is_dir:
            raise
    finally:
        os.close(fd)


def current_umask() -> int:
    """The process's umask, read without changing it where the system tells it (Linux).

    ``os.umask`` can only be read by setting it, which another thread creating a file at that
    moment would see; ``/proc/self/status`` states it.
    """
    with suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    umask = os.umask(0o022)
    os.umask(umask)
    return umask
