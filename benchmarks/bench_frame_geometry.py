"""Per-frame cost of the boundary-curve geometry: skinning, rendering, curve extraction.

Run from the repository root: ``.venv/bin/python benchmarks/bench_frame_geometry.py``.
Poses the template mesh (``sheetanim.template.load_template``) through the bundled dance
loop, renders depth + bone ids at 512 and 1024 px from a three-quarter view and extracts
per-bone curves. The Bezier fit is lazy (only computed when a curve's ``beziers`` is read),
so it is timed separately. Prints a table of median / mean milliseconds per frame and writes
``benchmarks/results/frame_geometry.json``.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from sheetanim.camera import Camera
from sheetanim.motion import dance
from sheetanim.render import FrameRenderer, extract_bone_curves, iter_frame_geometry, skin
from sheetanim.template import load_template

ROOT = Path(__file__).resolve().parents[1]
SIZES = (512, 1024)
FRAMES = 48
WARMUP = 10


def figure():
    """The template mesh and its name."""
    return load_template(), "template (sheetanim.template.load_template)"


def main() -> None:
    """Run the benchmark and write its results."""
    mesh, mesh_name = figure()
    motion = dance(mesh.skeleton)
    frames = np.arange(FRAMES) % motion.frames
    rotations, roots = motion.rotations[frames], motion.root_positions[frames]
    posed_all = skin(mesh, rotations, roots)
    faces, face_bones = mesh.faces, mesh.face_bones
    rows = []
    with FrameRenderer() as renderer:
        for size in SIZES:
            camera = Camera.framing(posed_all.reshape(-1, 3), 30.0, 10.0, size, size, 0.05)
            times = {"skin": [], "render": [], "curves": [], "total": [], "bezier": []}
            counts = []
            for i in range(-WARMUP, FRAMES):
                f = i % FRAMES
                t0 = time.perf_counter()
                verts = skin(mesh, rotations[f], roots[f])
                t1 = time.perf_counter()
                buffers = renderer.render(verts, faces, face_bones, camera)
                t2 = time.perf_counter()
                curves = extract_bone_curves(buffers)
                t3 = time.perf_counter()
                for curve in curves:
                    curve.beziers  # noqa: B018 - the fit is a cached property; read it to time it
                t4 = time.perf_counter()
                if i < 0:
                    continue
                for key, value in (("skin", t1 - t0), ("render", t2 - t1), ("curves", t3 - t2),
                                   ("total", t3 - t0), ("bezier", t4 - t3)):
                    times[key].append(1e3 * value)
                counts.append(len(curves))
            row = {"size_px": size, "frames": FRAMES, "curves_per_frame": float(np.mean(counts))}
            # Whole-stream throughput, serial against pipelined (curves traced on a worker
            # thread while the next frame renders), alternated so both see the same load.
            stream = {False: [], True: []}
            for _ in range(3):
                for pipelined in (False, True):
                    t0 = time.perf_counter()
                    for _geometry in iter_frame_geometry(mesh, motion, camera, frames=frames,
                                                         renderer=renderer, pipelined=pipelined):
                        pass
                    stream[pipelined].append(1e3 * (time.perf_counter() - t0) / FRAMES)
            row["stream_serial_ms"] = float(np.median(stream[False]))
            row["stream_pipelined_ms"] = float(np.median(stream[True]))
            row["pipelined_speedup"] = row["stream_serial_ms"] / row["stream_pipelined_ms"]
            for key, values in times.items():
                row[f"{key}_median_ms"] = float(np.median(values))
                row[f"{key}_mean_ms"] = float(np.mean(values))
            rows.append(row)
    result = {
        "mesh": mesh_name,
        "vertices": int(len(mesh.vertices)),
        "faces": int(len(faces)),
        "motion": f"bundled dance loop, {FRAMES} frames",
        "view": "orthographic, azimuth 30, elevation 10",
        "gl_platform": os.environ.get("PYOPENGL_PLATFORM", "egl"),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "note": "total = skin + render + curves; bezier = lazy fit of every curve, extra; "
            "stream = iter_frame_geometry throughput per frame, serial vs pipelined",
        "rows": rows,
    }
    print(f"mesh: {mesh_name}, {len(mesh.vertices)} vertices, {len(faces)} faces")
    print(f"{FRAMES} frames of the dance loop, ms per frame as median (mean)")
    header = ("size", "skin", "render", "curves", "total", "bezier fit", "curves/frame",
              "stream serial", "pipelined", "speedup")
    print("".join(f"{h:>16}" for h in header))
    for row in rows:
        cells = [f"{row['size_px']} px"] + [
            f"{row[k + '_median_ms']:.1f} ({row[k + '_mean_ms']:.1f})"
            for k in ("skin", "render", "curves", "total", "bezier")] + [
            f"{row['curves_per_frame']:.1f}", f"{row['stream_serial_ms']:.1f}",
            f"{row['stream_pipelined_ms']:.1f}", f"{row['pipelined_speedup']:.2f}x"]
        print("".join(f"{c:>16}" for c in cells))
    out = ROOT / "benchmarks" / "results" / "frame_geometry.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
