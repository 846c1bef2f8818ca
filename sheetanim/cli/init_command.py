"""``sheetanim init FRONT [SIDE] -o NAME.sheetanim``: a project from a model sheet."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``init`` command (create a project from model-sheet images) to ``commands``."""
    p = commands.add_parser(
        "init", help="create a project from a model sheet",
        description="Trace the character's views on a model sheet (one image with the front and "
                    "side views next to each other, two images, or a front view alone), place "
                    "the joints and save the project folder.")
    p.add_argument("front", type=Path, metavar="FRONT",
                   help="PNG/JPEG with the front view (and the side view to its right)")
    p.add_argument("side", type=Path, metavar="SIDE", nargs="?",
                   help="PNG/JPEG with the side view, when it is a separate image")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="NAME.sheetanim",
                   help="project folder to create")
    p.add_argument("--joints", type=Path, metavar="FILE.json",
                   help="joints per view {view: {joint: [x, y]}} (or an AnimatedDrawings "
                        "char_cfg.yaml); joints it leaves out are placed automatically")
    p.add_argument("--box-front", type=_box, metavar="x0,y0,x1,y1",
                   help="the front view's rectangle in FRONT, pixels (x1, y1 exclusive)")
    p.add_argument("--box-side", type=_box, metavar="x0,y0,x1,y1",
                   help="the side view's rectangle (in SIDE, or in FRONT when there is no SIDE)")
    p.add_argument("--force", action="store_true", help="replace an existing project")
    p.set_defaults(run=run)


def _box(text: str) -> tuple[int, int, int, int]:
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 4:
        raise argparse.ArgumentTypeError(f"expected x0,y0,x1,y1 in pixels, got {text!r}")
    return values  # type: ignore[return-value]


def run(args: argparse.Namespace) -> int:
    """Run ``sheetanim init`` with the parsed ``args``; the exit status."""
    from sheetanim.io.project_file import PROJECT_SUFFIX, save_project
    from sheetanim.project import Project
    from sheetanim.sheet import trace_sheet_images, unsure_joints

    out: Path = args.output
    if out.suffix != PROJECT_SUFFIX or not out.stem:
        raise InputError(f"expected a folder named NAME{PROJECT_SUFFIX}", argument="-o",
                         path=out)
    if out.exists() and not args.force:
        raise InputError("already exists: pass --force to replace it", argument="-o", path=out)
    if args.side is None and args.box_side and not args.box_front:
        raise InputError("expected --box-front too when the side view is boxed on the "
                         "same image", argument="--box-side")

    boxes = {n: b for n, b in (("front", args.box_front), ("side", args.box_side)) if b}
    sheet = trace_sheet_images(args.front, args.side, joints=args.joints, boxes=boxes)
    for warning in sheet.warnings:
        print(f"sheetanim: warning: {warning}", file=sys.stderr)
    views, joints = sheet.views, sheet.joints
    project = Project(name=out.stem, views=dict(views), joints=dict(joints),
                      source_images=dict(sheet.source_images))
    save_project(project, out)

    print(f"{out}: {len(views)} view{'s' if len(views) > 1 else ''}")
    for name, view in views.items():
        placed = int(np.isfinite(joints[name].positions).all(axis=1).sum())
        x0, y0, x1, y1 = (int(v) for v in view.box)
        print(f"  {name:<5}  box {x0},{y0},{x1},{y1}  contour {len(view.contour)} points  "
              f"height {view.height_px:.0f} px  joints {placed}/{len(joints[name].names)}")
        unsure = unsure_joints(joints[name])
        if unsure:
            # Placed automatically from unclear cues: the ones to check and move first.
            print(f"         unsure, check first: {', '.join(unsure)}")
    return 0
