"""Render worker processes for parallel export, kept warm between exports.

A worker is a process started with the ``spawn`` method (a GL context must never be forked)
that loads sheetanim, makes its own :class:`~sheetanim.render.FrameRenderer` and then waits:
for each export it is sent the job once, takes chunks (:meth:`AnimationJob.chunks`) from a
queue it shares with the other workers and the exporting process, writes their files itself
and reports each finished frame. Starting one takes seconds (imports, GL context, the first
frame's kernels), so :class:`RenderWorkers` can be made early (the ``render`` command starts
them before it loads and registers anything) and reused by several exports;
:func:`sheetanim.animation.export_animation` makes a short-lived set when given a
count instead.

Chunks restart the smoothing, so which process renders a chunk changes nothing in it. A worker
ends itself within :data:`PARENT_POLL_S` seconds of its parent's death (kill -9 or SIGTERM of the
``render`` command, which run no clean-up), so no orphan goes on writing into the folder a rerun
resumes in.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from sheetanim._timing import timed
from sheetanim.animation._frames import AnimationJob, FrameLayers, iter_animation_frames
from sheetanim.animation._stream import RING_SLOTS, FrameRing, video_frame
from sheetanim.errors import InputError, SheetanimError
from sheetanim.io.frame_svg import write_frame_svg
from sheetanim.io.frame_writers import frame_path, write_frame_layers
from sheetanim.io.openraster import write_openraster
from sheetanim.render import FrameRenderer

PARENT_POLL_S = 0.25
"""How often a worker checks that the process that started it still runs, seconds."""


def write_frame(folder: Path, layers: FrameLayers, options, size: tuple[int, int]) -> None:
    """All of one frame's files (``options``: an ExportOptions), the composite PNG last.

    The composite PNG is written only when ``options.writes_png`` (see
    :func:`~sheetanim.io.frame_writers.write_frame_layers`); a video needs none.
    """
    if "svg" in options.formats:
        write_frame_svg(frame_path(folder, "svg", layers.frame),
                        layers.detail_strokes + layers.strokes, size, layers.colour_regions)
    if "ora" in options.formats:
        # Top first, as OpenRaster's stack lists them: lines over details over colour.
        stack = [(name, layers.layers()[name]) for name in ("lines", "details", "colour")]
        write_openraster(frame_path(folder, "ora", layers.frame),
                         [(name, image) for name, image in stack if image is not None],
                         layers.composite)
    if options.writes_png:
        extra = ({k: v for k, v in layers.layers().items() if v is not None}
                 if options.layers else {})
        write_frame_layers(folder, layers.frame, layers.composite, extra)


def render_chunk(job: AnimationJob, chunk: range, done: set[int], folder: Path, options,
                 renderer: FrameRenderer, timings: dict,
                 report: Callable[[int, int, int], None], pipelined: bool = True,
                 video: Callable[[int, np.ndarray], None] | None = None) -> None:
    """Render one chunk from its start.

    Write the frames not in ``done``; ``report(frame, reused_bones, drawn_bones)`` after each.
    ``video(frame, rgb)`` gets every frame of the chunk over white ((H, W, 3) uint8), those
    in ``done`` too (their files are there, the video being made is not).
    """
    timings.setdefault("write", 0.0)
    for layers in iter_animation_frames(job, chunk, renderer=renderer, timings=timings,
                                        pipelined=pipelined):
        if video is not None:
            with timed(timings, "video"):
                video(layers.frame, video_frame(layers.composite))
        if layers.frame in done:
            continue
        with timed(timings, "write"):
            write_frame(folder, layers, options, job.size)
        report(layers.frame, layers.reused_bones, layers.drawn_bones)


@contextmanager
def one_thread_per_library() -> Iterator[None]:
    """OpenCV and numba on one thread while export processes fill the cores.

    (their own thread pools on top only add contention); the previous settings come back after. A
    user's explicit setting (environment) wins.
    """
    import cv2
    import numba

    threads = cv2.getNumThreads(), numba.get_num_threads()
    if "OPENCV_NUM_THREADS" not in os.environ:
        cv2.setNumThreads(1)
    if "NUMBA_NUM_THREADS" not in os.environ:
        numba.set_num_threads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(threads[0])
        numba.set_num_threads(threads[1])


def _watch_parent(parent: int) -> None:
    """End this process (at once, no clean-up) when ``parent`` is no longer its parent.

    An orphan is re-parented (to init or a subreaper), so its parent id changes; polling it
    works whatever the worker's main thread is blocked in (a queue, GL, numba).
    """

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(3)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _worker_main(inbox, tasks, results, parent: int, index: int, free) -> None:
    """A worker process: a renderer, then chunks of every export it is sent.

    A worker process: a renderer, then for every export sent to ``inbox`` chunks from ``tasks``
    until a None; a None in ``inbox`` ends it, and so does the death of ``parent`` (a pid).
    An export with videos names a shared-memory ring (``free``: its free slots) the worker
    hands its frames through, as ``("video", index, frame, slot)`` messages.
    """
    _watch_parent(parent)
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    # Mesa's rasteriser threads too (read when Mesa loads, after this).
    os.environ.setdefault("LP_NUM_THREADS", "1")
    try:
        with one_thread_per_library(), FrameRenderer() as renderer:
            while (export := inbox.get()) is not None:
                job, folder, options, done, ring_name = export
                ring = None if ring_name is None else FrameRing(
                    ring_name, (job.size[1], job.size[0], 3), free)
                video = None if ring is None else (
                    lambda f, rgb, ring=ring: results.put(("video", index, f, ring.put(rgb))))
                timings: dict[str, float] = {}
                while (chunk := tasks.get()) is not None:
                    render_chunk(job, job.chunks()[chunk], done, Path(folder), options,
                                 renderer, timings,
                                 lambda f, r, d: results.put(("frame", f, r, d)), False,
                                 video)
                if ring is not None:
                    ring.close()
                results.put(("finished", timings))
    except BaseException as exc:  # reported to the parent, which raises
        results.put(("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))


class RenderWorkers:
    """``count`` spawned render processes, started at once and kept until :meth:`close`.

    Parameters
    ----------
    count : int
        Processes besides the exporting one (which renders too): ``workers - 1``.

    An export that fails or is interrupted ends the processes (they may be stuck in a
    chunk); the next export through this object starts new ones.
    """

    def __init__(self, count: int) -> None:
        if not (isinstance(count, int) and count >= 1):
            raise InputError(f"expected at least one worker process, got {count!r}",
                             argument="count")
        self.count = count
        self._procs: list = []
        self._start()

    def _start(self) -> None:
        context = mp.get_context("spawn")
        self._tasks, self._results = context.Queue(), context.Queue()
        self._inboxes = [context.Queue() for _ in range(self.count)]
        self._free = [context.Semaphore(RING_SLOTS) for _ in range(self.count)]
        self._procs = [context.Process(target=_worker_main,
                                       args=(inbox, self._tasks, self._results, os.getpid(), i,
                                             free), daemon=True)
                       for i, (inbox, free) in enumerate(zip(self._inboxes, self._free,
                                                              strict=True))]
        for p in self._procs:
            p.start()

    def __enter__(self) -> RenderWorkers:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """End the processes (idle ones finish at once)."""
        for inbox in self._inboxes:
            inbox.put(None)
        self._stop(timeout=10)

    def _stop(self, timeout: float) -> None:
        for p in self._procs:
            p.join(timeout=timeout)
            if p.is_alive():
                p.terminate()
                p.join(timeout=timeout)
        self._procs = []

    def run(self, job: AnimationJob, folder: Path, options, done: set[int], todo: list[int],
            timings: dict, finished: Callable[[int, int, int], None],
            renderer: FrameRenderer,
            video: Callable[[int, np.ndarray], None] | None = None) -> None:
        """Render chunks ``todo`` of ``job`` over the workers and this process.

        This process renders too: its imports, compiled kernels and GL context are warm,
        and its frames need no messages. ``finished(frame, reused, drawn)`` runs here for
        every frame, whoever rendered it; ``video(frame, rgb)`` too, for every frame of the
        chunks (:func:`render_chunk`), the workers' copied out of their shared-memory rings;
        the workers' ``timings`` are added to ``timings``.
        """
        if not self._procs or not all(p.is_alive() for p in self._procs):
            self._stop(timeout=1)
            self._start()
        helpers = min(self.count, len(todo))
        rings = [] if video is None else [
            FrameRing(None, (job.size[1], job.size[0], 3), free)
            for free in self._free[:helpers]]
        try:
            self._run(job, folder, options, done, todo, timings, finished, renderer, video,
                      rings)
        finally:
            for ring in rings:
                ring.close()

    def _run(self, job: AnimationJob, folder: Path, options, done: set[int], todo: list[int],
             timings: dict, finished: Callable[[int, int, int], None],
             renderer: FrameRenderer, video, rings: list[FrameRing]) -> None:
        """:meth:`run` once the rings (one per helper, or none) are made."""
        for i in todo:
            self._tasks.put(i)
        helpers = min(self.count, len(todo))
        for inbox, ring in zip(self._inboxes[:helpers], rings or [None] * helpers,
                               strict=True):
            inbox.put((job, str(folder), options, set(done),
                       None if ring is None else ring.name))
        for _ in range(helpers):
            self._tasks.put(None)
        running = helpers

        def handle(message) -> None:
            nonlocal running
            kind = message[0]
            if kind == "frame":
                finished(*message[1:])
            elif kind == "video":
                _, worker, frame, slot = message
                video(frame, rings[worker].take(slot))
            elif kind == "finished":
                running -= 1
                for key, value in message[1].items():
                    timings[key] = timings.get(key, 0.0) + value
            else:
                raise SheetanimError(f"a render worker failed: {message[1]}")

        def drain() -> None:
            while True:  # the workers' frames so far, without waiting
                try:
                    handle(self._results.get_nowait())
                except queue.Empty:
                    return

        def after_own_frame(frame: int, reused: int, drawn: int) -> None:
            finished(frame, reused, drawn)
            drain()

        def own_video(frame: int, rgb: np.ndarray) -> None:
            video(frame, rgb)
            drain()  # also between frames only the video needs: the workers' rings free

        ok = False
        try:
            with one_thread_per_library():
                while True:
                    try:  # the tasks were all put before: empty means the workers took the rest
                        index = self._tasks.get(timeout=1.0)
                    except queue.Empty:
                        break
                    if index is None:  # a worker's stop: leave it for the worker
                        self._tasks.put(None)
                        break
                    render_chunk(job, job.chunks()[index], set(done), folder, options,
                                 renderer, timings, after_own_frame, False,
                                 None if video is None else own_video)
            while running:
                try:
                    message = self._results.get(timeout=1.0)
                except queue.Empty:
                    if not all(p.is_alive() for p in self._procs):
                        raise SheetanimError("a render worker died without reporting") from None
                    continue
                handle(message)
            ok = True
        finally:
            if not ok:  # stuck mid-chunk or dead: new processes next time
                for p in self._procs:
                    p.terminate()
                self._stop(timeout=10)
