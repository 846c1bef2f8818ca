"""``sheetanim render NAME.sheetanim --motion FILE.bvh --out DIR``: animation frames and videos.

``--pose sheet --camera front|side`` renders instead the one frame of the round trip: that
view's registered pose through its own registered camera, at the view's box size, so it lies
over the drawn view pixel for pixel (:func:`sheetanim.animation.sheet_pose_job`).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

#: The silhouette IoU each view's registration needs for ``render`` to go on without
#: ``--force``. ``register --json`` of the shared sheets (automatic joints): hero 0.96/0.95
#: (0.99/0.99 with its joints file), LPC townsman 0.89/0.89, KayKit knight 0.93/0.89, mage
#: 0.95/0.88, barbarian 0.87/0.92, Quaternius robot 0.88/0.91, AnimatedDrawings char1-4
#: 0.94-0.97 (front only). Failed fits, whose frames show a mangled character: 0.29 (issue
#: 17: the hero's side view, joints misplaced), 0.37 and 0.69 (its side joints squeezed to
#: half size). 0.8 lies between, 0.07 under the worst usable one.
MIN_IOU = 0.8


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``render`` command (render a project's animation) to ``commands``."""
    p = commands.add_parser(
        "render", help="render a motion in the sheet's strokes, colours and details",
        description="Render a BVH motion with the registered character: PNG frames (with "
                    "alpha) in DIR/frames/, SVG frames, an MP4, a GIF (encoded while the "
                    "frames render), a sprite sheet and per-layer PNGs, as --format asks. "
                    "Rerunning an interrupted render resumes it.")
    p.add_argument("project", type=Path, metavar="NAME.sheetanim")
    p.add_argument("--motion", type=Path, metavar="FILE.bvh",
                   help="BVH motion, retargeted onto the character (needed unless --pose)")
    p.add_argument("--pose", choices=("sheet",), default=None,
                   help="sheet: one frame, the --camera view's registered pose through its "
                        "own registered camera, at the view's box size (lies over the drawn "
                        "view pixel for pixel; --size and --motion are ignored)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="export folder")
    p.add_argument("--frames", metavar="START:END",
                   help="frame range at the output rate (--fps), END exclusive")
    p.add_argument("--size", type=int, default=512, metavar="PX",
                   help="frame width and height, pixels (default 512)")
    p.add_argument("--format", default="png", metavar="LIST",
                   help="comma-separated: png, svg, mp4, gif, sprite (sheet + atlas JSON), "
                        "ora (OpenRaster layers per frame, for Krita/GIMP), xdts (exposure "
                        "sheet of the PNG cells, for OpenToonz/Tahoma2D/Clip Studio); "
                        "default png. PNG frames are written only when png, sprite, xdts "
                        "or --layers asks for them (mp4 alone leaves just the video)")
    p.add_argument("--camera", default="front", metavar="VIEW",
                   help="front, side, back, an azimuth in degrees, orbit or orbit:FROM:TO, "
                        "optionally @ELEVATION")
    p.add_argument("--framing", choices=("shot", "follow"), default="shot",
                   help="shot: one locked framing containing every frame of the range (the "
                        "character moves within it; default); follow: the camera follows the "
                        "character horizontally. Either way the scale fits every frame")
    p.add_argument("--style", default=None, metavar="NAME",
                   help="bundled stroke style (long, short, sketchy, line_art); default the "
                        "project's own strokes, else the sheet's own lines where they "
                        "outline the figure, else long")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="render in N processes (frames identical to one)")
    p.add_argument("--no-smoothing", action="store_true",
                   help="synthesize every frame's strokes anew (no temporal smoothing)")
    p.add_argument("--threshold", type=float, default=None, metavar="DEG",
                   help="temporal smoothing's joint-angle threshold (default 5)")
    p.add_argument("--layers", action="store_true",
                   help="also write DIR/lines/, DIR/colour/, DIR/details/ PNG sequences")
    p.add_argument("--fps", type=float, default=None,
                   help="output frame rate: the motion is resampled to it (rotations slerped, "
                        "same duration); default the BVH's rate rounded to 24, 25, 30 or 60")
    p.add_argument("--on-twos", action="store_true",
                   help="animate on twos: a drawing every other frame, each held two frames "
                        "(the motion resampled to half --fps)")
    p.add_argument("--force", action="store_true",
                   help=f"render even when a view registered at a silhouette IoU below "
                        f"{MIN_IOU} (the frames would show a mangled character)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true",
                   help='print {"frames", "seconds", "fps", "stages"} as the last line')
    p.set_defaults(run=run)


