"""Frames in new poses against ground truth: the 3D characters' own rigs and clips.

Run from the repository root:
``.venv/bin/python benchmarks/bench_ground_truth.py [--only NAME] [--frames 8] [--scale 0.5]``.

For every character of ``../shared/data/characters3d`` (KayKit knight, mage, barbarian, the
Quaternius robot): its model sheet (front + side renders) registered with the true joints of
``views_joints.json`` (:func:`tests.ground_truth_3d.register_character`), then its own walk and
one lively clip (the KayKit ``Walking_A`` and ``Cheer``; the robot has only ``Robot_Dance``)
on both sides:

* the truth: the ``.glb`` posed by the clip (linear blend skinning of its own skin) and
  rendered as ``rendered/`` was (flat texture colours, thin outline, same scale and crop; the
  rest pose reproduces the provided renders at IoU 0.995-0.999, colour share 0.97-0.996);
* sheetanim: the clip retargeted onto the registered skeleton and rendered by the animation
  API (``job_from_project``) through the same camera, anchored once per clip at the first
  frame's hip centre (:mod:`tests.ground_truth_frames`);

at azimuths 0, 30 and 90 degrees, ``--frames`` frames spread over each clip. Per frame:
silhouette IoU, colour share (truth fill pixels within Delta E 10), drawn-line recall and
precision, and IoU per body part (the truth's bones mapped to canonical parts against
sheetanim's bone pass). Prints medians and worst cases, writes
``benchmarks/results/ground_truth.json`` and, per clip, its worst frame and its worst at 0 or
30 degrees as ``benchmarks/results/ground_truth/NAME_CLIP_AZIMUTH_FRAME.png`` (truth |
sheetanim | difference | truth parts | sheetanim parts, joints as dots).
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
sys.path.insert(0, str(ROOT))
DATA = Path(os.environ.get("SHEETANIM_SHARED_DATA", ROOT.parent / "shared" / "data"))
RESULTS = ROOT / "benchmarks" / "results"
CLIPS = {"quaternius_robot": ("Robot_Dance",)}
KAYKIT_CLIPS = ("Walking_A", "Cheer")
AZIMUTHS = (0.0, 30.0, 90.0)
FPS = 30.0
#: The issues' goals at 0 and 30 degrees: medians over frames.
GOALS = {"iou": 0.90, "colour_share": 0.90, "limb_part_iou": 0.80}
LIMBS = ("upper_arm", "forearm", "hand", "thigh", "shin", "foot")
MEASURES = ("iou", "colour_share", "line_recall", "line_precision")


def summary(records: list[dict]) -> dict:
    """Median and worst of each measure and each part over ``records`` (frames)."""
    out = {}
    for key in MEASURES:
        values = np.array([r[key] for r in records])
        out[key] = {"median": round(float(np.median(values)), 4),
                    "worst": round(float(values.min()), 4)}
    parts: dict[str, list[float]] = {}
    for r in records:
        for name, value in r["parts"].items():
            parts.setdefault(name, []).append(value)
    out["parts"] = {name: {"median": round(float(np.median(v)), 4),
                           "worst": round(float(np.min(v)), 4), "frames": len(v)}
                    for name, v in parts.items()}
    limbs = [p["median"] for name, p in out["parts"].items() if name.endswith(LIMBS)]
    out["worst_limb_median"] = round(min(limbs), 4) if limbs else float("nan")
    return out


def score(record: dict) -> float:
    """How far one frame is from the goals (larger is worse), for picking pictures."""
    limbs = [v for k, v in record["parts"].items() if k.endswith(LIMBS)]
    return ((1 - record["iou"]) + (1 - record["colour_share"])
            + (1 - (float(np.mean(limbs)) if limbs else 1.0)))


def measure_character(folder: Path, args, renderer, pictures: Path) -> dict:
    """Register one character and measure its clips; the worst frame of each clip drawn."""
    from sheetanim.io.images import write_png
    from tests.ground_truth_3d import Character, TruthRenderer, register_character
    from tests.ground_truth_frames import clip_frames, measure, picture

    character = Character.load(folder)
    for old in pictures.glob(f"{folder.name}_*.png"):  # an earlier run's worst frames
        old.unlink()
    start = time.perf_counter()
    project, image, traced = register_character(character, renderer)
    result = {"register_s": round(time.perf_counter() - start, 2), "traced": traced,
              "registration_iou": project.registration["iou"], "clips": {}}
    truth = TruthRenderer(character, renderer)
    for clip_name in CLIPS.get(folder.name, KAYKIT_CLIPS):
        clip = character.clip(clip_name)
        last = int(np.floor(clip.duration * FPS))
        frames = np.unique(np.linspace(0, last, args.frames).round().astype(int))
        records, worst = [], {}
        for pair in clip_frames(character, project, image, clip_name, frames, AZIMUTHS,
                                scale=args.scale, truth=truth, renderer=renderer, fps=FPS):
            record = {"frame": pair.frame, "azimuth": pair.azimuth, **measure(pair)}
            records.append(record)
            # The worst frame of all, and the worst at the goals' azimuths (0 and 30).
            for group in {"any", "goal" if pair.azimuth in (0.0, 30.0) else "any"}:
                if score(record) > worst.get(group, (-1.0,))[0]:
                    worst[group] = (score(record), record, picture(pair))
        for _, record, drawn in worst.values():
            write_png(pictures / f"{folder.name}_{clip_name}_{int(record['azimuth'])}_"
                      f"{record['frame']}.png", drawn)
        result["clips"][clip_name] = {
            "frames": [int(f) for f in frames], "per_frame": records,
            "by_azimuth": {str(int(a)): summary([r for r in records if r["azimuth"] == a])
                           for a in AZIMUTHS}}
        print(f"{folder.name} {clip_name}: {time.perf_counter() - start:.0f} s",
              file=sys.stderr)
    return result


def _part(parts: dict, suffix: str) -> str:
    """The worse side's median IoU of the parts ending with ``suffix``, as a column."""
    values = [v["median"] for k, v in parts.items() if k.endswith(suffix)]
    return f"{min(values):6.2f}" if values else f"{'-':>6s}"


