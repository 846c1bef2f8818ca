"""End-to-end animation export speed, memory and time per stage.

Run from the repository root: ``.venv/bin/python benchmarks/bench_animation.py [--quick]``.
Registers the bundled example (examples/hero_sheet.png) and renders the shared CMU walk
(``../shared/data/bvh/cmu_01_01/01_01.bvh``; the default walk when the shared data is absent)
with the default ``long`` style, sheet colours, temporal smoothing, a front camera:

* frames per second of :func:`sheetanim.animation.export_animation` writing composited
  PNGs, at 512 and 1024 px, with one worker and with two (the second process started by the
  export, or warm: started before the set-up, as ``sheetanim render --workers 2`` does): over
  the whole call (process start-up included) and in the steady state (first finished frame to
  last);
* peak memory of rendering 1000 frames (at 128 px, frames streamed to a null writer) in a
  fresh process: ``ru_maxrss``, and the RSS after 100 and after 1000 frames (flat = streaming);
* the share of time per stage.

The issue's goal is >= 30 frames/s at 1024 px with two workers and <= 1 GB peak memory.
Writes ``benchmarks/results/animation.json``.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

ROOT = Path(__file__).resolve().parents[1]
SHARED_BVH = ROOT.parent / "shared" / "data" / "bvh" / "cmu_01_01" / "01_01.bvh"


def _rss_mb() -> float:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def setup(renderer, size: int, frames: int, start: int = 0):
    """A job for ``frames`` frames of the benchmark motion at ``size`` px."""
    from sheetanim.animation import job_from_project
    from sheetanim.io.bvh import read_bvh
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.motion import Motion, default_motion, retarget
    from sheetanim.project import Project
    from sheetanim.registration import register_sheet
    from sheetanim.render import CameraPath
    from sheetanim.sheet import trace_views

    sheet = ROOT / "examples" / "hero_sheet.png"
    image = read_sheet_image(sheet)
    views = trace_views(image, source=str(sheet))
    joints = read_joints_file(ROOT / "examples" / "hero_joints.json")
    reg = register_sheet(views, joints, renderer=renderer)
    project = Project("hero", dict(views), dict(joints), registration=reg.to_record(),
                      registered_mesh=reg.mesh)
    if SHARED_BVH.is_file():
        motion = retarget(read_bvh(SHARED_BVH), reg.mesh.skeleton).motion
    else:
        motion = default_motion("walk", reg.mesh.skeleton)
    if motion.frames < start + frames:  # loop the motion (the benchmark only needs frames)
        import numpy as np

        reps = -(-(start + frames) // motion.frames)
        motion = Motion(motion.skeleton, np.concatenate([motion.rotations] * reps),
                        np.concatenate([motion.root_positions] * reps), motion.fps)
    return job_from_project(project, motion, size=(size, size), frames=(start, start + frames),
                            camera=CameraPath.fixed(0.0), style="long", sheet_image=image,
                            renderer=renderer)


def export_speed(size: int, frames: int, workers: int, warm: bool = False) -> dict:
    """One export's speed at ``size`` px with ``workers`` worker processes.

    ``warm``: the worker processes start before the set-up (registration), as ``sheetanim render
    --workers N`` starts them; else export_animation starts them.
    """
    from contextlib import nullcontext

    from sheetanim.animation import ExportOptions, RenderWorkers, export_animation
    from sheetanim.render import FrameRenderer

    stamps: list[float] = []
    pool = RenderWorkers(workers - 1) if warm and workers > 1 else nullcontext(workers)
    with pool as using, FrameRenderer() as renderer, tempfile.TemporaryDirectory() as tmp:
        job = setup(renderer, size, frames, start=100)
        report = export_animation(job, tmp, ExportOptions(("png",)), workers=using,
                                  renderer=renderer,
                                  progress=lambda done, total: stamps.append(time.perf_counter()))
    # Steady state: from the first finished frame to the last, so process start-up (spawn,
    # imports, GL context) is left out; stamps[0] is the call before any frame.
    frame_stamps = stamps[1:]
    steady = ((len(frame_stamps) - 1) / (frame_stamps[-1] - frame_stamps[0])
              if len(frame_stamps) > 1 else float("nan"))
    total = sum(v for k, v in report.stages.items() if k != "assemble") or 1.0
    return {"size_px": size, "workers": workers, "warm_workers": bool(warm and workers > 1),
            "frames": report.frames,
            "seconds": round(report.seconds, 3), "fps": round(report.fps, 3),
            "steady_fps": round(steady, 3),
            "reused_share": round(report.reused_share, 3),
            "stage_seconds": report.stages,
            "stage_share": {k: round(v / total, 3) for k, v in report.stages.items()
                            if k != "assemble"}}


def _memory_child(frames: int, size: int, queue) -> None:
    from sheetanim.animation import iter_animation_frames
    from sheetanim.render import FrameRenderer

    with FrameRenderer() as renderer:
        job = setup(renderer, size, frames)
        base = _rss_mb()
        samples = {}
        t = time.perf_counter()
        for n, layers in enumerate(iter_animation_frames(job, range(*job.frame_range),
                                                         renderer=renderer)):
            _ = layers.composite  # a null writer: the frame is dropped
            if n + 1 in (100, frames):
                samples[n + 1] = round(_rss_mb(), 1)
        seconds = time.perf_counter() - t
    queue.put({"frames": frames, "size_px": size, "rss_after_setup_mb": round(base, 1),
               "rss_mb_after_frames": samples, "seconds": round(seconds, 2),
               "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                                    1)})


def peak_memory(frames: int, size: int) -> dict:
    """Peak memory of an export of ``frames`` frames at ``size`` px, in a fresh process."""
    context = mp.get_context("spawn")
    queue = context.Queue()
    proc = context.Process(target=_memory_child, args=(frames, size, queue))
    proc.start()
    result = queue.get()
    proc.join()
    return result


def main() -> None:
    """Run the benchmark and write its results."""
    quick = "--quick" in sys.argv
    frames = 24 if quick else 240  # enough that worker start-up (~2 s) is a small part
    runs = [export_speed(size, frames, workers, warm) for size in (512, 1024)
            for workers, warm in ((1, False), (2, False), (2, True))]
    for r in runs:
        warm = " warm" if r["warm_workers"] else ""
        print(f"{r['size_px']:5d} px, {r['workers']} worker(s){warm}: {r['fps']:.2f} frames/s "
              f"({r['frames']} frames in {r['seconds']:.1f} s; {r['steady_fps']:.2f} frames/s "
              "after start-up), strokes reused for "
              f"{100 * r['reused_share']:.0f}% of bones; shares {r['stage_share']}", flush=True)
    memory = peak_memory(200 if quick else 1000, 128)
    print(f"{memory['frames']} frames at {memory['size_px']} px: peak RSS "
          f"{memory['peak_rss_mb']} MB, RSS after frames {memory['rss_mb_after_frames']}")
    record = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                          "python": platform.python_version()},
              "motion": str(SHARED_BVH.relative_to(ROOT.parent)) if SHARED_BVH.is_file()
              else "default walk",
              "goal": {"fps_1024_two_workers": 30, "peak_memory_mb": 1024},
              "export": runs, "memory": memory}
    out = ROOT / "benchmarks" / "results" / "animation.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