class _ProgressBar:
    """A tqdm bar on stderr: frames done of the range, the rate and time left (ETA).

    A resumed render starts the bar at the frames already complete (``initial``), so the
    rate and the ETA count only the frames rendered now (it once read 21660 frames/s).
    """

    FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} frames [{elapsed}<{remaining}, {rate_fmt}]"

    def __init__(self, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        from tqdm import tqdm

        if self.bar is None:
            self.bar = tqdm(total=total, initial=done, file=self.stream, unit="frame",
                            bar_format=self.FORMAT, mininterval=0.1, smoothing=0.1,
                            dynamic_ncols=True)
        else:
            self.bar.update(done - self.bar.n)
        if done >= total:
            self.bar.close()


def run(args: argparse.Namespace) -> int:
    """Run ``sheetanim render`` with the parsed ``args``; the exit status."""
    from sheetanim.animation import RenderWorkers, formats_from_text
    from sheetanim.errors import InputError
    from sheetanim.io.frame_writers import check_video_fps

    started = time.perf_counter()
    if args.pose is None and args.motion is None:
        raise InputError("expected a motion to render (or --pose sheet)", argument="--motion")
    if not 16 <= args.size <= 8192:
        raise InputError(f"expected 16..8192 pixels, got {args.size}", argument="--size")
    if args.workers < 1:
        raise InputError(f"expected at least one worker, got {args.workers}",
                         argument="--workers")
    formats = formats_from_text(args.format)
    if args.fps is not None:  # before the motion is resampled to it (1e300: no memory left)
        check_video_fps(args.fps, "--fps")
    if args.workers == 1:
        return _render(args, formats, 1, started)
    # Worker processes take seconds to start: they do while the project loads and registers.
    with RenderWorkers(args.workers - 1) as workers:
        return _render(args, formats, workers, started)


def _render(args: argparse.Namespace, formats, workers, started: float) -> int:
    from sheetanim.animation import registered_poses, render_project
    from sheetanim.io.project_file import load_project
    from sheetanim.strokes import SmoothingOptions

    project = load_project(args.project)
    registered_poses(project)  # fails early, naming `sheetanim register`
    if args.pose == "sheet":  # the round trip shows a poor registration: never refused
        return _render_sheet_pose(args, project, formats, workers, started)
    if not args.force:
        check_registration(project.registration, args.project)
    smoothing = False if args.no_smoothing else SmoothingOptions() if args.threshold is None \
        else SmoothingOptions(threshold_deg=args.threshold)
    before = time.perf_counter() - started  # options checked, workers started, project read
    report = render_project(
        project, args.motion, args.out, size=args.size, frames=args.frames,
        camera=args.camera, framing=args.framing, fps=args.fps, on_twos=args.on_twos,
        style=args.style, formats=formats, layers=args.layers, smoothing=smoothing,
        workers=workers, progress=None if args.no_progress else _ProgressBar())
    return _summary(args, report, before + report.stages["setup"])


def check_registration(record: dict, path: Path) -> None:
    """Refuse a registration with a view's silhouette IoU below :data:`MIN_IOU` (InputError).

    One line naming the views and what to do: check the joints and register again, or
    ``--force``.
    """
    from sheetanim.errors import InputError

    poor = {view: iou for view, iou in (record.get("iou") or {}).items() if iou < MIN_IOU}
    if poor:
        views = ", ".join(f"{view} {iou:.2f}" for view, iou in sorted(poor.items()))
        raise InputError(f"the registration is poor (silhouette IoU {views}, below {MIN_IOU}): "
                         f"check the joints (sheetanim init --joints, or drag them in "
                         f"sheetanim-gui) and run sheetanim register again, or pass --force "
                         f"to render anyway", path=path)


def _sheet_image(project):
    """Each view's own source image (colours and line art), None without any."""
    from sheetanim.animation import view_images

    return view_images(project) or None


def _render_sheet_pose(args: argparse.Namespace, project, formats, workers,
                       started: float) -> int:
    from sheetanim.animation import sheet_pose_job
    from sheetanim.errors import InputError
    from sheetanim.render import FrameRenderer

    if args.camera not in project.views:
        raise InputError(f"expected --camera naming a view of the sheet "
                         f"({', '.join(sorted(project.views))}) with --pose sheet, got "
                         f"{args.camera!r}", argument="--camera")
    with FrameRenderer() as renderer:
        job = sheet_pose_job(project, args.camera, style=args.style, smoothing=None,
                             sheet_image=_sheet_image(project), renderer=renderer)
        return _export(args, job, formats, workers, renderer, started)


def _export(args: argparse.Namespace, job, formats, workers, renderer, started: float) -> int:
    from sheetanim.animation import ExportOptions, export_animation

    setup = time.perf_counter() - started
    progress = None if args.no_progress else _ProgressBar()
    hold = 2 if args.on_twos else 1
    options = ExportOptions(formats, args.layers, job.motion.fps * hold, hold)
    report = export_animation(job, args.out, options,
                              workers=workers, progress=progress, renderer=renderer)
    return _summary(args, report, setup)


def _summary(args: argparse.Namespace, report, setup: float) -> int:
    """Print what the export did (one line, or ``--json``'s record); exit status 0."""
    stages = {**report.stages, "setup": round(setup, 4)}
    # No rate when nothing was rendered (all complete already): 0.0 would read as stuck.
    fps = round(report.fps, 3) if report.rendered else None
    summary = {"frames": report.frames, "seconds": round(report.seconds, 4), "fps": fps,
               "stages": stages}
    if args.json:
        print(json.dumps(summary))
        return 0
    if not report.rendered:
        print(f"all {report.frames} frames were complete already; wrote {args.out}")
        return 0
    note = "" if report.rendered == report.frames else (
        f" ({report.frames - report.rendered} already complete)")
    print(f"rendered {report.rendered} of {report.frames} frames{note} in "
          f"{report.seconds:.1f} s ({report.fps:.1f} frames/s); strokes reused for "
          f"{100 * report.reused_share:.0f}% of bones; wrote {args.out}")
    return 0
