"""``sheetanim motion FILE.bvh``: what a motion file holds and how it maps onto the skeleton."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``motion`` command (a BVH file's joints mapped onto the skeleton)."""
    p = commands.add_parser(
        "motion", help="inspect and retarget a BVH motion",
        description="Read a BVH file, map its joints onto sheetanim's skeleton and retarget it.")
    p.add_argument("bvh", type=Path, metavar="FILE.bvh")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--positions", type=Path, metavar="OUT.npz",
                   help="write retargeted joint positions (frames, joints, 3), metres, Y up")
    p.add_argument("--preview", type=Path, metavar="OUT.png",
                   help="write a contact sheet of frames drawn as the template's bone curves")
    p.add_argument("--mapping", type=Path, metavar="MAP.json",
                   help="joint names {canonical: source} that override the automatic mapping")
    p.add_argument("--frames", type=int, default=12, help="frames on the contact sheet")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run ``sheetanim motion`` with the parsed ``args``; the exit status."""
    from sheetanim.io.bvh import read_bvh
    from sheetanim.io.joint_mapping import read_joint_mapping
    from sheetanim.motion import map_joint_names, retarget

    source = read_bvh(args.bvh)
    user = read_joint_mapping(args.mapping) if args.mapping else None
    # The same mapping `render` and the application use (rest offsets pick among spines).
    mapping = map_joint_names(source.names, source.parents, user, offsets=source.offsets)
    result = retarget(source, mapping=mapping)
    motion = result.motion
    if args.positions:
        from sheetanim.io.joint_positions import write_joint_positions

        write_joint_positions(args.positions, motion.positions, motion.skeleton.names,
                              motion.fps)
    if args.preview:
        from sheetanim.io.images import write_png
        from sheetanim.render import motion_contact_sheet
        from sheetanim.template import load_template

        write_png(args.preview, motion_contact_sheet(load_template(), motion, count=args.frames))
    summary = {
        "frames": source.frames,
        "fps": source.fps,
        "source_joints": len(source.names),
        "mapping": dict(mapping.mapping),
        "unmapped": list(mapping.unmapped),
    }
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{args.bvh}: {summary['frames']} frames at {summary['fps']:g} fps, "
          f"{summary['source_joints']} joints, up axis {result.up_axis}")
    width = max(len(n) for n in motion.skeleton.names)
    for name in motion.skeleton.names:
        print(f"  {name:<{width}}  <- {mapping.mapping.get(name, '(placed along its chain)')}")
    if mapping.unmapped:
        print(f"unmapped source joints ({len(mapping.unmapped)}): {', '.join(mapping.unmapped)}")
    for label, path in (("positions", args.positions), ("preview", args.preview)):
        if path:
            print(f"wrote {label}: {path}")
    return 0
