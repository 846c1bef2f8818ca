r"""Whole-process wall time of AnimatedDrawings and sheetanim on AnimatedDrawings' own drawing.

Run from the repository root: ``.venv/bin/python benchmarks/peers/animateddrawings_run.py
[--runs 3] [--project P.sheetanim]``. Both tools animate AnimatedDrawings' ``char1`` with its
``dab`` motion (339 frames at 30 frames/s) to an MP4 of 1024 x 1024 pixels, front camera, each
as a fresh process timed from start to exit (start-up, loading, rendering and encoding):

* AnimatedDrawings: ``render.start(CONFIG)`` with its ``examples/characters/char1`` (drawing,
  mask and joints), ``examples/config/motion/dab.yaml`` and ``retarget/fair1_ppf.yaml``, the
  headless OSMesa view (``USE_MESA: True``), codec ``mp4v`` (OpenCV's wheels carry no H.264
  encoder: with ``avc1`` no video is written);
* sheetanim: ``sheetanim render P --motion dab.bvh --size 1024 --format mp4 --camera front
  --workers 2`` on a project made once by ``sheetanim init texture.png --joints
  char_cfg.yaml`` and ``sheetanim register`` (timed apart: AnimatedDrawings' own set-up, the
  mask and the joints, comes ready-made in its example folder).

The runs are paired and alternate (AD, sheetanim, then sheetanim, AD, ...), the median of each
is reported with the load average before every run: on a shared machine only a paired ratio
means anything. Prints a table and writes ``benchmarks/results/peers.json``.

AnimatedDrawings is no dependency of sheetanim and CI has not got it: without it the script
says so and exits 0. To install it beside the repository (the default places, or set
``ANIMATED_DRAWINGS_ROOT`` and ``ANIMATED_DRAWINGS_PYTHON``)::

    apt-get install libosmesa6        # its headless view renders through OSMesa
    git clone https://github.com/facebookresearch/AnimatedDrawings ../peers/AnimatedDrawings
    python3.10 -m venv ../peers/ad_venv     # its pins (numpy 1.24) predate Python 3.12
    ../peers/ad_venv/bin/pip install numpy==1.24.4 scipy==1.10.0 scikit-image==0.19.3 \
        scikit-learn==1.1.2 shapely==1.8.5.post1 opencv-python==4.6.0.66 Pillow==10.1.0 \
        glfw==2.5.5 PyOpenGL==3.1.6 PyYAML==6.0.1 tqdm==4.66.3
    ../peers/ad_venv/bin/pip install --no-deps -e ../peers/AnimatedDrawings

(its setup.py also pins torchserve, Flask and requests, which only its drawing detector's
server needs).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results" / "peers.json"
AD_ROOT = Path(os.environ.get("ANIMATED_DRAWINGS_ROOT", ROOT.parent / "peers" / "AnimatedDrawings"))
AD_PYTHON = Path(os.environ.get("ANIMATED_DRAWINGS_PYTHON",
                                ROOT.parent / "peers" / "ad_venv" / "bin" / "python"))
SIZE = 1024

AD_CONFIG = """scene:
  ANIMATED_CHARACTERS:
    - character_cfg: {character}/char_cfg.yaml
      motion_cfg: examples/config/motion/dab.yaml
      retarget_cfg: examples/config/retarget/fair1_ppf.yaml
view:
  WINDOW_DIMENSIONS: [{size}, {size}]
  USE_MESA: True
controller:
  MODE: video_render
  OUTPUT_VIDEO_PATH: {video}
  OUTPUT_VIDEO_CODEC: mp4v
