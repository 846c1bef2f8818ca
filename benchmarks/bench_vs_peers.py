r"""Whole-process time of ``sheetanim render`` against AnimatedDrawings' 29-32 s, and by sheet.

Run from the repository root::

    PYOPENGL_PLATFORM=egl .venv/bin/python benchmarks/bench_vs_peers.py [--repeats 3]
        [--before SRC] [--jobs mp4,pngsvg,setup] [--sheets char1,example,knight2000]
        [--frames START:END]

Each run is a fresh process (``python -m sheetanim render ... --json``), timed from start to
exit, with the CPU seconds of it and every process under it (workers, ffmpeg) beside the wall
time: on a shared machine the CPU time is what a quiet machine's wall time is bounded by.

* ``mp4``: the issue's job, each sheet with AnimatedDrawings' ``dab`` (339 frames at 30 fps)
  at 1024 x 1024 px to MP4, front camera, two workers (char1 is the comparison with
  AnimatedDrawings on its own drawing);
* ``pngsvg``: the same frames as PNG and SVG files;
* ``setup``: the same MP4 export twice with an empty set-up cache: the second run's
  ``setup`` stage (options, imports, project, motion, job until the first frame).

Sheets: AnimatedDrawings' char1 (``texture.png`` with its ``char_cfg.yaml``), the bundled
example and the KayKit knight's model sheet scaled to 2000 px wide (a large cel-shaded sheet
with two views). Projects are made once (``sheetanim init`` and ``register``, not timed) in a
temporary folder. ``--before SRC`` runs every job also with the sheetanim source tree SRC
(e.g. ``git archive REV | tar -x -C SRC``), paired and alternating with this tree's, so the
two share the machine's load. AnimatedDrawings' own time is read from
``benchmarks/results/peers.json`` (``benchmarks/peers/animateddrawings_run.py``) when there,
else the issue's 29-32 s is quoted. Prints a table of stages and writes
``benchmarks/results/vs_peers.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("SHEETANIM_SHARED_DATA", ROOT.parent / "shared" / "data"))
DAB = DATA / "bvh" / "animateddrawings" / "fair1_dab.bvh"
CHAR1 = DATA / "drawings" / "animateddrawings" / "char1"
KNIGHT = DATA / "characters3d" / "kaykit_knight" / "rendered" / "knight_model_sheet_front_side.png"
RESULTS = ROOT / "benchmarks" / "results"
AD_QUOTED = (29.0, 32.0)
GOAL_MP4_S = 14.0


def sheetanim(src: Path, args: list[str], env: dict[str, str], timeout: float = 1800):
    """Run ``sheetanim ARGS`` from source tree ``src``: (wall s, CPU s, last stdout line)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    # From the tree itself: ``-m`` puts the working folder first on the path.
    done = subprocess.run([sys.executable, "-m", "sheetanim", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=src,
                          env={**env, "PYTHONPATH": str(src), "PYOPENGL_PLATFORM": "egl"})
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"sheetanim {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    lines = done.stdout.strip().splitlines()
    return wall, cpu, lines[-1] if lines else ""


def make_projects(names: list[str], folder: Path, env: dict[str, str]) -> dict[str, Path]:
    """``{sheet: NAME.sheetanim}``, initialised and registered (with this tree)."""
    import cv2

    sources = {
        "char1": ([str(CHAR1 / "texture.png"), "--joints", str(CHAR1 / "char_cfg.yaml")],
                  CHAR1.is_dir()),
        "example": ([str(ROOT / "examples" / "hero_sheet.png"), "--joints",
                     str(ROOT / "examples" / "hero_joints.json")], True),
    }
    if "knight2000" in names and KNIGHT.is_file():
        image = cv2.imread(str(KNIGHT), cv2.IMREAD_UNCHANGED)
        scale = 2000 / image.shape[1]
        cv2.imwrite(str(folder / "knight2000.png"),
                    cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_CUBIC))
        sources["knight2000"] = ([str(folder / "knight2000.png")], True)
    projects = {}
    for name in names:
        args, present = sources.get(name, ([], False))
        if not present:
            print(f"{name}: its data is not here, left out")
            continue
        project = folder / f"{name}.sheetanim"
        sheetanim(ROOT, ["init", *args, "-o", str(project), "--force"], env)
        sheetanim(ROOT, ["register", str(project)], env)
        projects[name] = project
    return projects


def job_args(job: str, project: Path, out: Path, frames: str | None) -> list[str]:
    """The ``sheetanim render`` arguments of ``job`` (``mp4``, ``pngsvg``, ``setup``)."""
    formats = {"mp4": "mp4", "setup": "mp4", "pngsvg": "png,svg"}[job]
    args = ["render", str(project), "--motion", str(DAB), "--out", str(out), "--size", "1024",
            "--format", formats, "--camera", "front", "--workers", "2", "--json",
            "--no-progress"]
    return args + (["--frames", frames] if frames else [])


