"""Round-trip fidelity: how closely each sheet's own frames reproduce its drawing.

Run from the repository root: ``.venv/bin/python benchmarks/bench_fidelity.py [--only NAME]``.
For every sheet in ``../shared/data`` (AnimatedDrawings char1-4 with their ``char_cfg.yaml``
joints, the 3D characters' toon model sheets with the joints of ``views_joints.json``, the
LPC townsman, Sita front-only) and the bundled example: trace, register, then render each
view's registered pose through its own camera (:func:`sheetanim.animation.sheet_pose_job`,
what ``sheetanim render --pose sheet`` writes) and hold it over the drawn view
(:func:`sheetanim.appearance.round_trip_fidelity`): silhouette IoU, line recall and
precision (of all lines, and of the interior lines alone: "in rec", "in pre"), colour share.
A frame of the front pose turned 30 degrees has no drawing to be
held against: its palette share (fill pixels within Delta E 10 of a drawn fill colour;
blurred fill boundaries are colours nobody drew) is reported beside it.

Prints a table, writes ``benchmarks/results/fidelity.json`` and, for the worst views,
``benchmarks/results/fidelity/NAME_VIEW.png``: drawing | frame | difference
(:func:`sheetanim.appearance.fidelity_picture`), and ``NAME_30.png``, the turned frame.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the 3D characters' true joints: tests/ground_truth_3d.py
DATA = Path(os.environ.get("SHEETANIM_SHARED_DATA", ROOT.parent / "shared" / "data"))
RESULTS = ROOT / "benchmarks" / "results"
WORST_PICTURES = 6


def _views_joints(folder: Path, names: dict[str, str], views) -> dict:
    """ViewJoints of the front and side views from a ``views_joints.json``."""
    from tests.ground_truth_3d import sheet_view_joints

    return sheet_view_joints(json.loads((folder / "views_joints.json").read_text()), names,
                             views)


def sheets() -> dict[str, tuple[Path, object, tuple[str, ...] | None]]:
    """``{name: (image, joints (path, callable or None), views)}`` of every sheet found."""
    from tests.ground_truth_3d import KAYKIT_JOINTS, ROBOT_JOINTS

    out = {"example": (ROOT / "examples" / "hero_sheet.png",
                       ROOT / "examples" / "hero_joints.json", None)}
    drawings = DATA / "drawings" / "animateddrawings"
    for n in range(1, 5):
        folder = drawings / f"char{n}"
        out[f"char{n}"] = (folder / "texture.png", folder / "char_cfg.yaml", ("front",))
    for folder in sorted((DATA / "characters3d").glob("*/rendered")):
        name = folder.parent.name
        sheet = next(folder.glob("*_model_sheet_front_side.png"), None)
        names = ROBOT_JOINTS if "robot" in name else KAYKIT_JOINTS
        if sheet is not None:
            out[name] = (sheet, (folder, names), ("front", "side"))
    out["lpc_townsman"] = (DATA / "sheets" / "lpc_townsman"
                           / "lpc_townsman_model_sheet_front_side_x8.png", None,
                           ("front", "side"))
    out["sita"] = (DATA / "sheets" / "morevna_sita_front_only" / "rendered"
                   / "sita_front_1920x1080.png", None, ("front",))
    return {k: v for k, v in out.items() if v[0].is_file()}


def register(name: str, entry, renderer):
    """``(project, image, registration seconds)`` of one sheet."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.project import Project
    from sheetanim.registration import register_sheet
    from sheetanim.sheet import trace_views

    path, joints_from, views = entry
    image = read_sheet_image(path)
    boxes = None
    if isinstance(joints_from, tuple):  # two crops of one size side by side: split in half
        half = image.shape[1] // 2
        boxes = {"front": (0, 0, half, image.shape[0]),
                 "side": (half, 0, 2 * half, image.shape[0])}
    traced = trace_views(image, views=views, boxes=boxes, source=str(path))
    if isinstance(joints_from, Path):
        joints = dict(read_joints_file(joints_from))
    elif isinstance(joints_from, tuple):
        joints = _views_joints(joints_from[0], joints_from[1], traced)
    else:
        joints = {}
    start = time.perf_counter()
    reg = register_sheet(traced, joints, renderer=renderer)
    project = Project(name, dict(traced), {k: v for k, v in joints.items() if k in traced},
                      registration=reg.to_record(), registered_mesh=reg.mesh)
    return project, image, time.perf_counter() - start


def one_frame(job, renderer):
    """The job's first frame's layers."""
    from sheetanim.animation import iter_animation_frames

    return next(iter_animation_frames(job, range(*job.frame_range), renderer=renderer))


def turned_frame(project, image, renderer, azimuth: float = 30.0):
    """The front view's pose seen from ``azimuth`` degrees, at the front box's height."""
    from sheetanim.animation import job_from_project, sheet_pose_motion
    from sheetanim.render import CameraPath

    view = project.views["front"]
    side = int(view.box[3] - view.box[1])
    job = job_from_project(project, sheet_pose_motion(project, "front"), size=(side, side),
                           camera=CameraPath.fixed(azimuth), sheet_image=image,
                           smoothing=None, renderer=renderer)
    return one_frame(job, renderer)


