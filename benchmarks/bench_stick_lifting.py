"""Stick-figure lifting (issue 14) on key frames of real motion capture.

Run from the repository root: ``.venv/bin/python benchmarks/bench_stick_lifting.py``
(``--quick`` for two views a clip). Shared data is ``../shared/data`` or
``$SHEETANIM_SHARED_DATA``. Prints a table and writes ``benchmarks/results/stick_lifting.json``.

Every shared BVH file is retargeted onto the canonical skeleton and sampled every 0.4 s (key
frames). Each clip is seen from several cameras at random azimuths (0-360 degrees) and
elevations (0-15 degrees, looking down), the same camera for all of a clip's keys. The stick
joints are projected orthographically at 200 px/m and lifted with the true bone lengths (each
key's, from the 3D truth) and the true scale; with coherence a clip's keys are lifted as one
sequence (:func:`lift_stick_figures`). Reported per layer setting (ranges of motion only;
+ coherence; + simulated thickness cues): MPJPE (mm, pelvis aligned) median and mean over
poses, the share of bones whose depth order against their parent is right (where the truth
differs by more than 3 cm), and milliseconds per pose (CPU time of the lifting, so that other
processes on a shared machine count less than in wall time).

Simulated thickness: a drawer who adds one stroke per 10 cm a joint lies nearer than the
figure's farthest joint (thicker = nearer); bones whose ends fall in the same 10 cm step get no
cue and go on to the other layers.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from sheetanim.io.bvh import read_bvh
from sheetanim.motion import (
    STICK_JOINTS,
    StickFigure,
    lift_stick_figure,
    lift_stick_figures,
    retarget,
)

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SHEETANIM_SHARED_DATA", ROOT.parent / "shared" / "data"))
KEY_SECONDS = 0.4
PIXELS_PER_METRE = 200.0
ORDER_CM = 3.0
THICKNESS_STEP = 0.10
SETTINGS = {"ranges": ("ranges",), "ranges+coherence": ("ranges", "coherence"),
            "ranges+coherence+thickness": ("ranges", "coherence", "thickness")}


def key_poses(path: Path) -> np.ndarray | None:
    """(K, 16, 3) stick joints of a clip's key frames, canonical axes, or None (too short)."""
    motion = retarget(read_bvh(path)).motion
    step = max(1, int(round(KEY_SECONDS * motion.fps)))
    keys = np.arange(0, motion.frames, step)
    if len(keys) < 2:
        return None
    index = [motion.skeleton.index(n) for n in STICK_JOINTS]
    return motion.positions[keys][:, index]


def camera(azimuth: float, elevation: float) -> np.ndarray:
    """(3, 3) world-to-camera rotation: turn about up by azimuth, then tilt down."""
    a, e = np.radians(azimuth), np.radians(elevation)
    turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    tilt = np.array([[1, 0, 0], [0, np.cos(e), -np.sin(e)], [0, np.sin(e), np.cos(e)]])
    return tilt @ turn


