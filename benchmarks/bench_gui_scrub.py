"""Scrubbing the desktop application's preview: time from a frame request to its display.

Run from the repository root: ``.venv/bin/python benchmarks/bench_gui_scrub.py``.
Opens the main window offscreen on the bundled example sheet, registers it, loads the
bundled walk and drives the timeline slider at 512 px:

- ``step``: one request at a time, waiting for each frame (the latency of a single scrub
  step: request on the GUI thread -> rendered on the preview thread -> shown);
- ``scrub``: a request every 10 ms (faster than frames render), as a fast drag does; stale
  requests are replaced, so only some frames are drawn; the latency of each shown frame and
  of the last one are reported.

Goal: a new frame shown within 50 ms of the request. Writes
``benchmarks/results/gui_scrub.json``.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402
from PySide6.QtCore import QSettings  # noqa: E402
from sheetanim_gui.app import _wait, make_application  # noqa: E402
from sheetanim_gui.main_window import MainWindow  # noqa: E402
from sheetanim_gui.recovery import Recovery  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
GOAL_MS = 50.0


def _stats(ms: list[float]) -> dict[str, float]:
    a = np.asarray(ms)
    return {"count": int(a.size), "median_ms": float(np.median(a)),
            "p90_ms": float(np.percentile(a, 90)), "p99_ms": float(np.percentile(a, 99)),
            "max_ms": float(a.max()), "mean_ms": float(a.mean()),
            "within_goal": float((a <= GOAL_MS).mean())}


def main() -> int:
    app = make_application()
    tmp = Path(tempfile.mkdtemp(prefix="bench-gui-"))
    window = MainWindow(settings=QSettings(str(tmp / "s.ini"), QSettings.Format.IniFormat),
                        recovery=Recovery(tmp / "recovery"))
    window.ask_unsaved = lambda: "discard"
    window.show()
    window.new_from_sheet(ROOT / "examples" / "hero_sheet.png",
                          joints=ROOT / "examples" / "hero_joints.json")
    _wait(app, lambda: window.doc.is_open and not window.jobs, 120)
    window.register()
    _wait(app, lambda: not window.jobs, 300)
    if window.last_error or not window.load_motion(ROOT / "motions" / "walk.bvh"):
        print(window.last_error, file=sys.stderr)
        window.close()
        return 1
    preview, slider = window.preview, window.timeline.slider
    frames = window.doc.frame_count()
    shown = []
    preview.shown.connect(lambda r: shown.append((r.request.frame, time.perf_counter()
                                                  - r.request.requested)))
    # Warm up: the preview thread creates its renderer on the first frame.
    slider.setValue(1)
    _wait(app, lambda: bool(shown), 30)

    step = []
    for n in range(80):
        shown.clear()
        slider.setValue((n * 7 + 2) % frames)
        _wait(app, lambda: bool(shown), 10)
        step.append(shown[-1][1] * 1000)

    shown.clear()
    requested = 0
    for n in range(200):
        slider.setValue((n + 3) % frames)
        requested += 1
        end = time.perf_counter() + 0.010
        while time.perf_counter() < end:
            app.processEvents()
            time.sleep(0.001)
    target = (199 + 3) % frames
    _wait(app, lambda: bool(shown) and shown[-1][0] == target, 10)
    scrub = [s[1] * 1000 for s in shown]
    result = {
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "gl_platform": os.environ.get("PYOPENGL_PLATFORM"),
        "size_px": preview.size_px, "goal_ms": GOAL_MS,
        "mesh": "registered example (hero sheet)", "motion": "bundled walk",
        "note": "latency = slider moved on the GUI thread -> frame shown on the GUI thread",
        "step": _stats(step),
        "scrub": {**_stats(scrub), "requests": requested, "frames_shown": len(shown),
                  "last_frame_ms": scrub[-1]},
    }
    window.close()
    for name in ("step", "scrub"):
        r = result[name]
        print(f"{name:>5}: {r['count']:4d} frames shown  median {r['median_ms']:.1f} ms  "
              f"p90 {r['p90_ms']:.1f}  p99 {r['p99_ms']:.1f}  max {r['max_ms']:.1f}  "
              f"within {GOAL_MS:.0f} ms: {100 * r['within_goal']:.0f}%")
    print(f"scrub: {requested} requests, {len(shown)} frames drawn, last frame "
          f"{result['scrub']['last_frame_ms']:.1f} ms after its request")
    out = ROOT / "benchmarks" / "results" / "gui_scrub.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
