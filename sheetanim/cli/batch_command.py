"""``sheetanim batch SHOTS.toml``: render a list of shots on a Dask cluster.

Each shot of the file (:mod:`sheetanim.io.shots_file`) is one ``sheetanim render``; its frames
are spread over the workers of a local cluster (one process per CPU by default) or of a running
scheduler (``--scheduler tcp://host:8786``), with the same files as ``render`` writes
(:func:`sheetanim.animation.render_batch`). Ctrl-C keeps the finished frames: running it
again resumes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``batch`` command (render the shots of a SHOTS.toml file) to ``commands``."""
    p = commands.add_parser(
        "batch", help="render a list of shots (projects x motions) on a Dask cluster",
        description="Render every shot of SHOTS.toml ([[shot]] tables of project, motion, "
                    "frames, camera, style, formats, out, and optionally fps and size) on a "
                    "local Dask cluster, or on a running one with --scheduler. Each shot's "
                    "files are those `sheetanim render` writes; rerunning an interrupted "
                    "batch resumes it.")
    p.add_argument("shots", type=Path, metavar="SHOTS.toml")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786) whose workers share the "
                        "file system of the projects and outputs; default a local cluster")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default one per CPU)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars on stderr")
    p.add_argument("--json", action="store_true",
                   help='print {"shots": [...], "seconds", "workers"} as the last line')
    p.set_defaults(run=run)


class _ShotBars:
    """One tqdm bar per shot on stderr: its frames done, rate and time left."""

    FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} frames [{elapsed}<{remaining}]"

    def __init__(self, shots, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.rows = {shot.index: row for row, shot in enumerate(shots)}
        self.bars: dict = {}

    def __call__(self, shot, done: int, total: int) -> None:
        from tqdm import tqdm

        bar = self.bars.get(shot.index)
        if bar is None:
            bar = self.bars[shot.index] = tqdm(
                total=total, initial=done, desc=shot.name, position=self.rows[shot.index],
                file=self.stream, bar_format=self.FORMAT, mininterval=0.1, dynamic_ncols=True)
        else:
            bar.update(done - bar.n)
        if done >= total:  # the shot's videos may take a moment more: its frames are done
            bar.close()

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()


def run(args: argparse.Namespace) -> int:
    """Run ``sheetanim batch`` with the parsed ``args``; the exit status."""
    from sheetanim.animation import check_shots, render_batch
    from sheetanim.errors import InputError
    from sheetanim.io.shots_file import read_shots_file

    if args.workers is not None and args.workers < 1:
        raise InputError(f"expected at least one worker, got {args.workers}",
                         argument="--workers")
    shots = read_shots_file(args.shots)
    check_shots(shots)  # before a cluster starts
    bars = None if args.no_progress else _ShotBars(shots)
    try:
        report = render_batch(shots, scheduler=args.scheduler, workers=args.workers,
                              progress=bars)
    finally:
        if bars is not None:
            bars.close()
    if args.json:
        print(json.dumps({"shots": [_shot_record(s) for s in report.shots],
                          "seconds": round(report.seconds, 4), "workers": report.workers}))
        return 0
    for shot in report.shots:
        note = "all complete already" if not shot.rendered else (
            f"rendered {shot.rendered} of {shot.frames} frames")
        print(f"{shot.name}: {note}; wrote {shot.out}")
    print(f"{len(report.shots)} shots on {report.workers} workers in {report.seconds:.1f} s")
    return 0


def _shot_record(shot) -> dict:
    return {"name": shot.name, "out": str(shot.out), "frames": shot.frames,
            "rendered": shot.rendered, "seconds": shot.seconds,
            "outputs": list(shot.outputs), "stages": shot.stages}