def measure(name: str, entry, renderer, pictures: Path | None) -> dict:
    """Register one sheet and hold each view's round-trip frame over it."""
    from sheetanim.animation import sheet_pose_job
    from sheetanim.appearance import fidelity_picture, palette_share, round_trip_fidelity
    from sheetanim.io.images import write_png

    project, image, seconds = register(name, entry, renderer)
    result = {"register_s": round(seconds, 2), "views": {}}
    drawings = {}
    for view_name, view in project.views.items():
        start = time.perf_counter()
        frame = one_frame(sheet_pose_job(project, view_name, renderer=renderer,
                                         sheet_image=image, smoothing=None), renderer)
        x0, y0, x1, y1 = (int(v) for v in view.box)
        drawing = image[y0:y1, x0:x1]
        fidelity = round_trip_fidelity(drawing, view.mask, frame.composite, frame.colour)
        record = fidelity.to_record()
        record["registration_iou"] = round(project.registration["iou"][view_name], 4)
        record["frame_s"] = round(time.perf_counter() - start, 2)
        result["views"][view_name] = record
        drawings[view_name] = (drawing, view.mask, frame)
    turned = turned_frame(project, image, renderer)
    drawing, mask, _ = drawings["front"]
    if turned.colour is not None:
        result["turned_30_palette_share"] = round(palette_share(drawing, mask, turned.colour),
                                                  4)
    if pictures is not None:
        for view_name, (drawing, mask, frame) in drawings.items():
            write_png(pictures / f"{name}_{view_name}.png",
                      fidelity_picture(drawing, mask, frame.composite, frame.colour))
        alpha = turned.composite[..., 3:] / 255.0
        write_png(pictures / f"{name}_30.png", np.rint(
            turned.composite[..., :3] * alpha + 255.0 * (1.0 - alpha)).astype(np.uint8))
    return result


def shortfall(record: dict) -> float:
    """How far a view is from the issue's goals (0 when it meets them all)."""
    goals = {"iou": 0.97, "line_recall": 0.90, "line_precision": 0.90, "colour_share": 0.95}
    return sum(max(0.0, goal - record[key]) for key, goal in goals.items())


def main(argv=None) -> int:
    """Measure every sheet found (or ``--only`` those), print and write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", metavar="NAME",
                        help="measure only this sheet (repeatable)")
    parser.add_argument("--out", type=Path, default=RESULTS / "fidelity.json")
    parser.add_argument("--pictures", type=Path, default=RESULTS / "fidelity")
    args = parser.parse_args(argv)
    from sheetanim.errors import InputError
    from sheetanim.render import FrameRenderer

    found = sheets()
    chosen = {k: v for k, v in found.items() if not args.only or k in args.only}
    if not chosen:
        print(f"no sheets (of {', '.join(found)}) to measure", file=sys.stderr)
        return 2
    staging = args.pictures / ".all"
    staging.mkdir(parents=True, exist_ok=True)
    results = {}
    with FrameRenderer() as renderer:
        for name, entry in chosen.items():
            start = time.perf_counter()
            try:
                results[name] = measure(name, entry, renderer, staging)
            except InputError as error:  # a sheet the tracing refuses is a result too
                results[name] = {"error": str(error)}
            print(f"{name}: {time.perf_counter() - start:.1f} s", file=sys.stderr)
    print(f"{'sheet':18s} {'view':5s} {'IoU':>6s} {'recall':>6s} {'prec':>6s} {'colour':>6s} "
          f"{'in rec':>6s} {'in pre':>6s} {'reg IoU':>7s} {'30deg palette':>13s}")
    rows = []
    for name, result in results.items():
        if "error" in result:
            print(f"{name:18s} not measured: {result['error']}")
        for view, r in result.get("views", {}).items():
            rows.append((shortfall(r), name, view))
            turned = result.get("turned_30_palette_share", float("nan")) if view == "front" \
                else float("nan")
            print(f"{name:18s} {view:5s} {r['iou']:6.3f} {r['line_recall']:6.3f} "
                  f"{r['line_precision']:6.3f} {r['colour_share']:6.3f} "
                  f"{r['interior_recall']:6.3f} {r['interior_precision']:6.3f} "
                  f"{r['registration_iou']:7.3f} {turned:13.3f}")
    worst = sorted(rows, reverse=True)[:WORST_PICTURES]
    for _, name, view in worst:
        for picture in (f"{name}_{view}.png", f"{name}_30.png"):
            if (staging / picture).is_file():
                (staging / picture).replace(args.pictures / picture)
    for leftover in staging.iterdir():
        leftover.unlink()
    staging.rmdir()
    print("worst: " + ", ".join(f"{n} {v} (short by {s:.2f})" for s, n, v in worst))
    previous = json.loads(args.out.read_text()) if args.out.is_file() and args.only else {}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"sheets": {**previous.get("sheets", {}), **results},
                                    "worst": [f"{n}_{v}" for _, n, v in worst]},
                                   indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
