"""Flicker of the default walk with and without temporal smoothing, and its cost.

Flicker of the default walk with temporal smoothing off, on (default) and on since the strokes were
made, and what smoothing costs per frame.

Usage: ``PYOPENGL_PLATFORM=egl .venv/bin/python benchmarks/bench_flicker.py [--sizes 512 1024]``.
Prints, per frame size, a table (flicker, off/this ratio, fidelity, reused share of bones,
stroke-stage ms per frame, and ``smooth_frame``'s own ms per frame: its time with the
synthesis it calls taken out) for the bundled example walking, seen from 30 degrees, one
smoothing run over the whole walk; writes benchmarks/results/flicker.json.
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

    import sheetanim.animation._frames as animation
    from sheetanim.strokes import summarize_flicker

    seconds = {"synthesis": 0.0, "smooth_frame": 0.0}
    make, smooth = animation._bone_synthesis, animation.smooth_frame

    def timed(key, function):
        def call(*args, **kwargs):
            t = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                seconds[key] += time.perf_counter() - t

        return call

    animation._bone_synthesis = lambda *args: timed("synthesis", make(*args))
    animation.smooth_frame = timed("smooth_frame", smooth)
    try:
        frames, fids, reused, strokes_seconds = walk_frames(project, renderer, size=size,
                                                            smoothing=smoothing)
    finally:
        animation._bone_synthesis, animation.smooth_frame = make, smooth
    summary = summarize_flicker(frames)
    n = len(frames)
    return {"flicker": summary.mean, "counted_share": summary.counted_share,
            "fidelity_mean": float(fids.mean()), "fidelity_min": float(fids.min()),
            "reused_share": reused, "strokes_ms_per_frame": 1e3 * strokes_seconds / n,
            "synthesis_ms_per_frame": 1e3 * seconds["synthesis"] / n,
            "smoothing_own_ms_per_frame":
                1e3 * (seconds["smooth_frame"] - seconds["synthesis"]) / n,
            "frames": n}


def main() -> None:
    """Run the benchmark and write its results."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[512, 1024])
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "flicker.json"))
    args = parser.parse_args()

    from animation_fixtures import registered_example

    from sheetanim.io.atomic import atomic_path
    from sheetanim.render import FrameRenderer
    from sheetanim.strokes import SmoothingOptions

    default = SmoothingOptions()
    other = "strokes" if default.since == "previous" else "previous"
    runs = {"off": None, f"default (since {default.since})": default,
            f"since {other}": SmoothingOptions(since=other)}
    record = {"motion": "walk", "camera_azimuth": 30.0, "sizes": {}}
    with FrameRenderer() as renderer:
        project, _ = registered_example(renderer)
        _run(project, renderer, 128, default)  # compile and warm up before timing
        for size in args.sizes:
            results = {name: _run(project, renderer, size, options)
                       for name, options in runs.items()}
            off = results["off"]["flicker"]
            print(f"default walk, {size} px, {results['off']['frames']} frames")
            print(f"{'smoothing':24s} {'flicker':>8s} {'off/this':>8s} {'fidelity':>8s} "
                  f"{'reused':>7s} {'strokes ms':>10s} {'smooth own ms':>13s}")
            for name, r in results.items():
                r["ratio_off_over_this"] = off / r["flicker"] if r["flicker"] > 0 else None
                ratio = f"{r['ratio_off_over_this']:.2f}" if r["ratio_off_over_this"] else "-"
                print(f"{name:24s} {r['flicker']:8.4f} {ratio:>8s} {r['fidelity_mean']:8.4f} "
                      f"{r['reused_share']:7.2f} {r['strokes_ms_per_frame']:10.1f} "
                      f"{r['smoothing_own_ms_per_frame']:13.2f}")
            record["sizes"][str(size)] = results
    with atomic_path(Path(args.out), ".json") as tmp:
        Path(tmp).write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