def drawable_camera(keys: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """A random (azimuth, elevation) from which no bone of any key is drawn under 1 px.

    A bone pointing straight at the camera draws its two joints on one point, which a stick
    figure refuses (and nobody draws); such a view is drawn again.
    """
    parents = StickFigure(STICK_JOINTS, np.arange(32.0).reshape(16, 2)).parents
    while True:
        azimuth, elevation = float(rng.uniform(0, 360)), float(rng.uniform(0, 15))
        seen = (keys - keys[:, :1]) @ camera(azimuth, elevation).T
        drawn = np.linalg.norm(seen[:, 1:, :2] - seen[:, parents[1:], :2], axis=-1)
        if drawn.min() * PIXELS_PER_METRE >= 1.0:
            return azimuth, elevation


def figure_of(points: np.ndarray, frame: int, thickness: bool) -> StickFigure:
    """A drawn figure of camera-frame joints (16, 3), pelvis at 0."""
    pixels = np.column_stack([points[:, 0], -points[:, 1]]) * PIXELS_PER_METRE + 400.0
    counts = None
    if thickness:
        counts = np.floor((points[:, 2] - points[:, 2].min()) / THICKNESS_STEP).astype(int)
    return StickFigure(STICK_JOINTS, pixels, counts, frame)


def bone_lengths(keys: np.ndarray) -> list[dict[str, float]]:
    """Each key's (K, 16, 3) true stick bone lengths, metres (shrugs change the shoulders')."""
    parents = StickFigure(STICK_JOINTS, np.arange(32.0).reshape(16, 2)).parents
    lengths = np.linalg.norm(keys[:, 1:] - keys[:, parents[1:]], axis=-1)
    return [dict(zip(STICK_JOINTS[1:], row.tolist(), strict=True)) for row in lengths]


def score(truth: np.ndarray, lifted: np.ndarray, parents: np.ndarray) -> tuple[float, int, int]:
    """MPJPE (m), right and counted depth orders of one pose."""
    mpjpe = float(np.linalg.norm(truth - lifted, axis=1).mean())
    has = parents >= 0
    true_dz = truth[has, 2] - truth[parents[has], 2]
    lifted_dz = lifted[has, 2] - lifted[parents[has], 2]
    counted = np.abs(true_dz) > ORDER_CM / 100.0
    right = counted & (np.sign(true_dz) == np.sign(lifted_dz))
    return mpjpe, int(right.sum()), int(counted.sum())


def run_clip(keys: np.ndarray, view: np.ndarray, layers: tuple[str, ...]) -> list[dict]:
    """Lift one clip's keys seen by one camera; a record per key.

    With coherence the clip's keys are lifted as one sequence (:func:`lift_stick_figures`),
    else each on its own.
    """
    points = [(pose - pose[0]) @ view.T for pose in keys]
    figures = [figure_of(p, k, "thickness" in layers) for k, p in enumerate(points)]
    lengths = bone_lengths(keys)
    options = {"pixels_per_metre": PIXELS_PER_METRE, "layers": layers}
    start = time.process_time()
    if "coherence" in layers:
        lifted = lift_stick_figures(figures, bone_lengths=lengths, **options)
    else:
        lifted = tuple(lift_stick_figure(f, bone_lengths=b, **options)
                       for f, b in zip(figures, lengths, strict=True))
    seconds = (time.process_time() - start) / len(figures)
    records = []
    for truth, figure, pose in zip(points, figures, lifted, strict=True):
        mpjpe, right, counted = score(truth, pose.positions, figure.parents)
        records.append({"mpjpe": mpjpe, "right": right, "counted": counted, "s": seconds,
                        "ambiguous": len(pose.ambiguous),
                        "corrections": len(pose.corrections)})
    return records


def summary(records: list[dict]) -> dict:
    """Medians, means and shares over a setting's records."""
    mpjpe = np.array([r["mpjpe"] for r in records]) * 1000.0
    seconds = np.array([r["s"] for r in records])
    counted = sum(r["counted"] for r in records)
    return {"poses": len(records), "mpjpe_median_mm": float(np.median(mpjpe)),
            "mpjpe_mean_mm": float(mpjpe.mean()),
            "mpjpe_p90_mm": float(np.percentile(mpjpe, 90)),
            "depth_order_right": sum(r["right"] for r in records) / max(counted, 1),
            "bones_counted": counted,
            "ms_per_pose_median": float(np.median(seconds) * 1e3),
            "ms_per_pose_mean": float(seconds.mean() * 1e3),
            "ambiguous_per_pose": float(np.mean([r["ambiguous"] for r in records])),
            "corrections_per_pose": float(np.mean([r["corrections"] for r in records]))}


def main() -> None:
    """Run the benchmark and write its results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two views a clip")
    parser.add_argument("--views", type=int, default=6, help="cameras per clip")
    parser.add_argument("--seed", type=int, default=14)
    args = parser.parse_args()
    views = 2 if args.quick else args.views
    files = sorted((SHARED / "bvh").rglob("*.bvh"))
    if not files:
        raise SystemExit(f"no BVH files under {SHARED / 'bvh'}")
    rng = np.random.default_rng(args.seed)
    clips = {p.relative_to(SHARED / "bvh").as_posix(): keys for p in files
             if (keys := key_poses(p)) is not None}
    cameras = {name: [drawable_camera(keys, rng) for _ in range(views)]
               for name, keys in clips.items()}
    results: dict[str, dict] = {}
    per_clip: dict[str, dict] = {}
    for setting, layers in SETTINGS.items():
        records: list[dict] = []
        for name, keys in clips.items():
            clip_records: list[dict] = []
            for azimuth, elevation in cameras[name]:
                clip_records += run_clip(keys, camera(azimuth, elevation), layers)
            per_clip.setdefault(name, {})[setting] = summary(clip_records)
            records += clip_records
        results[setting] = summary(records)
    print(f"{sum(len(k) for k in clips.values())} key poses in {len(clips)} clips, {views} "
          f"cameras each (azimuth 0-360, elevation 0-15 deg), keys every {KEY_SECONDS} s")
    print(f"  {'layers':28s} {'MPJPE med':>10s} {'mean':>7s} {'p90':>7s} {'depth order':>12s} "
          f"{'ms/pose':>8s} {'ambig.':>7s} {'corr.':>6s}")
    for setting, r in results.items():
        print(f"  {setting:28s} {r['mpjpe_median_mm']:8.1f}mm {r['mpjpe_mean_mm']:7.1f} "
              f"{r['mpjpe_p90_mm']:7.1f} {r['depth_order_right']:11.1%} "
              f"{r['ms_per_pose_median']:8.2f} {r['ambiguous_per_pose']:7.2f} "
              f"{r['corrections_per_pose']:6.2f}")
    for name, settings in per_clip.items():
        cells = "  ".join(f"{s['mpjpe_median_mm']:6.1f}mm {s['depth_order_right']:6.1%}"
                          for s in settings.values())
        print(f"    {name:38s} {cells}")
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    result = {"key_seconds": KEY_SECONDS, "views_per_clip": views, "seed": args.seed,
              "pixels_per_metre": PIXELS_PER_METRE, "order_threshold_cm": ORDER_CM,
              "thickness_step_m": THICKNESS_STEP, "settings": results, "clips": per_clip,
              "cameras": cameras}
    (out / "stick_lifting.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out / 'stick_lifting.json'}")


if __name__ == "__main__":
    main()
