"""SVG frames: speed and likeness of the colour regions, before and after issue 15.

Run from the repository root: ``.venv/bin/python benchmarks/bench_svg.py [--frames N]``.
For the bundled example, AnimatedDrawings char1 and the KayKit knight's cel-shaded model
sheet (``../shared/data``; sheets not found are skipped): register, render ``N`` frames of
the bundled dance at 1024 px (lines, colour, details where the project has them), then time,
frame by frame in one process and alternating (``before`` then ``after`` on the same frame,
so load changes hit both alike):

* ``before``: the SVG writer as it was (each palette colour's pixels traced by
  ``cv2.findContours`` one colour at a time, polygons and strokes formatted number by
  number), copied below as :func:`before_svg`;
* ``after``: :func:`sheetanim.io.frame_svg.format_frame_svg` with the frame's
  :attr:`~sheetanim.animation.FrameLayers.colour_regions` (shared Bézier chains).

Both write the document to a file; each step's wall time and CPU time (``process_time``:
what it costs on a quiet machine, the shared 2-core one being oversubscribed) are
reported, median over the frames. Likeness, of each SVG rasterised by cairosvg against the
PNG frame's colour layer: the share of the figure's pixels within Delta E 10 (CIE76) of the
PNG, IoU per colour region (pixels labelled by the drawing's palette in both, area-weighted
mean), and seams: white pixels (all channels >= 245) in the figure's interior (1 px in from
its edge) where the PNG is not white. Prints a table, writes ``benchmarks/results/svg.json``
and ``benchmarks/results/svg/NAME.png``: PNG colour layer | before | after, and the full
frame's ``NAME_frame.svg`` rasterised (``NAME_frame.png``).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
sys.path.insert(0, str(ROOT / "benchmarks"))
SUBJECTS = ("example", "char1", "kaykit_knight")


def before_svg(strokes, size, colour) -> str:
    """The frame SVG as the writer made it before issue 15 (pixel tracing per colour)."""
    import cv2

    from sheetanim.io.svg_writer import _hex

    def number(value):
        text = f"{value:.3f}".rstrip("0").rstrip(".")
        return "0" if text in ("-0", "") else text

    lines = ['<?xml version="1.0" encoding="UTF-8" standalone="no"?>',
             f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{size[0]}" '
             f'height="{size[1]}" viewBox="0 0 {size[0]} {size[1]}">', '  <g id="colour">']
    inside = colour[..., 3] >= 128
    step = 256 // 16
    rgb = colour[..., :3][inside].astype(np.int32)
    keys, counts = np.unique((rgb // step) * step + step // 2, axis=0, return_counts=True)
    palette = keys[counts >= max(1, 0.002 * len(rgb))]
    nearest = np.argmin(((rgb[:, None, :] - palette[None, :, :]) ** 2).sum(axis=2), axis=1)
    labels = np.full(inside.shape, -1, np.int32)
    labels[inside] = nearest
    for n, k in enumerate(np.argsort(-np.bincount(nearest, minlength=len(palette)))):
        mask = (labels == k).astype(np.uint8)
        contours, _ = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
        polygons = [cv2.approxPolyDP(c, 0.7, True).reshape(-1, 2) + 0.5 for c in contours]
        polygons = [p for p in polygons if len(p) >= 3]
        if not polygons:
            continue
        r, g, b = np.rint(colour[..., :3][labels == k].mean(axis=0)).astype(int)
        data = " ".join("M " + " L ".join(f"{x:.1f} {y:.1f}" for x, y in p) + " Z"
                        for p in polygons)
        lines.append(f'    <path id="region{n}" d="{data}" fill="#{r:02x}{g:02x}{b:02x}" '
                     'fill-rule="evenodd" stroke="none"/>')
    lines += ["  </g>", '  <g id="strokes">']
    for n, stroke in enumerate(strokes):
        parts = [f"{number(x)} {number(y)}" for x, y in stroke.points]
        pressure = " ".join(number(p) for p in stroke.pressure)
        lines.append(f'    <path id="stroke{n}" d="M {parts[0]} L {" ".join(parts[1:])}" '
                     f'fill="none" stroke="{_hex(stroke.colour)}" '
                     f'stroke-width="{number(stroke.width * float(stroke.pressure.mean()))}" '
                     f'data-pressure="{pressure}"/>')
    lines += ["  </g>", "</svg>", ""]
    return "\n".join(lines)


def frames_of(name: str, count: int, renderer):
    """The job and ``count`` rendered frames of the dance at 1024 px for one subject."""
    import bench_fidelity

    from sheetanim.animation import iter_animation_frames, job_from_project
    from sheetanim.motion import default_motion
    from sheetanim.render import CameraPath

    entry = bench_fidelity.sheets()[name]
    project, image, _ = bench_fidelity.register(name, entry, renderer)
    details = []
    if name == "example":
        from sheetanim.cli.demo_command import glasses_strokes

        details = [("front", glasses_strokes(project.joints))]
    motion = default_motion("dance", project.registered_mesh.skeleton)
    start = time.perf_counter()
    job = job_from_project(project, motion, size=(1024, 1024), frames=(0, count),
                           camera=CameraPath.orbit(0, 60), style="long", sheet_image=image,
                           details=details, renderer=renderer)
    setup = time.perf_counter() - start
    frames = list(iter_animation_frames(job, range(count), renderer=renderer))
    return job, frames, setup


def rasterise(text: str) -> np.ndarray:
    """(H, W, 3) uint8: an SVG document drawn by cairosvg over white."""
    import cairosvg
    import imageio.v3 as iio

    return iio.imread(io.BytesIO(cairosvg.svg2png(bytestring=text.encode(),
                                                  background_color="white")))[..., :3]


def likeness(colour: np.ndarray, drawn: np.ndarray, palette) -> dict:
    """How closely a rasterised colour layer matches the PNG's (see the module's notes)."""
    import cv2

    inside = colour[..., 3] >= 128
    interior = cv2.erode(inside.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    png = colour[..., :3]
    lab_png = cv2.cvtColor(png, cv2.COLOR_RGB2Lab).astype(np.float32)
    lab_svg = cv2.cvtColor(np.ascontiguousarray(drawn), cv2.COLOR_RGB2Lab).astype(np.float32)
    # uint8 Lab is scaled: L by 255/100; a, b offset by 128.
    scale = np.array([100 / 255, 1, 1], np.float32)
    delta = np.linalg.norm((lab_png - lab_svg) * scale, axis=2)
    white = (drawn >= 245).all(axis=2) & ~(png >= 245).all(axis=2) & interior
    opaque = np.dstack([drawn, np.full(drawn.shape[:2], 255, np.uint8)])
    svg_labels, _ = palette.labels(np.where(inside[..., None], opaque, 0).astype(np.uint8))
    png_labels, _ = palette.labels(colour)
    ious, weights = [], []
    for label in np.unique(png_labels[png_labels >= 0]):
        a, b = png_labels == label, svg_labels == label
        ious.append((a & b).sum() / max(1, (a | b).sum()))
        weights.append(a.sum())
    return {"within_delta_e_10": round(float((delta[inside] <= 10).mean()), 4),
            "region_iou": round(float(np.average(ious, weights=weights)), 4),
            "seam_pixels": int(white.sum()), "figure_pixels": int(inside.sum())}


def frame_steps(folder: Path, size, layers) -> dict:
    """What is timed for one frame: each writer's SVG file and the PNG file."""
    from sheetanim.io.frame_svg import write_frame_svg
    from sheetanim.io.images import write_png

    strokes = layers.detail_strokes + layers.strokes
    return {"before": lambda: (folder / "before.svg").write_text(
                before_svg(strokes, size, layers.colour), encoding="utf-8"),
            "after": lambda: write_frame_svg(folder / "after.svg", strokes, size,
                                             layers.colour_regions),
            "png": lambda: write_png(folder / "frame.png", layers.composite)}