"""


def _timed(command: list[str], cwd: Path, log: Path) -> dict:
    """Run ``command`` to its end: wall seconds, peak RSS (MB) of its largest process, load."""
    load = os.getloadavg()
    with log.open("w") as out:
        start = time.perf_counter()
        process = subprocess.Popen(command, cwd=cwd, stdout=out, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(process.pid, 0)
        seconds = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        sys.exit(f"{command[0]} failed ({process.returncode}); its output: {log}")
    return {"seconds": round(seconds, 2), "peak_rss_mb": round(usage.ru_maxrss / 1024),
            "load_before": [round(x, 2) for x in load],
            "load_after": [round(x, 2) for x in os.getloadavg()]}


def _frames(video: Path) -> int:
    """How many frames the MP4 holds (0 when there is none)."""
    import cv2

    if not video.is_file():
        return 0
    capture = cv2.VideoCapture(str(video))
    count = 0
    while capture.grab():
        count += 1
    return count


def _sheetanim(*args: str) -> list[str]:
    return [sys.executable, "-m", "sheetanim", *args]


def make_project(work: Path, character: Path) -> tuple[Path, dict]:
    """Init and register char1 as a sheetanim project; the seconds each step took."""
    project = work / "char1.sheetanim"
    init = _timed(_sheetanim("init", str(character / "texture.png"), "-o", str(project),
                             "--joints", str(character / "char_cfg.yaml")),
                  ROOT, work / "init.log")
    register = _timed(_sheetanim("register", str(project)), ROOT, work / "register.log")
    return project, {"init": init, "register": register}


def run_ad(work: Path, character: Path, index: int) -> dict:
    """One AnimatedDrawings process writing the MP4."""
    video = work / f"ad_{index}" / "video.mp4"
    config = work / f"ad_{index}.yaml"
    config.write_text(AD_CONFIG.format(character=character, size=SIZE, video=video))
    command = [str(AD_PYTHON), "-c",
               f"from animated_drawings import render; render.start({str(config)!r})"]
    record = _timed(command, AD_ROOT, work / f"ad_{index}.log")
    return {**record, "frames": _frames(video), "command": command}


def run_sheetanim(work: Path, project: Path, bvh: Path, index: int) -> dict:
    """One ``sheetanim render`` process writing the MP4 into a fresh folder (no resuming)."""
    out = work / f"sheetanim_{index}"
    command = _sheetanim("render", str(project), "--motion", str(bvh), "--out", str(out),
                         "--size", str(SIZE), "--format", "mp4", "--camera", "front",
                         "--workers", "2", "--no-progress", "--json")
    log = work / f"sheetanim_{index}.log"
    record = _timed(command, ROOT, log)
    stages = json.loads(log.read_text().strip().splitlines()[-1]).get("stages")
    return {**record, "frames": _frames(out / "animation.mp4"), "stages": stages,
            "png_left": len(list((out / "frames").glob("*.png"))), "command": command}


def _summary(runs: list[dict]) -> dict:
    return {"median_s": statistics.median(r["seconds"] for r in runs),
            "runs_s": [r["seconds"] for r in runs],
            "peak_rss_mb": max(r["peak_rss_mb"] for r in runs),
            "frames": sorted({r["frames"] for r in runs})}


def main() -> int:
    """Time both tools, print the table and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="runs of each tool (default 3)")
    parser.add_argument("--project", type=Path,
                        help="a registered char1 project to reuse (default: made anew)")
    args = parser.parse_args()
    if not (AD_ROOT / "animated_drawings").is_dir() or not AD_PYTHON.is_file():
        print(f"AnimatedDrawings not found ({AD_ROOT}, {AD_PYTHON}): skipped. "
              "See this script's docstring to install it.")
        return 0
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    character = AD_ROOT / "examples" / "characters" / "char1"
    bvh = AD_ROOT / "examples" / "bvh" / "fair1" / "dab.bvh"
    with tempfile.TemporaryDirectory(prefix="peers_") as tmp:
        work = Path(tmp)
        setup = {}
        project = args.project
        if project is None:
            project, setup = make_project(work, character)
        ad, sa = [], []
        for i in range(args.runs):
            order = ("ad", "sheetanim") if i % 2 == 0 else ("sheetanim", "ad")
            for tool in order:
                if tool == "ad":
                    ad.append(run_ad(work, character, i))
                else:
                    sa.append(run_sheetanim(work, project, bvh, i))
                latest = (ad if tool == "ad" else sa)[-1]
                print(f"run {i} {tool:>16}: {latest['seconds']:6.1f} s  "
                      f"{latest['peak_rss_mb']:4d} MB  {latest['frames']} frames  "
                      f"load {latest['load_before'][0]:.1f}", flush=True)
    result = {
        "what": "char1 + dab, 339 frames, 1024x1024 MP4, front camera, whole process",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
        "animateddrawings": {**_summary(ad), "runs": ad,
                             "commit": _commit(AD_ROOT)},
        "sheetanim": {**_summary(sa), "runs": sa, "setup": setup, "commit": _commit(ROOT)},
    }
    result["ad_over_sheetanim"] = round(result["animateddrawings"]["median_s"]
                                        / result["sheetanim"]["median_s"], 2)
    _print_table(result)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {RESULTS.relative_to(ROOT)}")
    return 0


def _commit(folder: Path) -> str | None:
    head = subprocess.run(["git", "-C", str(folder), "rev-parse", "HEAD"],
                          capture_output=True, text=True, check=False)
    return head.stdout.strip() or None


def _print_table(result: dict) -> None:
    print(f"\n{'tool':<18}{'median s':>10}{'runs s':>26}{'peak MB':>9}{'frames':>8}")
    for name in ("animateddrawings", "sheetanim"):
        row = result[name]
        runs = " ".join(f"{s:.1f}" for s in row["runs_s"])
        print(f"{name:<18}{row['median_s']:>10.1f}{runs:>26}{row['peak_rss_mb']:>9}"
              f"{','.join(map(str, row['frames'])):>8}")
    print(f"AnimatedDrawings / sheetanim: {result['ad_over_sheetanim']:.2f}x (paired, "
          "alternating; load averages per run in the JSON)")
    for step, record in result["sheetanim"]["setup"].items():
        print(f"sheetanim {step} (once, not in the pairing): {record['seconds']:.1f} s")


if __name__ == "__main__":
    raise SystemExit(main())
