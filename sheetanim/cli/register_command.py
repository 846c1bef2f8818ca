"""``sheetanim register NAME.sheetanim``: register the template to the project's sheet."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``register`` command (the template mesh fitted to a project's sheet)."""
    p = commands.add_parser(
        "register", help="pose and shape the template like the drawn character",
        description="Run mesh-sketch registration on a project and store the result in it.")
    p.add_argument("project", type=Path, metavar="NAME.sheetanim")
    p.add_argument("--json", action="store_true",
                   help="print IoU, joint errors, the binding check, warnings and time as JSON")
    p.add_argument("--masks", type=Path, metavar="DIR",
                   help="write front.png/side.png: the registered silhouette in each source image")
    p.add_argument("--overlay", type=Path, metavar="DIR",
                   help="write the silhouette and skeleton drawn over each view, with the binding "
                        "check above")
    p.add_argument("--iterations", type=int, default=3, help="shape-fitting rounds")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run ``sheetanim register`` with the parsed ``args``; the exit status."""
    from sheetanim.io.images import write_png
    from sheetanim.io.project_file import load_project, save_project
    from sheetanim.registration import register_sheet, render_silhouette
    from sheetanim.render import FrameRenderer

    project = load_project(args.project)
    with FrameRenderer() as renderer:
        reg = register_sheet(project.views, project.joints, renderer=renderer,
                             iterations=args.iterations)
        silhouettes = {name: render_silhouette(reg.mesh, pose, renderer)
                       for name, pose in reg.poses.items()}
    save_project(project.with_registration(reg.to_record(), reg.mesh), args.project)
    if args.masks:
        for name, mask in silhouettes.items():
            write_png(args.masks / f"{name}.png", (mask * 255).astype("uint8"))
    if args.overlay:
        from sheetanim.io.sheet_image import read_sheet_image
        from sheetanim.registration import registration_overlay

        for name, pose in reg.poses.items():
            image = read_sheet_image(project.source_images[name])
            overlay = registration_overlay(image, project.views[name], pose, silhouettes[name],
                                           reg.joints[name])
            write_png(args.overlay / f"{name}.png", reg.binding.banner(overlay))
    summary = {"iou": reg.iou, "joint_error_px": reg.joint_error_px, "seconds": reg.seconds,
               "binding": reg.binding.to_record(), "warnings": list(reg.warnings)}
    if args.json:
        print(json.dumps(summary))
        return 0
    for name in reg.poses:
        print(f"{name}: silhouette IoU {reg.iou[name]:.3f}, joint error "
              f"{reg.joint_error_px[name]:.1f} px")
    for warning in reg.warnings:
        print(f"note: {warning}")
    print(f"registered in {reg.seconds:.1f} s; stored in {args.project}")
    return 0
