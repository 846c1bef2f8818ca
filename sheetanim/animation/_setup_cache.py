"""A render's set-up kept between runs: what depends on the project, not on the motion.

The texture projected from the sheet, the strokes captured on it and the bound details take
seconds on a large sheet and are the same for every render of one registered project. They
are stored under a digest of everything they are made from (the project with its
registration, the source images, the options, sheetanim's version and its source files), so
a changed project, image or program never reads an old entry: it simply makes a new one.
An entry that does not read back (cut short, another Python) is made again.

Entries live in the user's cache folder, never in the project (a project handed over does
not bring code to run): ``$SHEETANIM_CACHE`` if set (``off`` turns the cache off), else
``$XDG_CACHE_HOME/sheetanim/setup`` or ``~/.cache/sheetanim/setup``; the most recent
:data:`MAX_ENTRIES` are kept.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

import sheetanim
from sheetanim.io.atomic import write_atomically

MAX_ENTRIES = 32
"""Entries kept in the cache folder (the oldest used are removed past it)."""
ENTRY_SUFFIX = ".setup.pickle"
T = TypeVar("T")


def cache_folder() -> Path | None:
    """Where entries are kept; None when ``SHEETANIM_CACHE=off``."""
    chosen = os.environ.get("SHEETANIM_CACHE", "").strip()
    if chosen.lower() in ("off", "0", "none"):
        return None
    if chosen:
        return Path(chosen).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "sheetanim" / "setup"


def fingerprint(*values: Any) -> str:
    """A digest of ``values`` (arrays, dataclasses, mappings, sequences, sets, scalars).

    Sets and mappings are read in sorted order, so the digest is the same in every process.
    Includes sheetanim's version and its source files' sizes and times, so another build
    never shares an entry.
    """
    digest = hashlib.sha256()
    _add(digest, (sheetanim.__version__, _source_stamp()))
    for value in values:
        _add(digest, value)
    return digest.hexdigest()[:40]


def cached(key: str, make: Callable[[], T], stats: dict[str, int] | None = None) -> T:
    """The entry stored under ``key``, else ``make()``'s result, stored.

    ``stats`` (optional) counts ``hit``, ``miss`` and ``unreadable`` entries.
    """
    folder = cache_folder()
    path = None if folder is None else folder / f"{key}{ENTRY_SUFFIX}"
    stats = {} if stats is None else stats
    if path is not None and path.is_file():
        try:
            with open(path, "rb") as handle:
                stored_key, value = pickle.load(handle)
            if stored_key == key:
                os.utime(path)  # recently used: kept longest
                stats["hit"] = stats.get("hit", 0) + 1
                return value
        except Exception:  # cut short, another Python, another class layout: made again
            pass
        stats["unreadable"] = stats.get("unreadable", 0) + 1
    stats["miss"] = stats.get("miss", 0) + 1
    value = make()
    if path is not None:
        _store(path, key, value)
    return value


def _store(path: Path, key: str, value: Any) -> None:
    try:
        data = pickle.dumps((key, value), protocol=pickle.HIGHEST_PROTOCOL)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, lambda handle: handle.write(data))
        entries = sorted(path.parent.glob(f"*{ENTRY_SUFFIX}"), key=lambda p: p.stat().st_mtime)
        for old in entries[:-MAX_ENTRIES]:
            old.unlink(missing_ok=True)
    except (OSError, pickle.PicklingError):  # a cache that cannot be written is no cache
        pass


_STAMP: list[str] = []


def _source_stamp() -> str:
    """Sizes and modification times of sheetanim's source files (read once a process)."""
    if not _STAMP:
        root = Path(sheetanim.__file__).parent
        digest = hashlib.sha256()
        for path in sorted(root.rglob("*.py")):
            status = path.stat()
            digest.update(f"{path.relative_to(root)}:{status.st_size}:{status.st_mtime_ns};"
                          .encode())
        _STAMP.append(digest.hexdigest())
    return _STAMP[0]


def _add(digest, value: Any) -> None:
    """Feed ``value`` to ``digest``, its type and structure with it."""
    if isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        digest.update(f"nd{array.dtype.str}{array.shape}".encode())
        digest.update(array.tobytes() if array.dtype != object else repr(array).encode())
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        digest.update(f"dc{type(value).__qualname__}(".encode())
        for f in dataclasses.fields(value):
            digest.update(f.name.encode())
            _add(digest, getattr(value, f.name))
        digest.update(b")")
    elif isinstance(value, dict):
        digest.update(b"{")
        for k in sorted(value, key=repr):
            _add(digest, k)
            _add(digest, value[k])
        digest.update(b"}")
    elif isinstance(value, (list, tuple)):
        digest.update(f"{type(value).__name__}{len(value)}[".encode())
        for item in value:
            _add(digest, item)
        digest.update(b"]")
    elif isinstance(value, (set, frozenset)):
        _add(digest, sorted(value, key=repr))
    elif value is None or isinstance(value, (bool, int, float, complex, str, bytes,
                                             np.generic)):
        digest.update(f"{type(value).__name__}:{value!r};".encode())
    elif hasattr(value, "__dict__"):
        digest.update(f"ob{type(value).__qualname__}".encode())
        _add(digest, vars(value))
    else:
        digest.update(f"{type(value).__qualname__}:{value!r};".encode())
