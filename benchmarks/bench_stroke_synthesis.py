"""Stroke synthesis (SheetAnim 5.2, equations 3 to 9) of every boundary curve of a 1024 px frame.

Run from the repository root: ``.venv/bin/python benchmarks/bench_stroke_synthesis.py
[--study]``. The bundled example sheet is registered; each bundled style is captured over its
front contour at the default synthesis rate; frames of the walk, seen from 25 degrees azimuth,
are drawn at the sheet's pixel scale (1024 px). Times the fast synthesis of each frame's curves
(joined as :func:`sheetanim.strokes.frame_strokes` does; after a warm-up that compiles the
numba kernels) per style, with the default threads and with one, alternating (median of three
rounds), and the plain reference (``sheetanim.strokes._synthesis_reference``) of
the same curves of the first frame with the ``short`` style, checks both choose the same
pieces, and prints the ratio. ``--study`` adds fidelity, coverage, style distance and time per
style at 2, 3, 4, 5, 6 and 8 px (slow at 2 px). Writes
``benchmarks/results/stroke_synthesis.json``.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from sheetanim.io.atomic import atomic_path
from sheetanim.io.joints_file import read_joints_file
from sheetanim.io.sheet_image import read_sheet_image
from sheetanim.motion import default_motion
from sheetanim.registration import register_sheet
from sheetanim.render import iter_frame_geometry
from sheetanim.sheet import trace_views
from sheetanim.strokes import (
    DEFAULT_SPACING_PX,
    MAX_PART_PX,
    STYLE_NAMES,
    bundled_style,
    coverage,
    fidelity,
    frame_strokes,
    joined_curves,
    sampled_boundaries,
    sheet_scale_camera,
    style_distance,
    synthesis_tables,
    synthesize_curve,
    synthesize_curve_reference,
)

ROOT = Path(__file__).resolve().parents[1]
SIZE = 1024
FRAMES = 6
STUDY_SPACINGS = (2.0, 3.0, 4.0, 5.0, 6.0, 8.0)
STUDY_FRAMES = {"walk": 5, "run": 10, "jump": 30, "dance": 40}


def scene():
    """The bundled sheet, its front contour, and the walk (and study) frames to draw."""
    image = read_sheet_image(ROOT / "examples" / "hero_sheet.png")
    views = trace_views(image)
    reg = register_sheet(views, read_joints_file(ROOT / "examples" / "hero_joints.json"))
    sheet_camera = reg.poses["front"].camera

    def camera(frame, vertices):
        centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
        return sheet_scale_camera(sheet_camera, centre, SIZE, SIZE, azimuth_deg=25.0)

    walk = default_motion("walk", reg.mesh.skeleton)
    picks = np.arange(FRAMES) * max(walk.frames // FRAMES, 1) % walk.frames
    frames = list(iter_frame_geometry(reg.mesh, walk, camera, frames=picks))
    study = []
    if "--study" in sys.argv:
        for name, frame in STUDY_FRAMES.items():
            motion = default_motion(name, reg.mesh.skeleton)
            study += list(iter_frame_geometry(reg.mesh, motion, camera, frames=[frame]))
    return image, views["front"].contour, frames, study


def timed(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` and the milliseconds it took."""
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, 1e3 * (time.perf_counter() - t0)


