"""``sheetanim demo --out DIR``: render the bundled example into a folder."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("demo", help="render the bundled example",
                            description="Render the template character's bone curves for the "
                            "bundled motions into DIR.")
    p.add_argument("--out", type=Path, default=Path("out/demo"), metavar="DIR")
    p.add_argument("--size", type=int, default=512, help="frame size in pixels")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from sheetanim.bone_curves import extract_bone_curves
    from sheetanim.camera import Camera
    from sheetanim.contact_sheet import motion_contact_sheet
    from sheetanim.curve_drawing import draw_bone_curves
    from sheetanim.default_motions import DEFAULT_MOTIONS, default_motion
    from sheetanim.io.images import write_png
    from sheetanim.render import FrameRenderer
    from sheetanim.skinning import skin
    from sheetanim.template import load_template

    mesh = load_template()
    out: Path = args.out
    with FrameRenderer() as renderer:
        for name in DEFAULT_MOTIONS:
            motion = default_motion(name, mesh.skeleton)
            write_png(out / f"{name}_contact_sheet.png",
                      motion_contact_sheet(mesh, motion, renderer=renderer))
        walk = default_motion("walk", mesh.skeleton)
        verts = skin(mesh, walk.rotations, walk.root_positions)
        for f, v in enumerate(verts):
            centre = walk.root_positions[f]
            cam = Camera.orthographic_view(centre, 1.0, 30.0, 5.0, args.size, args.size)
            curves = extract_bone_curves(renderer.render(v, mesh.faces, mesh.face_bones, cam))
            write_png(out / "walk" / f"frame_{f:04d}.png", draw_bone_curves(curves))
    print(f"wrote {len(DEFAULT_MOTIONS)} contact sheets and {walk.frames} walk frames to {out}")
    return 0
