"""Whole registration of a 2000 px model sheet: tracing, joints, pose matching, shape fitting.

Run from the repository root: ``.venv/bin/python benchmarks/bench_register_sheet.py``.
Generates the 'hero' sheet with its side view in a stride at 2000 px height (plus a same-pose
'heavy' sheet), then times what ``sheetanim init`` + ``sheetanim register`` compute: tracing
the views from the image and :func:`sheetanim.registration.register_sheet` with the true
joints, after one warm-up run, median of three. The issue's goal: <= 3 s for registration.
Prints a table and writes ``benchmarks/results/register_sheet.json``.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from sheetanim.examples import generate_model_sheet
from sheetanim.examples.character_design import CharacterDesign
from sheetanim.registration import register_sheet
from sheetanim.render import FrameRenderer
from sheetanim.sheet import trace_views
from sheetanim.template import load_template

ROOT = Path(__file__).resolve().parents[1]
CASES = (("hero", "stride"), ("heavy", "front"))
RUNS = 3


def main() -> None:
    """Run the benchmark and write its results."""
    template = load_template()
    rows = []
    with FrameRenderer() as renderer:
        for preset, side_pose in CASES:
            # height_px is the figure; the sheet is about 1.26 times taller: 1590 -> ~2000 px.
            sheet = generate_model_sheet(CharacterDesign.preset(preset), height_px=1590,
                                         side_pose=side_pose, renderer=renderer)
            times = {"trace": [], "joints": [], "pose": [], "shape": [], "register": []}
            for run in range(RUNS + 1):
                t0 = time.perf_counter()
                views = trace_views(sheet.image)
                trace = time.perf_counter() - t0
                reg = register_sheet(views, sheet.joints, template=template, renderer=renderer)
                if run == 0:
                    continue
                times["trace"].append(trace)
                for stage, seconds in reg.stages.items():
                    times[stage].append(seconds)
                times["register"].append(reg.seconds)
            row = {"sheet": f"{preset} ({side_pose} side)",
                   "size_px": list(sheet.image.shape[1::-1]),
                   "iou": {k: round(v, 4) for k, v in reg.iou.items()}}
            row.update({f"{k}_s": statistics.median(v) for k, v in times.items()})
            rows.append(row)
    print(f"registration of ~2000 px sheets, median of {RUNS} runs after a warm-up (seconds)")
    header = ("sheet", "size", "trace", "joints", "pose", "shape", "register", "IoU f/s")
    print("".join(f"{h:>14}" for h in header))
    for r in rows:
        cells = [r["sheet"].split()[0], "x".join(map(str, r["size_px"])),
                 *(f"{r[k + '_s']:.2f}" for k in ("trace", "joints", "pose", "shape", "register")),
                 f"{r['iou']['front']:.3f}/{r['iou']['side']:.3f}"]
        print("".join(f"{c:>14}" for c in cells))
    result = {"machine": f"{platform.machine()}, {os.cpu_count()} CPUs", "goal_s": 3.0,
              "note": "register = joints + pose + shape (register_sheet); trace is init's part",
              "rows": rows}
    out = ROOT / "benchmarks" / "results" / "register_sheet.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
