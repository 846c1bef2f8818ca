"""Stroke synthesis (SheetAnim 5.2, equations 3 to 9) of every boundary curve of a 1024 px frame.

Run from the repository root: ``.venv/bin/python benchmarks/bench_stroke_synthesis.py``.
The style is the template's own front-view contour (T-pose, rendered at the frames' scale)
cut into strokes of 40-120 px with 6 px overlaps (``tests/handmade_style.py``); frames are the
walk loop seen from 30 degrees azimuth. Times the fast synthesis on every frame (after a
warm-up that also compiles the numba kernels) and the plain reference
(``sheetanim.stroke_synthesis_reference``) on the first frame, checks that both choose the same
pieces there, prints a table and writes ``benchmarks/results/stroke_synthesis.json``.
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

from sheetanim.bone_curves import extract_bone_curves  # noqa: E402
from sheetanim.camera import Camera  # noqa: E402
from sheetanim.default_motions import default_motion  # noqa: E402
from sheetanim.io.atomic import atomic_path  # noqa: E402
from sheetanim.render import FrameRenderer  # noqa: E402
from sheetanim.skinning import skin  # noqa: E402
from sheetanim.stroke_synthesis import (  # noqa: E402
    SynthesisTables,
    frame_boundaries,
    synthesize_curve,
    synthesize_frame,
)
from sheetanim.stroke_synthesis_reference import synthesize_curve_reference  # noqa: E402
from sheetanim.template import load_template  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from handmade_style import contour_style, mask_contour  # noqa: E402

SIZE = 1024
SPACING = 2.0
FRAMES = 6
WARMUP = 2


def scene():
    """(style, list of FrameCurves) for the benchmark."""
    mesh = load_template()
    motion = default_motion("walk")
    frames = np.arange(FRAMES) * max(motion.frames // FRAMES, 1) % motion.frames
    posed = skin(mesh, motion.rotations[frames], motion.root_positions[frames])
    camera = Camera.framing(posed.reshape(-1, 3), 30.0, 10.0, SIZE, SIZE, 0.05)
    rest = mesh.vertices
    centre = 0.5 * (rest.min(axis=0) + rest.max(axis=0))
    front = Camera.orthographic_view(centre, camera.ymag, 0.0, 0.0, SIZE, SIZE)
    with FrameRenderer() as renderer:
        sheet = renderer.render(rest, mesh.faces, mesh.face_bones, front)
        curves = [extract_bone_curves(renderer.render(v, mesh.faces, mesh.face_bones, camera))
                  for v in posed]
    style = contour_style(mask_contour(sheet.mask, SPACING), SPACING, lengths=(20, 60), overlap=3,
                          wobble=0.6, stroke_spacing=1.5, seed=4)
    return style, curves


def main() -> None:
    style, frames = scene()
    tables = SynthesisTables.from_style(style)
    for curves in frames[:WARMUP]:
        synthesize_frame(curves, style, tables=tables)
    fast_ms = []
    for curves in frames:
        t0 = time.perf_counter()
        synthesize_frame(curves, style, tables=tables)
        fast_ms.append(1e3 * (time.perf_counter() - t0))
    boundaries = frame_boundaries(frames[0], style)
    t0 = time.perf_counter()
    fast = [synthesize_curve(b, style, closed=c, tables=tables) for b, c in boundaries]
    first_fast_ms = 1e3 * (time.perf_counter() - t0)
    t0 = time.perf_counter()
    reference = [synthesize_curve_reference(b, style, closed=c) for b, c in boundaries]
    reference_ms = 1e3 * (time.perf_counter() - t0)
    same = all(f.pieces == r.pieces and abs(f.cost - r.cost) <= 1e-9 * (1 + r.cost)
               for f, r in zip(fast, reference, strict=True))
    row = {
        "size_px": SIZE,
        "frames": len(frames),
        "curves_per_frame": float(np.mean([len(frame_boundaries(c, style)) for c in frames])),
        "boundary_samples_per_frame": float(np.mean(
            [sum(len(b) for b, _ in frame_boundaries(c, style)) for c in frames])),
        "style_strokes": len(style.strokes),
        "style_segment_samples": int(tables.segment_offsets[-1]),
        "longest_segment_samples": tables.longest,
        "fast_ms_median": float(np.median(fast_ms)),
        "fast_ms_mean": float(np.mean(fast_ms)),
        "fast_ms_first_frame": first_fast_ms,
        "reference_ms_first_frame": reference_ms,
        "reference_over_fast": reference_ms / first_fast_ms,
        "same_pieces_and_cost": bool(same),
        "strokes_first_frame": sum(len(f.strokes) for f in fast),
    }
    print(f"{'quantity':32s} value")
    for key, value in row.items():
        print(f"{key:32s} {value:.2f}" if isinstance(value, float) else f"{key:32s} {value}")
    out = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "python": platform.python_version()}, "results": row}
    path = ROOT / "benchmarks" / "results" / "stroke_synthesis.json"
    with atomic_path(path, ".json") as tmp:
        Path(tmp).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
