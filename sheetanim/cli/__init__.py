"""The ``sheetanim`` command: one subcommand per module, all calling the library API."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from sheetanim import __version__
from sheetanim.errors import SheetanimError


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    from sheetanim.cli import (
        demo_command,
        init_command,
        motion_command,
        register_command,
        render_command,
    )

    parser = argparse.ArgumentParser(
        prog="sheetanim",
        description="Turn a character model sheet and a motion into hand-drawn 2D animation.")
    parser.add_argument("--version", action="version", version=f"sheetanim {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in (init_command, register_command, motion_command, render_command, demo_command):
        module.register(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input)."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except SheetanimError as exc:
        print(f"sheetanim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sheetanim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
