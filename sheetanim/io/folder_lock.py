"""A folder held by one process at a time: ``DIR/.sheetanim.lock``, an advisory ``flock``.

The lock file names its holder (pid and command line) so a second process can say who has the
folder. The kernel drops a ``flock`` when its holder dies, however it dies (kill -9 included),
so a lock file left by a dead process is simply taken over; a live holder's is refused.
"""

from __future__ import annotations

import errno
import fcntl
import os
import re
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from sheetanim.errors import InputError

LOCK_NAME = ".sheetanim.lock"
# File systems without flock (some network mounts): the folder is used unlocked, as before.
_NO_LOCKS = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOTSUP}


@contextmanager
def folder_lock(folder: str | os.PathLike, use: str = "render into") -> Iterator[Path]:
    """Hold ``folder`` for the block; yields the lock file's path.

    Parameters
    ----------
    folder : str or PathLike
        An existing folder.
    use : str
        What the holder does with the folder, for the refusal's message ("choose another
        folder to ...").

    Raises
    ------
    InputError
        Another live process holds the folder (its pid and command named).
    """
    path = Path(folder) / LOCK_NAME
    fd = _locked_descriptor(path, use)
    try:
        if fd is not None:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n{' '.join(sys.argv) or sys.executable}\n".encode())
        yield path
    finally:
        if fd is not None:
            # Unlinked while still held: a process waiting on this file then sees it replaced.
            path.unlink(missing_ok=True)
            os.close(fd)


def _locked_descriptor(path: Path, use: str) -> int | None:
    """An open descriptor of ``path`` holding its ``flock``; None where flock is unsupported."""
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise InputError(f"{holder} is using this folder; wait for it to finish, or "
                             f"choose another folder to {use}", path=path.parent) from None
        except OSError as exc:
            os.close(fd)
            if exc.errno in _NO_LOCKS:
                return None
            raise
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # its holder removed it as we opened it: lock the new one


def _holder(fd: int) -> str:
    """Who holds the lock, from the lock file's text (written once the lock was taken)."""
    text = os.pread(fd, 4096, 0).decode("utf-8", "replace").split("\n", 1)
    if not re.fullmatch(r"[0-9]{1,10}", text[0].strip()):
        return "another process"
    command = text[1].strip() if len(text) > 1 else ""
    return f"process {int(text[0])}" + (f" ({command[:120]})" if command else "")
