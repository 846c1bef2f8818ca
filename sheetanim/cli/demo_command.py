"""``sheetanim demo --out DIR``: register the bundled example character and animate it."""

from __future__ import annotations

import argparse
from pathlib import Path

import sheetanim

_EXAMPLES = Path(sheetanim.__file__).resolve().parents[1] / "examples"


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("demo", help="register and animate the bundled example",
                            description="Register the bundled example sheet (examples/) and "
                            "render its bone curves for the bundled motions into DIR.")
    p.add_argument("--out", type=Path, default=Path("out/demo"), metavar="DIR")
    p.add_argument("--size", type=int, default=512, help="frame size in pixels")
    p.set_defaults(run=run)


def _example_sheet(renderer):
    """The bundled sheet's image, views and joints: from examples/ in a checkout, else made."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.sheet_tracing import trace_views

    sheet = _EXAMPLES / "hero_sheet.png"
    if sheet.is_file():
        image = read_sheet_image(sheet)
        views = trace_views(image, source=str(sheet))
        return image, views, read_joints_file(_EXAMPLES / "hero_joints.json")
    from sheetanim.examples import bundled_example_sheet

    generated = bundled_example_sheet(renderer)
    return generated.image, trace_views(generated.image), dict(generated.joints)


def run(args: argparse.Namespace) -> int:
    from sheetanim.camera import Camera
    from sheetanim.contact_sheet import motion_contact_sheet
    from sheetanim.curve_drawing import draw_bone_curves
    from sheetanim.default_motions import DEFAULT_MOTIONS, default_motion
    from sheetanim.frame_geometry import iter_frame_geometry
    from sheetanim.io.images import write_png
    from sheetanim.registration import register_sheet
    from sheetanim.registration_overlay import registration_overlay
    from sheetanim.render import FrameRenderer
    from sheetanim.shape_fitting import render_silhouette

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
        walk = default_motion("walk", mesh.skeleton)
        height = float(mesh.vertices[:, 1].max() - mesh.vertices[:, 1].min())

        def follow(frame, vertices):
            return Camera.orthographic_view(walk.root_positions[frame], 0.6 * height, 30.0, 5.0,
                                            args.size, args.size)

        for geometry in iter_frame_geometry(mesh, walk, follow, renderer=renderer):
            write_png(out / "walk" / f"frame_{geometry.frame:04d}.png",
                      draw_bone_curves(geometry.curves, thickness=2))
    print(f"wrote {len(DEFAULT_MOTIONS)} contact sheets, the registration overlays and "
          f"{walk.frames} walk frames to {out}")
    return 0