def main() -> None:
    """Run the benchmark and write its results."""
    image, contour, frames, study_frames = scene()
    results = {"size_px": SIZE, "frames": len(frames), "spacing_px": DEFAULT_SPACING_PX,
               "max_part_px": MAX_PART_PX, "cpus": os.cpu_count(), "styles": {}}
    print(f"{'style':9s} {'strokes':>7s} {'segment samples':>15s} {'fast ms median':>14s} "
          f"{'1 thread ms':>11s} {'strokes/frame':>13s}")
    for name in STYLE_NAMES:
        style = bundled_style(name, contour, image=image)
        tables = synthesis_tables(style)
        for g in frames[:2]:
            frame_strokes(g, style)
        # Default threads and one thread alternate, frame by frame, three rounds: a load
        # spike on this shared machine then hits both alike.
        fast, single = [], []
        for _ in range(3):
            for g in frames:
                fast.append(timed(frame_strokes, g, style)[1])
                single.append(timed(frame_strokes, g, style, workers=1)[1])
        count = np.mean([len(frame_strokes(g, style)) for g in frames])
        results["styles"][name] = {
            "captured_strokes": len(style.strokes), "segment_samples":
            int(tables.segment_offsets[-1]), "longest_segment": tables.longest,
            "fast_ms_median": float(np.median(fast)), "fast_ms_max": float(np.max(fast)),
            "one_thread_ms_median": float(np.median(single)), "strokes_per_frame": count}
        print(f"{name:9s} {len(style.strokes):7d} {tables.segment_offsets[-1]:15d} "
              f"{np.median(fast):14.1f} {np.median(single):11.1f} {count:13.1f}")
    style = bundled_style("short", contour, image=image)
    window = int(round(MAX_PART_PX / style.spacing))
    boundaries = sampled_boundaries(joined_curves(frames[0].curves), style)
    fast, fast_ms = timed(lambda: [synthesize_curve(b, style, closed=c, max_window=window)
                                   for b, c in boundaries])
    reference, reference_ms = timed(lambda: [synthesize_curve_reference(
        b, style, closed=c, max_window=window) for b, c in boundaries])
    same = all(f.pieces == r.pieces and abs(f.cost - r.cost) <= 1e-9 * (1 + r.cost)
               for f, r in zip(fast, reference, strict=True))
    results["reference"] = {"style": "short", "fast_ms_one_thread": fast_ms,
                            "reference_ms": reference_ms, "ratio": reference_ms / fast_ms,
                            "same_pieces_and_cost": bool(same)}
    print(f"first frame, short style, one thread: fast {fast_ms:.1f} ms, reference "
          f"{reference_ms:.0f} ms, ratio {reference_ms / fast_ms:.0f}x, same pieces: {same}")
    if study_frames:
        results["study"] = []
        print(f"{'px':>3s} {'style':9s} {'fid min':>7s} {'cov min':>7s} {'median L':>8s} "
              f"{'mean L':>7s} {'overlap':>7s} {'ms':>6s}")
        for spacing in STUDY_SPACINGS:
            for name in STYLE_NAMES:
                style = bundled_style(name, contour, image=image, spacing=spacing)
                frame_strokes(study_frames[0], style)
                rows = []
                for g in study_frames:
                    out, ms = timed(frame_strokes, g, style)
                    d = style_distance(out, g.curves, style)
                    rows.append((fidelity(out, g.curves), coverage(out, g.curves),
                                 d.median_length_difference, d.mean_length_difference,
                                 d.overlap_difference, ms))
                r = np.array(rows)
                row = {"spacing_px": spacing, "style": name, "fidelity_min": r[:, 0].min(),
                       "coverage_min": r[:, 1].min(), "median_length_diff": r[:, 2].mean(),
                       "mean_length_diff": r[:, 3].mean(), "overlap_diff": r[:, 4].mean(),
                       "ms_median": float(np.median(r[:, 5]))}
                results["study"].append(row)
                print(f"{spacing:3.0f} {name:9s} {row['fidelity_min']:7.3f} "
                      f"{row['coverage_min']:7.3f} {row['median_length_diff']:8.2f} "
                      f"{row['mean_length_diff']:7.2f} {row['overlap_diff']:7.2f} "
                      f"{row['ms_median']:6.1f}", flush=True)
    out = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "python": platform.python_version(),
                       "load_average": os.getloadavg()}, "results": results}
    path = ROOT / "benchmarks" / "results" / "stroke_synthesis.json"
    with atomic_path(path, ".json") as tmp:
        Path(tmp).write_text(json.dumps(out, indent=2, default=float) + "\n")


if __name__ == "__main__":
    main()
