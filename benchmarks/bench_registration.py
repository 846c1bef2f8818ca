"""Time of shape fitting on a 2000 px model sheet (SheetAnim section 4.2).

Run from the repository root: ``.venv/bin/python benchmarks/bench_registration.py``.
Generates a sheet with :mod:`sheetanim.examples.sheet_generator` (2016 px tall: figure 1600 px in
the front view, side view in a stride), takes its true view poses in place of pose matching,
and times :func:`sheetanim.registration.fit_shape` (one shared renderer, after one warm-up
run), reporting the median of three runs, the IoU per view and the flipped faces. The issue's
budget is 3 s for the whole registration including pose matching. Writes
``benchmarks/results/registration.json``.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from sheetanim.examples.character_design import CharacterDesign
from sheetanim.examples.sheet_generator import generate_model_sheet
from sheetanim.io.atomic import atomic_path
from sheetanim.registration import fit_shape
from sheetanim.render import FrameRenderer
from sheetanim.template import load_template

ROOT = Path(__file__).resolve().parents[1]


def sheet_views(sheet) -> dict:
    """(SheetView, true ViewPose) per view of a generated sheet."""
    return {name: (view, sheet.poses[name]) for name, view in sheet.true_views.items()}


def main() -> None:
    """Run the benchmark and write its results."""
    template = load_template()
    with FrameRenderer() as renderer:
        sheet = generate_model_sheet(CharacterDesign.preset("hero"), height_px=1600,
                                     side_pose="stride", renderer=renderer)
        views = sheet_views(sheet)
        fit_shape(template, views, renderer=renderer)
        runs = [fit_shape(template, views, renderer=renderer) for _ in range(3)]
    seconds = [r.seconds for r in runs]
    result = {
        "sheet_size": list(sheet.size),
        "median_seconds": statistics.median(seconds),
        "seconds": seconds,
        "iou": runs[-1].iou,
        "flipped_faces": runs[-1].flipped_faces,
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
    }
    print(f"shape fitting, {sheet.size[0]}x{sheet.size[1]} sheet: median "
          f"{result['median_seconds']:.2f} s over {len(seconds)} runs "
          f"({', '.join(f'{s:.2f}' for s in seconds)}); IoU "
          + ", ".join(f"{k} {v:.4f}" for k, v in result["iou"].items())
          + f"; flipped faces {result['flipped_faces']}")
    with atomic_path(ROOT / "benchmarks" / "results" / "registration.json", ".json") as tmp:
        Path(tmp).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
