"""``sheetanim pose STICK.json``: drawn stick figures lifted to 3D key poses (and a motion)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``pose`` command (stick figures to 3D poses, BVH)."""
    p = commands.add_parser(
        "pose", help="lift drawn stick figures to 3D key poses",
        description="Lift the stick figures of a JSON (or SVG) file to 3D poses: bone "
                    "lengths give each bone's depth, thickness cues, ranges of motion and "
                    "the previous key pose its sign. Optionally write the key poses as a "
                    "BVH motion.")
    p.add_argument("stick", type=Path, metavar="STICK.json")
    p.add_argument("--json", action="store_true",
                   help='print {"frames": [{"joints": {name: [x, y, z]}}], "seconds": s}, '
                        "metres, x right, y up, z toward the viewer, pelvis at 0")
    p.add_argument("--bvh", type=Path, metavar="OUT.bvh", help="write the key poses as a motion")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second of the BVH")
    p.add_argument("--keys-every", type=float, default=1.0, metavar="SECONDS",
                   help="seconds between key poses (default 1)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run ``sheetanim pose`` with the parsed ``args``; the exit status."""
    from sheetanim.errors import InputError
    from sheetanim.io.stick_figure_file import read_stick_figures
    from sheetanim.motion import key_poses_motion, key_times, lift_stick_figures

    if not (args.keys_every > 0):
        raise InputError(f"expected a positive number of seconds, got {args.keys_every}",
                         argument="--keys-every")
    if not (args.fps > 0):
        raise InputError(f"expected a positive frame rate, got {args.fps}", argument="--fps")
    stick = read_stick_figures(args.stick)
    try:
        poses = lift_stick_figures(stick.frames, bone_lengths=stick.bone_lengths or None,
                                   pixels_per_metre=stick.pixels_per_metre)
    except InputError as error:
        raise InputError(error.message, path=args.stick) from None
    seconds = float(key_times(len(poses), keys_every=args.keys_every)[-1])
    if args.bvh:
        from sheetanim.io.bvh import write_bvh
        from sheetanim.motion import motion_to_bvh

        motion = key_poses_motion(poses, keys_every=args.keys_every, fps=args.fps)
        write_bvh(args.bvh, motion_to_bvh(motion))
    if args.json:
        frames = [{"joints": {n: [round(float(v), 6) for v in p]
                              for n, p in zip(pose.names, pose.positions, strict=True)}}
                  for pose in poses]
        print(json.dumps({"frames": frames, "seconds": seconds}))
        return 0
    for pose in poses:
        notes = [f"ambiguous: {', '.join(pose.ambiguous)}"] if pose.ambiguous else []
        notes += [f"{c.kind} {c.joint} ({c.degrees:.0f} deg out of range)"
                  for c in pose.corrections]
        print(f"frame {pose.frame}: {len(pose.names)} joints, "
              f"{pose.pixels_per_metre:.1f} px/m" + (f"; {'; '.join(notes)}" if notes else ""))
    print(f"{len(poses)} key poses over {seconds:g} s")
    if args.bvh:
        print(f"wrote motion: {args.bvh}")
    return 0