def measure(name: str, count: int, renderer, pictures: Path | None) -> dict:
    """Time both writers over one subject's frames and hold their SVGs against the PNGs."""
    from sheetanim.io.images import write_png

    job, frames, setup = frames_of(name, count, renderer)
    start = time.perf_counter()
    palette = type(job).palette.func(job)  # the set-up's share, timed apart from the frames
    palette_s = time.perf_counter() - start
    times = {k: [] for k in ("before", "after", "png")}
    cpu = {k: [] for k in ("before", "after", "png")}
    texts = {}
    with tempfile.TemporaryDirectory() as folder:
        for layers in frames:
            for key, step in frame_steps(Path(folder), job.size, layers).items():
                wall, own = time.perf_counter(), time.process_time()
                step()
                times[key].append(time.perf_counter() - wall)
                cpu[key].append(time.process_time() - own)
        texts["after_full"] = Path(folder, "after.svg").read_text(encoding="utf-8")
    last = frames[-1]
    from sheetanim.io.frame_svg import format_frame_svg

    texts["before"] = before_svg((), job.size, last.colour)
    texts["after"] = format_frame_svg((), job.size, last.colour_regions)
    drawn = {k: rasterise(texts[k]) for k in ("before", "after")}
    record = {"frames": count, "setup_s": round(setup, 2), "palette_s": round(palette_s, 3),
              "palette_colours": len(palette.colours),
              "regions": len(last.colour_regions) - 1,
              "svg_kb": {"before": len(texts["before"]) // 1024,
                         "after": len(texts["after"]) // 1024}}
    for key, values in times.items():
        record[f"{key}_ms"] = round(1000 * float(np.median(values)), 1)
        record[f"{key}_cpu_ms"] = round(1000 * float(np.median(cpu[key])), 1)
    record["svg_fps"] = {k: round(1000 / record[f"{k}_ms"], 1) for k in ("before", "after")}
    record["svg_fps_cpu"] = {k: round(1000 / record[f"{k}_cpu_ms"], 1)
                             for k in ("before", "after")}
    record["png_svg_fps"] = {k: round(1000 / (record[f"{k}_ms"] + record["png_ms"]), 1)
                             for k in ("before", "after")}
    record["likeness"] = {k: likeness(last.colour, drawn[k], palette) for k in drawn}
    if pictures is not None:
        pictures.mkdir(parents=True, exist_ok=True)
        alpha = last.colour[..., 3:4] / 255.0
        png = np.rint(last.colour[..., :3] * alpha + 255 * (1 - alpha)).astype(np.uint8)
        write_png(pictures / f"{name}.png", np.hstack([png, drawn["before"], drawn["after"]]))
        write_png(pictures / f"{name}_frame.png", rasterise(texts["after_full"]))
        (pictures / f"{name}_frame.svg").write_text(texts["after_full"], encoding="utf-8")
    return record


def table(results: dict) -> str:
    """The results as a text table, one subject a row."""
    head = (f"{'subject':15} {'svg ms before':>13} {'after':>6} {'fps':>5} {'cpu ms':>6} "
            f"{'fps':>5} {'png ms':>7} "
            f"{'dE<=10 before':>13} {'after':>6} {'IoU before':>10} {'after':>6} "
            f"{'seams before':>12} {'after':>6} {'regions':>7}")
    rows = [head]
    for name, r in results.items():
        b, a = r["likeness"]["before"], r["likeness"]["after"]
        rows.append(f"{name:15} {r['before_ms']:13.1f} {r['after_ms']:6.1f} "
                    f"{r['svg_fps']['after']:5.1f} {r['after_cpu_ms']:6.1f} "
                    f"{r['svg_fps_cpu']['after']:5.1f} {r['png_ms']:7.1f} "
                    f"{b['within_delta_e_10']:13.3f} {a['within_delta_e_10']:6.3f} "
                    f"{b['region_iou']:10.3f} {a['region_iou']:6.3f} "
                    f"{b['seam_pixels']:12d} {a['seam_pixels']:6d} {r['regions']:7d}")
    return "\n".join(rows)


def main(argv=None) -> int:
    """Measure every subject found, print the table and write the results."""
    import bench_fidelity

    from sheetanim.render import FrameRenderer

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=12)
    parser.add_argument("--only", action="append", metavar="NAME")
    parser.add_argument("--out", type=Path, default=RESULTS / "svg.json")
    parser.add_argument("--pictures", type=Path, default=RESULTS / "svg")
    args = parser.parse_args(argv)
    found = bench_fidelity.sheets()
    names = [n for n in (args.only or SUBJECTS) if n in found]
    results = {}
    with FrameRenderer() as renderer:
        for name in names:
            results[name] = measure(name, args.frames, renderer, args.pictures)
            print(name, json.dumps(results[name]), flush=True)
    text = table(results)
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"size": 1024, "load_average": os.getloadavg(),
                                    "subjects": results, "table": text.splitlines()},
                                   indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
