"""Scrubbing the desktop application's preview: time from a frame request to its display.

Run from the repository root: ``.venv/bin/python benchmarks/bench_gui_scrub.py``.
Opens the main window offscreen on the bundled example sheet, registers it, loads the
bundled walk and drives the timeline slider at 512 px with "Draw with strokes" on. The preview
shows each requested frame progressively: a quick draft (plain lines, colours, details) and
then the styled frame (stroke synthesis), or the styled frame at once when cached. Reported,
for each request, the latency to the first frame shown for it (the goal metric), the same for
the requests whose first frame was not cached (drawn for the request), and to its styled
frame:

Each phase runs ROUNDS times, each time from a camera angle not drawn before, so it starts
with nothing cached; frames near the last request are rendered ahead while the threads are
idle, as in use.

- ``step``: one request at a time, 7 frames on from the last, waiting for its styled frame
  before the next (stepping through the shot);
- ``scrub``: a request every 10 ms (faster than frames render), as a fast drag does (a timer
  moves the slider, the event loop sleeps in between); stale requests are replaced, so only
  some are drawn and few get their styled frame (a newer request is waiting by the time the
  draft is shown); the last request's styled frame is waited for.

Two controls in the same run, after the window closed: the same drafts drawn alone on one
thread (what the machine takes for one, without the GUI), and the machine's own stalls (a
busy loop reading the clock: on a virtual machine the host takes the CPU away now and then;
a draft running then is late however fast it is).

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

import numpy as np
from PySide6.QtCore import QEventLoop, QSettings, Qt, QTimer
from sheetanim_gui.app import _wait, make_application
from sheetanim_gui.main_window import MainWindow
from sheetanim_gui.recovery import Recovery

ROOT = Path(__file__).resolve().parents[1]
GOAL_MS = 50.0
ROUNDS = 2  # each phase this many times, from new camera angles; statistics pooled
SCRUB_REQUESTS = 200
STALL_PROBE_S = 10.0


def _stats(ms: list[float]) -> dict[str, float]:
    a = np.asarray(ms)
    if not a.size:
        return {"count": 0}
    return {"count": int(a.size), "median_ms": float(np.median(a)),
            "p90_ms": float(np.percentile(a, 90)), "p99_ms": float(np.percentile(a, 99)),
            "max_ms": float(a.max()), "mean_ms": float(a.mean()),
            "within_goal": float((a <= GOAL_MS).mean())}


def _wait_shown(preview, condition, seconds: float) -> bool:
    """Run the event loop until ``condition()`` holds after a frame was shown.

    Run the event loop, as the application does (it sleeps until an event comes; a frame posted from
    a render thread is shown at once), until ``condition()`` holds after a frame was shown, or
    ``seconds`` pass. No polling timer: one waking the GUI thread every millisecond would take the
    interpreter from the render threads and slow what it measures.
    """
    if condition():
        return True
    loop = QEventLoop()

    def check(_result) -> None:
        if condition():
            loop.quit()

    preview.shown.connect(check)
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()
    preview.shown.disconnect(check)
    return condition()


def _lone_drafts(preview, frames: int) -> list[float]:
    """Milliseconds per draft drawn alone.

    The draft thread's own work for an uncached request
    (:func:`~sheetanim_gui.preview_rendering.pipeline_frame`, the same job) on this thread with the
    preview's threads stopped and no event loop running: what the machine takes for a draft, to hold
    the GUI's latencies against.
    """
    from sheetanim_gui.frame_preview import FrameView
    from sheetanim_gui.preview_rendering import (
        FrameCache,
        PreviewJobs,
        PreviewRequest,
        pipeline_frame,
    )

    from sheetanim.render import FrameRenderer

    preview.shutdown()
    source, scene, style = preview.source(), preview.scene(), preview.style_spec()
    jobs, times = PreviewJobs(), []
    with FrameRenderer() as renderer:
        for azimuth in (-30, 30, 120):
            view = FrameView(float(azimuth), 5.0, preview.size_px)
            for frame in range(-1, frames):  # the first one builds the job: not timed
                request = PreviewRequest(-1, scene, max(frame, 0), view, style, 0.0, source,
                                         True)
                start = time.perf_counter()
                pipeline_frame(request, jobs, FrameCache(), renderer, False)  # nothing cached
                if frame >= 0:
                    times.append(1000 * (time.perf_counter() - start))
    return times


def _stalls(seconds: float) -> dict[str, float]:
    """How often this machine stops a running thread.

    A busy loop on one thread, alone in the process, reading the clock; every gap over 5 ms between
    two readings is time it was not running (on a virtual machine, its CPU taken by the host).
    Drafts hit by such gaps are late however fast the code is.
    """
    gaps = []
    end = time.perf_counter() + seconds
    last = time.perf_counter()
    while last < end:
        now = time.perf_counter()
        if now - last > 0.005:
            gaps.append(1000 * (now - last))
        last = now
    g = np.asarray(gaps)
    return {"seconds": seconds, "gaps_over_5ms": int(g.size),
            "gaps_over_20ms": int((g > 20).sum()), "gaps_over_30ms": int((g > 30).sum()),
            "max_gap_ms": float(g.max()) if g.size else 0.0,
            "stalled_share": float(g.sum() / 1000 / seconds)}


def _latencies(shown: list[tuple]) -> dict[str, list]:
    """Per request, milliseconds to its first frame, its styled frame and a drawn one.

    Per request (serial): ms to its first frame shown, to its styled frame, and to its first frame
    where that was not in the cache at the request (drawn for it, or finished by a draw ahead under
    way; a frame shown from the cache at once has ``seconds`` 0).
    """
    first: dict[int, float] = {}
    styled: dict[int, float] = {}
    drawn = []
    drafts = 0
    for serial, _frame, draft, is_styled, render_s, ms in shown:
        if serial not in first:
            first[serial] = ms
            drafts += draft
            if render_s > 0.0:
                drawn.append(ms)
        if is_styled:
            styled.setdefault(serial, ms)
    return {"first": list(first.values()), "styled": list(styled.values()),
            "first_was_draft": drafts, "drawn": drawn}


def main() -> int:
    """Run the benchmark, write its results; the exit status."""
    app = make_application()
    tmp = Path(tempfile.mkdtemp(prefix="bench-gui-"))
    window = MainWindow(settings=QSettings(str(tmp / "s.ini"), QSettings.Format.IniFormat),
                        recovery=Recovery(tmp / "recovery"))
    window.files.ask_unsaved = lambda: "discard"
    window.show()
    window.files.new_from_sheet(ROOT / "examples" / "hero_sheet.png",
                                joints=ROOT / "examples" / "hero_joints.json")
    _wait(app, lambda: window.doc.is_open and not window.jobs, 120)
    window.register()
    _wait(app, lambda: not window.jobs, 300)
    if window.last_error or not window.files.load_motion(ROOT / "motions" / "walk.bvh"):
        print(window.last_error, file=sys.stderr)
        window.close()
        return 1
    preview, slider = window.preview, window.timeline.slider
    preview.styled.setChecked(True)
    frames = window.doc.frame_count()
    shown = []
    preview.shown.connect(lambda r: shown.append(
        (r.request.serial, r.request.frame, r.draft, r.styled, r.seconds,
         1000 * (time.perf_counter() - r.request.requested))))
    # Warm up: the preview threads create their renderers and the job on the first frame.
    slider.setValue(1)
    _wait(app, lambda: any(s[3] for s in shown), 60)
    load = os.getloadavg()

    def fresh_view(azimuth: int) -> None:
        """A camera angle not drawn yet (nothing of it cached), its first frame drawn."""
        preview.set_azimuth(azimuth)
        serial = preview._serial
        _wait_shown(preview, lambda: any(s[0] == serial and s[3] for s in shown), 60)
        shown.clear()

    step_rows, scrub_rows, last = [], [], []
    for round_ in range(ROUNDS):
        fresh_view(-60 - 20 * round_)
        for n in range(60):
            slider.setValue((n * 7 + 2) % frames)
            serial = preview._serial
            _wait_shown(preview,
                        lambda serial=serial: any(s[0] == serial and s[3] for s in shown), 20)
        step_rows += shown

        fresh_view(60 + 20 * round_)
        requested = 0
        # The slider moved by a timer, as a drag's mouse events move it: the event loop
        # sleeps between them.
        drag, loop = QTimer(), QEventLoop()
        drag.setTimerType(Qt.TimerType.PreciseTimer)
        drag.setInterval(10)

        def move(drag=drag, loop=loop) -> None:
            nonlocal requested
            slider.setValue((requested + 3) % frames)
            requested += 1
            if requested == SCRUB_REQUESTS:
                drag.stop()
                loop.quit()

        drag.timeout.connect(move)
        drag.start()
        loop.exec()
        serial = preview._serial
        _wait_shown(preview,
                    lambda serial=serial: any(s[0] == serial and s[3] for s in shown), 20)
        scrub_rows += shown
        last.append([s for s in shown if s[0] == serial])
    step, scrub = _latencies(step_rows), _latencies(scrub_rows)
    lone = _lone_drafts(preview, frames)
    window.close()
    stalls = _stalls(STALL_PROBE_S)
    result = {
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "load_average": [round(v, 2) for v in load] + [round(v, 2) for v in os.getloadavg()],
        "gl_platform": os.environ.get("PYOPENGL_PLATFORM"),
        "size_px": preview.size_px, "goal_ms": GOAL_MS,
        "mesh": "registered example (hero sheet)", "motion": "bundled walk",
        "note": "latency = slider moved on the GUI thread -> frame shown on the GUI thread; "
                "first = the first frame shown for the request (draft or cached styled), "
                "styled = its styled frame",
    }
    for name, lat in (("step", step), ("scrub", scrub)):
        result[name] = {"requests_shown": len(lat["first"]),
                        "first_was_draft": lat["first_was_draft"],
                        "first_frame": _stats(lat["first"]),
                        "first_frame_not_cached": _stats(lat["drawn"]),
                        "styled_frame": _stats(lat["styled"])}
    result["scrub"].update(
        requests=SCRUB_REQUESTS * ROUNDS,
        last_request_first_ms=[rows[0][5] for rows in last if rows],
        last_request_styled_ms=[next((s[5] for s in rows if s[3]), None) for rows in last])
    result["lone_draft"] = _stats(lone)
    result["stalls"] = stalls
    print(f"load average {result['load_average'][:3]} before, "
          f"{result['load_average'][3:]} after; {ROUNDS} rounds of each phase")

    def row(name: str, k: dict) -> None:
        if not k["count"]:
            print(f"  {name:>22}: none")
            return
        late = round(k["count"] * (1 - k["within_goal"]))
        print(f"  {name:>22}: {k['count']:4d}  median {k['median_ms']:5.1f} ms  "
              f"p90 {k['p90_ms']:5.1f}  p99 {k['p99_ms']:5.1f}  max {k['max_ms']:6.1f}  "
              f"within {GOAL_MS:.0f} ms: {100 * k['within_goal']:5.1f}% ({late} late)")

    for name in ("step", "scrub"):
        r = result[name]
        print(f"{name}: {r['requests_shown']} requests shown, first frame a draft for "
              f"{r['first_was_draft']}")
        for kind in ("first_frame", "first_frame_not_cached", "styled_frame"):
            row(kind, r[kind])
    print("scrub: the last request's first frame after "
          + ", ".join(f"{v:.1f}" for v in result["scrub"]["last_request_first_ms"])
          + " ms, styled after "
          + ", ".join(f"{v or float('nan'):.1f}" for v in result["scrub"]["last_request_styled_ms"])
          + " ms")
    print("control, the same drafts alone (no GUI, nothing else running):")
    row("lone draft", result["lone_draft"])
    st = result["stalls"]
    print(f"machine stalls (busy loop, {st['seconds']:.0f} s): gaps over 5 ms "
          f"{st['gaps_over_5ms']}, over 20 ms {st['gaps_over_20ms']}, over 30 ms "
          f"{st['gaps_over_30ms']}, longest {st['max_gap_ms']:.1f} ms, "
          f"{100 * st['stalled_share']:.1f}% of the time")
    out = ROOT / "benchmarks" / "results" / "gui_scrub.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
