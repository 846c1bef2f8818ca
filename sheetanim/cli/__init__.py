"""The ``sheetanim`` command: one subcommand per module, all calling the library API."""

from __future__ import annotations

import argparse
import errno
import os
import sys
import tempfile
import traceback
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sheetanim import __version__
from sheetanim.errors import SheetanimError


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    from sheetanim.cli import (
        batch_command,
        demo_command,
        init_command,
        motion_command,
        pose_command,
        register_command,
        render_command,
    )

    parser = argparse.ArgumentParser(
        prog="sheetanim",
        description="Turn a character model sheet and a motion into hand-drawn 2D animation.")
    parser.add_argument("--version", action="version", version=f"sheetanim {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in (init_command, register_command, motion_command, render_command, demo_command,
                   batch_command, pose_command):
        module.register(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input)."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    parser = build_parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings(), np.printoptions(legacy="1.25"):
        # Numbers in messages as numbers (1e9, not np.float64(1000000000.0)); each warning as
        # one line, like an error (not Python's file, line and source text).
        warnings.showwarning = _warning_line
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    """The subcommand, every failure one line on stderr and an exit status."""
    try:
        return int(args.run(args) or 0)
    except SheetanimError as exc:
        print(f"sheetanim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sheetanim: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"sheetanim: error: {_os_error_line(exc, getattr(args, 'out', None))}",
              file=sys.stderr)
        return 2
    except Exception as exc:
        log = _write_crash_log()
        print(f"sheetanim: internal error: {type(exc).__name__}: {exc}"[:300]
              + f" (details in {log}; please report it)", file=sys.stderr)
        return 1


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """``warnings.showwarning`` for the command line: ``sheetanim: warning: ...``."""
    text = " ".join(str(message).split())
    print(f"sheetanim: warning: {text}", file=file or sys.stderr)


def _os_error_line(exc: OSError, output: str | os.PathLike | None = None) -> str:
    """One line naming the path and what to do, for a file-system fault.

    A write through an open file (a full disk) names no file: then the command's ``output``
    is named, where it has one.
    """
    where = (f"{exc.filename}: " if exc.filename else
             f"writing into {output}: " if output else "")
    hint = {errno.ENOSPC: "free some disk space and run it again (it resumes)",
            errno.EACCES: "choose a folder you can write to, or change its permissions",
            errno.EROFS: "choose a folder on a writable disk",
            errno.ENOTDIR: "a file stands where a folder is needed; choose another path",
            errno.EISDIR: "a folder stands where a file is needed; choose another path",
            errno.ENOENT: "check the path"}.get(exc.errno, "check the path and try again")
    return f"{where}{exc.strerror or exc}; {hint}"


def _write_crash_log() -> str:
    """The current exception's traceback in a log file; returns its path."""
    folder = Path(os.environ.get("XDG_STATE_HOME", Path.home() / ".local" / "state"))
    try:
        folder = folder / "sheetanim"
        folder.mkdir(parents=True, exist_ok=True)
        handle, path = tempfile.mkstemp(prefix="crash-", suffix=".log", dir=folder)
    except OSError:
        handle, path = tempfile.mkstemp(prefix="sheetanim-crash-", suffix=".log")
    with os.fdopen(handle, "w", encoding="utf-8") as file:
        file.write(f"sheetanim {__version__}: {' '.join(sys.argv)}\n")
        traceback.print_exc(file=file)
    return path


if __name__ == "__main__":
    sys.exit(main())
