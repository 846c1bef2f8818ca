"""Flicker of the default walk with temporal smoothing off and on, and the cost of smoothing.

Usage: ``PYOPENGL_PLATFORM=egl .venv/bin/python benchmarks/bench_flicker.py [--size 512]``.
Prints a table (flicker off/on, ratio, fidelity, reused share, stroke-stage ms per frame, and
the share of that stage spent in ``smooth_frame``'s own work, synthesis excluded) for the
bundled example walking, seen from 30 degrees, one smoothing run over the whole walk; writes
benchmarks/results/flicker.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def _run(project, renderer, size, smoothing):
    from flicker_fixtures import walk_frames

    import sheetanim.animation as animation
    from sheetanim.flicker import summarize_flicker

    synthesis = {"seconds": 0.0}
    make = animation._bone_synthesis

    def timed_synthesis(style, options):
        inner = make(style, options)

        def synthesize(curves):
            t = time.perf_counter()
            try:
                return inner(curves)
            finally:
                synthesis["seconds"] += time.perf_counter() - t

        return synthesize

    animation._bone_synthesis = timed_synthesis
    try:
        frames, fids, reused, seconds = walk_frames(project, renderer, size=size,
                                                    smoothing=smoothing)
    finally:
        animation._bone_synthesis = make
    summary = summarize_flicker(frames)
    n = len(frames)
    return {"flicker": summary.mean, "counted_share": summary.counted_share,
            "fidelity_mean": float(fids.mean()), "fidelity_min": float(fids.min()),
            "reused_share": reused, "strokes_ms_per_frame": 1e3 * seconds / n,
            "synthesis_ms_per_frame": 1e3 * synthesis["seconds"] / n,
            "smoothing_own_ms_per_frame": 1e3 * (seconds - synthesis["seconds"]) / n,
            "frames": n}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "flicker.json"))
    args = parser.parse_args()

    from animation_fixtures import registered_example

    from sheetanim.io.atomic import atomic_path
    from sheetanim.render import FrameRenderer
    from sheetanim.temporal_smoothing import SmoothingOptions

    runs = {"off": None, "on": SmoothingOptions(),
            "on, frame to frame": SmoothingOptions(since="previous")}
    with FrameRenderer() as renderer:
        project, _ = registered_example(renderer)
        results = {name: _run(project, renderer, args.size, options)
                   for name, options in runs.items()}
    off = results["off"]["flicker"]
    print(f"default walk, {args.size} px, {results['off']['frames']} frames")
    print(f"{'smoothing':20s} {'flicker':>8s} {'off/on':>7s} {'fidelity':>8s} {'reused':>7s} "
          f"{'strokes ms':>10s} {'smooth ms':>9s}")
    for name, r in results.items():
        r["ratio_off_over_this"] = off / r["flicker"] if r["flicker"] > 0 else None
        ratio = f"{r['ratio_off_over_this']:.2f}" if r["ratio_off_over_this"] else "-"
        print(f"{name:20s} {r['flicker']:8.4f} {ratio:>7s} {r['fidelity_mean']:8.4f} "
              f"{r['reused_share']:7.2f} {r['strokes_ms_per_frame']:10.1f} "
              f"{r['smoothing_own_ms_per_frame']:9.1f}")
    record = {"size": args.size, "motion": "walk", "camera_azimuth": 30.0, "runs": results}
    with atomic_path(Path(args.out), ".json") as tmp:
        Path(tmp).write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