def print_table(results: dict) -> None:
    """Medians (worst) per character, clip and azimuth; part IoU medians."""
    print(f"{'character':17s} {'clip':11s} {'az':>3s} {'IoU':>11s} {'colour':>11s} "
          f"{'recall':>6s} {'head':>5s} {'torso':>5s} " + " ".join(f"{p[:6]:>6s}" for p in LIMBS))
    for name, result in results.items():
        for clip, data in result.get("clips", {}).items():
            for az, s in data["by_azimuth"].items():
                parts = s["parts"]
                shown = name if result["traced"] else name + "*"
                print(f"{shown:17s} {clip[:11]:11s} {az:>3s} "
                      f"{s['iou']['median']:5.3f}({s['iou']['worst']:.2f}) "
                      f"{s['colour_share']['median']:5.3f}({s['colour_share']['worst']:.2f}) "
                      f"{s['line_recall']['median']:6.3f} {_part(parts, 'head'):>5s} "
                      f"{_part(parts, 'torso'):>5s} "
                      + " ".join(_part(parts, p) for p in LIMBS))
    print("(medians over frames, worst in brackets; limb columns: the worse side's median; "
          "* registered on the renders' alpha masks: the tracer refused the sheet)")


def goals_met(results: dict) -> dict:
    """For 0 and 30 degrees: each clip's shortfall against :data:`GOALS` (empty: met)."""
    out = {}
    for name, result in results.items():
        for clip, data in result.get("clips", {}).items():
            for az in ("0", "30"):
                s = data["by_azimuth"][az]
                got = {"iou": s["iou"]["median"], "colour_share": s["colour_share"]["median"],
                       "limb_part_iou": s["worst_limb_median"]}
                short = {k: v for k, v in got.items() if not v >= GOALS[k]}
                out[f"{name}/{clip}/{az}"] = short
    return out


def main(argv=None) -> int:
    """Measure every character found (or ``--only`` those), print and write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", metavar="NAME")
    parser.add_argument("--frames", type=int, default=8, help="frames per clip")
    parser.add_argument("--scale", type=float, default=0.5,
                        help="frame pixels per sheet pixel (the sheets are ~770x970)")
    parser.add_argument("--out", type=Path, default=RESULTS / "ground_truth.json")
    parser.add_argument("--pictures", type=Path, default=RESULTS / "ground_truth")
    args = parser.parse_args(argv)
    from sheetanim.render import FrameRenderer

    folders = [f for f in sorted((DATA / "characters3d").glob("*"))
               if (f / "rendered" / "views_joints.json").is_file()
               and (not args.only or f.name in args.only)]
    if not folders:
        print(f"no characters under {DATA / 'characters3d'}", file=sys.stderr)
        return 2
    args.pictures.mkdir(parents=True, exist_ok=True)
    results = {}
    with FrameRenderer() as renderer:
        for folder in folders:
            results[folder.name] = measure_character(folder, args, renderer, args.pictures)
    print_table(results)
    goals = goals_met(results)
    missed = {k: v for k, v in goals.items() if v}
    print(f"goals at 0/30 degrees ({GOALS}): {len(goals) - len(missed)} of {len(goals)} "
          "clip views met; short: " + "; ".join(
              f"{k} " + ",".join(f"{m}={v:.3f}" for m, v in s.items())
              for k, s in missed.items()))
    previous = json.loads(args.out.read_text()) if args.out.is_file() and args.only else {}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(
        {"scale": args.scale, "fps": FPS, "goals": GOALS,
         "characters": {**previous.get("characters", {}), **results},
         "goals_short": goals}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
