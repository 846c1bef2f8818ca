"""``sheetanim demo --out DIR``: register the bundled example character and animate it.

Writes the registration overlays, bone-curve contact sheets of the bundled motions, and the
example walking while the camera turns around it, drawn in a bundled stroke style with the
sheet's colours and a detail (glasses drawn on the front view): frames in ``DIR/animation/``
(``frames/`` composited, ``lines/``, ``colour/``, ``details/``), ``animation.mp4``,
``animation.gif`` and ``DIR/animation_contact_sheet.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import sheetanim

_EXAMPLES = Path(sheetanim.__file__).resolve().parents[1] / "examples"


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``demo`` command (render the bundled example end to end) to ``commands``."""
    p = commands.add_parser("demo", help="register and animate the bundled example",
                            description="Register the bundled example sheet (examples/), render "
                            "its bone curves for the bundled motions and animate it walking "
                            "while the camera turns, with strokes, colours and a detail, into "
                            "DIR.")
    p.add_argument("--out", type=Path, default=Path("out/demo"), metavar="DIR")
    p.add_argument("--size", type=int, default=512, help="frame size in pixels")
    p.add_argument("--style", default="long", help="bundled stroke style of the animation")
    p.add_argument("--cycles", type=int, default=2, help="walk cycles to animate")
    p.add_argument("--workers", type=int, default=1, help="render processes")
    p.set_defaults(run=run)


def _example_sheet(renderer):
    """The bundled sheet's image, views and joints: from examples/ in a checkout, else made."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.sheet import trace_views

    sheet = _EXAMPLES / "hero_sheet.png"
    if sheet.is_file():
        image = read_sheet_image(sheet)
        views = trace_views(image, source=str(sheet))
        return image, views, read_joints_file(_EXAMPLES / "hero_joints.json")
    from sheetanim.examples import bundled_example_sheet

    generated = bundled_example_sheet(renderer)
    return generated.image, trace_views(generated.image), dict(generated.joints)


def run(args: argparse.Namespace) -> int:
    """Run ``sheetanim demo`` with the parsed ``args``; the exit status."""
    from sheetanim.io.images import write_png
    from sheetanim.motion import DEFAULT_MOTIONS, default_motion
    from sheetanim.registration import register_sheet, registration_overlay, render_silhouette
    from sheetanim.render import FrameRenderer, motion_contact_sheet

    out: Path = args.out
    with FrameRenderer() as renderer:
        image, views, joints = _example_sheet(renderer)
        reg = register_sheet(views, joints, renderer=renderer)
        print("registered the example: IoU " + ", ".join(
            f"{v} {reg.iou[v]:.3f}" for v in reg.iou) + f" in {reg.seconds:.1f} s")
        for name, pose in reg.poses.items():
            write_png(out / f"registration_{name}.png", registration_overlay(
                image, views[name], pose, render_silhouette(reg.mesh, pose, renderer),
                reg.joints[name]))
        mesh = reg.mesh
        for name in DEFAULT_MOTIONS:
            motion = default_motion(name, mesh.skeleton)
            write_png(out / f"{name}_contact_sheet.png",
                      motion_contact_sheet(mesh, motion, renderer=renderer))
        walk = _cycles(default_motion("walk", mesh.skeleton), args.cycles)
        report = _animate(args, out, image, views, joints, reg, walk, renderer)
    print(f"wrote {len(DEFAULT_MOTIONS)} contact sheets, the registration overlays and "
          f"{report.frames} animation frames ({report.fps:.1f} frames/s) with an MP4, a GIF "
          f"and a contact sheet to {out}")
    return 0


def glasses_strokes(joints) -> list:
    """A detail for the demo: round glasses over the front view's eyes (sheet pixels)."""
    import numpy as np

    from sheetanim.strokes import Stroke

    head = np.asarray(joints["front"].get("head"), float)
    top = np.asarray(joints["front"].get("head_top"), float)
    size = float(np.linalg.norm(head - top))  # head centre to crown
    eyes = head + [0.0, -0.36 * size]
    radius, apart = 0.085 * size, 0.16 * size
    t = np.linspace(0.0, 2.0 * np.pi, 33)
    ring = np.column_stack([np.cos(t), np.sin(t)]) * radius
    colour = (0.12, 0.16, 0.45, 1.0)
    strokes = [Stroke.from_points(eyes + [side * apart, 0.0] + ring, 2.5, colour)
               for side in (-1.0, 1.0)]
    bridge = eyes + np.column_stack([np.linspace(-apart + radius, apart - radius, 6),
                                     np.zeros(6) - 0.2 * radius])
    strokes.append(Stroke.from_points(bridge, 2.5, colour))
    return strokes


def _cycles(motion, cycles: int):
    """The motion repeated ``cycles`` times, each repeat starting where the last ended."""
    import numpy as np

    from sheetanim.motion import Motion

    cycles = max(1, int(cycles))
    step = motion.root_positions[-1] - motion.root_positions[0]
    step = step + (motion.root_positions[1] - motion.root_positions[0])
    roots = np.concatenate([motion.root_positions + k * step * [1, 0, 1]
                            for k in range(cycles)])
    return Motion(motion.skeleton, np.concatenate([motion.rotations] * cycles), roots,
                  motion.fps)


def _animate(args, out: Path, image, views, joints, reg, walk, renderer):
    from sheetanim.animation import ExportOptions, export_animation, job_from_project
    from sheetanim.io.frame_writers import frame_path, read_frames, sprite_sheet
    from sheetanim.io.images import write_png
    from sheetanim.project import Project
    from sheetanim.render import CameraPath, contact_sheet_frames

    project = Project("hero", dict(views), dict(joints),
                      registration=reg.to_record(), registered_mesh=reg.mesh)
    job = job_from_project(project, walk, size=(args.size, args.size),
                           camera=CameraPath.orbit(0.0, 360.0, 8.0), style=args.style,
                           sheet_image=image, details=[("front", glasses_strokes(reg.joints))],
                           renderer=renderer)
    report = export_animation(job, out / "animation",
                              ExportOptions(("png", "mp4", "gif"), layers=True),
                              workers=args.workers, renderer=renderer)
    picks = [int(f) for f in contact_sheet_frames(walk.frames, 24)]
    paths = [frame_path(out / "animation", "composite", f) for f in picks]
    sheet = sprite_sheet(read_frames(paths), len(paths), columns=8,
                         labels=[str(f) for f in picks])
    write_png(out / "animation_contact_sheet.png", sheet)
    return report