def run_pair(job: str, project: Path, trees: dict[str, Path], work: Path, frames: str | None,
             repeat: int) -> dict[str, dict]:
    """One run of ``job`` per tree, in alternating order; ``{tree: record}``."""
    order = list(trees) if repeat % 2 == 0 else list(reversed(trees))
    out = {}
    for tree in order:
        folder = work / f"{project.stem}_{job}_{tree}_{repeat}"
        env = dict(os.environ)
        env["SHEETANIM_CACHE"] = str(folder / "cache")
        if job == "setup":  # the first fills the cache, the second is timed
            sheetanim(trees[tree], job_args(job, project, folder / "first", frames), env)
        load = os.getloadavg()[0]
        wall, cpu, line = sheetanim(trees[tree], job_args(job, project, folder / "out", frames),
                                    env)
        summary = json.loads(line)
        out[tree] = {"wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "load": round(load, 2),
                     "frames": summary["frames"], "stages": summary["stages"]}
        print(f"  {project.stem:10s} {job:6s} {tree:6s} wall {wall:6.1f} s  CPU {cpu:6.1f} s  "
              f"load {load:4.1f}  setup {summary['stages'].get('setup', 0):.2f} s", flush=True)
    return out


def median_record(records: list[dict]) -> dict:
    """Medians of wall, CPU and every stage over the repeats."""
    stages = sorted({k for r in records for k in r["stages"]})
    return {"wall_s": round(statistics.median(r["wall_s"] for r in records), 2),
            "cpu_s": round(statistics.median(r["cpu_s"] for r in records), 2),
            "frames": records[0]["frames"], "runs": len(records),
            "walls": [r["wall_s"] for r in records], "cpus": [r["cpu_s"] for r in records],
            "loads": [r["load"] for r in records],
            "stages": {k: round(statistics.median(r["stages"].get(k, 0.0) for r in records), 3)
                       for k in stages}}


def animateddrawings_seconds() -> tuple[float | None, str]:
    """AnimatedDrawings' measured median (peers.json) or None, and where it comes from."""
    path = RESULTS / "peers.json"
    try:
        record = json.loads(path.read_text())
        value = record.get("animateddrawings", {}).get("median_s")
        if value:
            return float(value), str(path.relative_to(ROOT))
    except (OSError, ValueError, AttributeError):
        pass
    return None, f"the issue's {AD_QUOTED[0]:g}-{AD_QUOTED[1]:g} s (not measured here)"


def print_table(results: dict) -> None:
    """Medians per sheet, job and tree: wall, CPU and the stages (seconds)."""
    ad, source = animateddrawings_seconds()
    print(f"\nAnimatedDrawings char1 + dab MP4 1024 px: "
          f"{ad if ad is not None else 'n/a'} s ({source})")
    keys = ("setup", "geometry", "strokes", "details", "raster", "write", "video", "assemble")
    print(f"{'sheet':10s} {'job':6s} {'tree':6s} {'wall':>6s} {'CPU':>6s} " +
          " ".join(f"{k[:8]:>8s}" for k in keys))
    for (sheet, job), trees in results["jobs"].items():
        for tree, rec in trees.items():
            print(f"{sheet:10s} {job:6s} {tree:6s} {rec['wall_s']:6.1f} {rec['cpu_s']:6.1f} " +
                  " ".join(f"{rec['stages'].get(k, 0.0):8.2f}" for k in keys))


def main(argv=None) -> int:
    """Run the benchmark; exit status 0."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--before", type=Path, help="a sheetanim source tree to pair against")
    parser.add_argument("--jobs", default="mp4,pngsvg,setup")
    parser.add_argument("--sheets", default="char1,example,knight2000")
    parser.add_argument("--frames", default=None, help="START:END of the 339 (default all)")
    parser.add_argument("--out", type=Path, default=RESULTS / "vs_peers.json")
    args = parser.parse_args(argv)
    if not DAB.is_file():
        print(f"no shared data at {DATA}: nothing to measure")
        return 0
    trees = {"this": ROOT, **({"before": args.before.resolve()} if args.before else {})}
    results: dict = {"machine": {"cpus": os.cpu_count()}, "frames": args.frames,
                     "repeats": args.repeats, "jobs": {}}
    with tempfile.TemporaryDirectory(prefix="bench_vs_peers_") as tmp:
        work = Path(tmp)
        projects = make_projects(args.sheets.split(","), work, dict(os.environ))
        for tree, src in trees.items():  # compiled kernels cached, as after a first use
            print(f"warming up {tree} ({src})", flush=True)
            warm = job_args("mp4", next(iter(projects.values())), work / f"warm_{tree}", "0:4")
            warm[warm.index("--format") + 1] = "png,svg,mp4"
            sheetanim(src, warm, dict(os.environ, SHEETANIM_CACHE="off"))
        runs: dict = {}
        for repeat in range(args.repeats):
            for sheet, project in projects.items():
                for job in args.jobs.split(","):
                    pair = run_pair(job, project, trees, work, args.frames, repeat)
                    for tree, rec in pair.items():
                        runs.setdefault((sheet, job), {}).setdefault(tree, []).append(rec)
    for key, trees_runs in runs.items():
        results["jobs"][key] = {tree: median_record(recs) for tree, recs in trees_runs.items()}
    print_table(results)
    ad, source = animateddrawings_seconds()
    results["animateddrawings"] = {"seconds": ad, "source": source}
    results["goals"] = {"mp4_char1_s": GOAL_MP4_S, "sheet_vs_char1": 1.2, "second_setup_s": 1.0}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    serial = dict(results, jobs={f"{s}/{j}": v for (s, j), v in results["jobs"].items()})
    args.out.write_text(json.dumps(serial, indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
