"""A batch of three shots: one ``sheetanim render`` after another against ``sheetanim batch``.

Run from the repository root: ``.venv/bin/python benchmarks/bench_batch.py [--quick]``.
Registers the bundled example into a project folder, writes three BVH motions (the bundled
walk and run) and three shots of them (an orbit, a side view with the sketchy style and an
MP4, a front view to a GIF alone), then times, as whole processes (start-up, imports and set-up
included):

* ``serial``: the three ``sheetanim render`` commands one after another, one process each;
* ``serial-w2``: the same with ``--workers 2`` (render's own worker processes);
* ``batch``: ``sheetanim batch SHOTS.toml`` on its local Dask cluster (one worker process per
  CPU).

The variants run interleaved, in a rotated order each round (the machine is shared: paired
runs, medians over the rounds), each into a fresh folder; every file of the batch's shots is
checked equal, byte for byte, to the serial run's. Writes ``benchmarks/results/batch.json``
and the table in ``batch.md``.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = ("serial", "serial-w2", "batch")


def make_inputs(folder: Path, size: int, frames: int) -> list[dict]:
    """The registered example project, the BVH files and SHOTS.toml in ``folder``; the shots."""
    from sheetanim.io.bvh import write_bvh
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.project_file import save_project
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.motion import default_motion, motion_to_bvh
    from sheetanim.project import Project
    from sheetanim.registration import register_sheet
    from sheetanim.render import FrameRenderer
    from sheetanim.sheet import trace_views

    sheet = ROOT / "examples" / "hero_sheet.png"
    views = trace_views(read_sheet_image(sheet), source=str(sheet))
    joints = read_joints_file(ROOT / "examples" / "hero_joints.json")
    with FrameRenderer() as renderer:
        reg = register_sheet(views, joints, renderer=renderer)
    save_project(Project("hero", dict(views), dict(joints), registration=reg.to_record(),
                         registered_mesh=reg.mesh), folder / "hero.sheetanim")
    for name in ("walk", "run"):
        # Long enough for the range: the bundled cycles repeat, each a second or so.
        motion = default_motion(name, fps=30.0)
        write_bvh(folder / f"{name}.bvh", motion_to_bvh(_looped(motion, frames)))
    shots = [
        {"name": "walk-orbit", "motion": "walk.bvh", "camera": "orbit:0:180",
         "formats": ["png"]},
        {"name": "run-side", "motion": "run.bvh", "camera": "side", "style": "sketchy",
         "formats": ["png", "mp4"]},
        {"name": "walk-gif", "motion": "walk.bvh", "camera": "front", "formats": ["gif"]},
    ]
    for shot in shots:
        shot.update(project="hero.sheetanim", frames=f"0:{frames}", size=size, fps=30)
    return shots


def _looped(motion, frames: int):
    import numpy as np

    from sheetanim.motion import Motion

    reps = -(-frames // motion.frames)
    return Motion(motion.skeleton, np.concatenate([motion.rotations] * reps),
                  np.concatenate([motion.root_positions] * reps), motion.fps)


def write_shots_file(path: Path, shots: list[dict], out: str) -> None:
    """SHOTS.toml of ``shots``, each writing into ``out/NAME``."""
    lines = []
    for shot in shots:
        lines.append("[[shot]]")
        for key, value in shot.items():
            lines.append(f"{key} = {json.dumps(value)}")
        lines.append(f'out = "{out}/{shot["name"]}"\n')
    path.write_text("\n".join(lines), encoding="utf-8")


def run_variant(variant: str, folder: Path, shots: list[dict], out: str) -> tuple[float, float]:
    """Wall seconds of one variant writing into ``folder/out``; its set-up seconds, summed.

    (``render``'s ``setup`` stage: from its start to the first frame; the batch's: building
    the shots' jobs, on every worker that built one.)
    """
    command = [sys.executable, "-m", "sheetanim"]
    started = time.perf_counter()
    if variant == "batch":
        write_shots_file(folder / f"{out}.toml", shots, out)
        done = subprocess.run([*command, "batch", f"{out}.toml", "--no-progress", "--json"],
                              cwd=folder, check=True, stdout=subprocess.PIPE, text=True)
        record = json.loads(done.stdout.splitlines()[-1])
        return time.perf_counter() - started, sum(
            s["stages"].get("setup", 0.0) for s in record["shots"])
    setup = 0.0
    for shot in shots:
        extra = ["--style", shot["style"]] if "style" in shot else []
        if variant == "serial-w2":
            extra += ["--workers", "2"]
        done = subprocess.run([*command, "render", shot["project"], "--motion", shot["motion"],
                        "--out", f"{out}/{shot['name']}", "--frames", shot["frames"],
                        "--size", str(shot["size"]), "--fps", str(shot["fps"]),
                        "--camera", shot["camera"], "--format", ",".join(shot["formats"]),
                        "--no-progress", "--json", *extra], cwd=folder, check=True,
                       stdout=subprocess.PIPE, text=True)
        setup += json.loads(done.stdout.splitlines()[-1])["stages"]["setup"]
    return time.perf_counter() - started, setup


def differing_files(a: Path, b: Path) -> list[str]:
    """Files under ``a`` or ``b`` that are not in both with the same bytes."""
    def files(root: Path) -> dict[str, bytes]:
        return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*")
                if p.is_file()}

    fa, fb = files(a), files(b)
    return sorted(name for name in set(fa) | set(fb) if fa.get(name) != fb.get(name))


def main() -> None:
    """Run the benchmark and write its results."""
    quick = "--quick" in sys.argv
    size, frames, rounds = (128, 24, 1) if quick else (256, 48, 2)
    seconds: dict[str, list[float]] = {v: [] for v in VARIANTS}
    differing: dict[str, list[str]] = {}
    setup: dict[str, list[float]] = {v: [] for v in VARIANTS}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        shots = make_inputs(folder, size, frames)
        for r in range(rounds):
            order = VARIANTS[r % 3:] + VARIANTS[:r % 3]
            for variant in order:
                wall, setup_s = run_variant(variant, folder, shots, f"{variant}-{r}")
                seconds[variant].append(wall)
                setup[variant].append(round(setup_s, 2))
                print(f"round {r}: {variant} {wall:.1f} s (set-up {setup_s:.1f} s)", flush=True)
            for s in shots:
                names = differing_files(folder / f"batch-{r}" / s["name"],
                                        folder / f"serial-{r}" / s["name"])
                if names:
                    differing[f"round {r}: {s['name']}"] = names[:20]
    identical = not differing
    median = {v: round(statistics.median(s), 2) for v, s in seconds.items()}
    lines = [f"3 shots x {frames} frames at {size} px, {os.cpu_count()} CPUs (load average "
             f"{os.getloadavg()[0]:.1f}), median of {rounds} interleaved round(s), whole "
             f"processes; batch files identical to serial: {identical} {differing or ''}", "",
             "| variant | wall s (median) | runs | set-up s (summed) | vs serial |",
             "| --- | ---: | --- | --- | ---: |"]
    for v in VARIANTS:
        runs = ", ".join(f"{s:.1f}" for s in seconds[v])
        setups = ", ".join(f"{s:.1f}" for s in setup[v])
        lines.append(f"| {v} | {median[v]:.1f} | {runs} | {setups} | "
                     f"{median['serial'] / median[v]:.2f}x |")
    print("\n" + "\n".join(lines))
    record = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                          "python": platform.python_version(),
                          "load_average": os.getloadavg()},
              "shots": shots, "size_px": size, "frames_per_shot": frames, "rounds": rounds,
              "seconds": seconds, "median_seconds": median,
              "batch_identical_to_serial": identical, "differing_files": differing,
              "setup_seconds_summed": setup}
    out = ROOT / "benchmarks" / "results" / "batch.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=2) + "\n")
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out} and {out.with_suffix('.md')}")


if __name__ == "__main__":
    main()
