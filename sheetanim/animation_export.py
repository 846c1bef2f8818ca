"""Export an animation: frames rendered (in parallel processes) and written, resumably.

:func:`export_animation` renders an :class:`~sheetanim.animation.AnimationJob`'s frames and
writes them (:mod:`sheetanim.io.frame_writers`): composited PNGs always, per-layer PNGs and
SVGs on request, then MP4, GIF and a sprite sheet assembled from the PNGs.

* **Parallel.** ``workers > 1`` renders in this process and ``workers - 1`` more started with
  the ``spawn`` method (a GL context must never be forked); each builds its own
  :class:`~sheetanim.render.FrameRenderer`, takes chunks (:meth:`AnimationJob.chunks`) from
  one queue, writes their files itself and reports each finished frame. Chunks restart the
  smoothing, so frames are byte-identical to one worker's.
* **Resume.** ``DIR/manifest.json`` records a fingerprint of the job and the frames whose
  files are complete, rewritten atomically after each frame. A rerun with the same
  fingerprint skips complete chunks and rewrites no complete frame; an interrupted chunk is
  rendered again from its start (its smoothing state must be rebuilt) and only its missing
  frames are written. Every file is written then renamed, so no half-written frame appears.
* **Memory.** Frames stream: a worker holds one frame at a time, the parent only messages.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing as mp
import os
import queue
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sheetanim import __version__
from sheetanim.animation import AnimationJob, FrameLayers, iter_animation_frames
from sheetanim.errors import InputError, SheetanimError
from sheetanim.io.frame_writers import (
    FORMATS,
    frame_path,
    read_frames,
    read_manifest,
    remove_stale_temporaries,
    sprite_sheet,
    write_frame_layers,
    write_frame_svg,
    write_manifest,
    write_video,
)
from sheetanim.io.images import write_png
from sheetanim.render import FrameRenderer


@dataclass(frozen=True)
class ExportOptions:
    """What to write.

    Parameters
    ----------
    formats : tuple of str
        Among ``png`` (the composited sequence, always written), ``svg``, ``mp4``, ``gif``,
        ``sprite``.
    layers : bool
        Also write ``lines/``, ``colour/``, ``details/`` PNG sequences.
    fps : float, optional
        Video frame rate; default the motion's.
    """

    formats: tuple[str, ...] = ("png",)
    layers: bool = False
    fps: float | None = None

    def __post_init__(self) -> None:
        formats = tuple(dict.fromkeys(str(f).strip().lower() for f in self.formats if f))
        bad = [f for f in formats if f not in FORMATS]
        if bad:
            raise InputError(f"expected formats among {', '.join(FORMATS)}, got "
                             f"{', '.join(bad)}", argument="--format")
        object.__setattr__(self, "formats", formats)


@dataclass(frozen=True)
class ExportReport:
    """What an export did.

    Parameters
    ----------
    frames : int
        Frames of the range (complete now).
    rendered : int
        Frames rendered by this call (0 when everything was already complete).
    seconds : float
    stages : dict of str to float
        Seconds per stage, summed over workers (``geometry``, ``strokes``, ``colour``,
        ``details``, ``raster``, ``write``), plus ``assemble`` (videos, sprite sheet).
    outputs : tuple of str
        Whole-animation files written, relative to the folder.
    reused_share : float
        Share of drawn bones whose strokes the smoothing reused.
    """

    frames: int
    rendered: int
    seconds: float
    stages: dict[str, float] = field(default_factory=dict)
    outputs: tuple[str, ...] = ()
    reused_share: float = 0.0

    @property
    def fps(self) -> float:
        return self.rendered / self.seconds if self.seconds > 0 else 0.0


def job_fingerprint(job: AnimationJob, options: ExportOptions) -> str:
    """A digest of everything that decides the exported files."""
    digest = hashlib.sha256()

    def add(*values) -> None:
        for value in values:
            if isinstance(value, np.ndarray):
                digest.update(np.ascontiguousarray(value).tobytes())
            else:
                digest.update(repr(value).encode())

    add(job.mesh.vertices, job.mesh.faces, job.mesh.weights, job.motion.rotations,
        job.motion.root_positions, job.motion.skeleton.rest_positions, job.camera, job.size,
        job.frame_range, job.smoothing, job.line_width, job.chunk_frames,
        sorted(job.synthesis_options.items()), options.layers, sorted(options.formats))
    add(__version__)  # another release may draw the same job differently
    if job.style is not None:
        add(job.style.contour, job.style.spacing, job.style.average_overlap,
            job.style.break_penalty)
        for s in job.style.strokes:
            add(s.stroke.points, s.stroke.pressure, s.stroke.width, s.stroke.colour,
                s.segment_start, s.segment_length, s.sample_indices, s.sample_positions)
    if job.colours is not None:
        add(job.colours.colours)
    if job.details is not None:
        add(job.details.faces, job.details.barycentric, job.details.offsets,
            job.details.widths, job.details.colours)
    if job.redraws is not None:
        add(json.dumps(job.redraws.to_record(), sort_keys=True))
    return digest.hexdigest()[:32]


def write_frame(folder: Path, layers: FrameLayers, options: ExportOptions,
                size: tuple[int, int]) -> None:
    """All of one frame's files; the composite last (see
    :func:`~sheetanim.io.frame_writers.write_frame_layers`)."""
    if "svg" in options.formats:
        write_frame_svg(frame_path(folder, "svg", layers.frame),
                        layers.detail_strokes + layers.strokes, size, layers.colour)
    extra = {k: v for k, v in layers.layers().items() if v is not None} if options.layers else {}
    write_frame_layers(folder, layers.frame, layers.composite, extra)


def _render_chunk(job: AnimationJob, chunk: range, done: set[int], folder: Path,
                  options: ExportOptions, renderer: FrameRenderer, timings: dict,
                  report: Callable[[int, int, int], None], pipelined: bool = True) -> None:
    """Render one chunk from its start; write the frames not already complete."""
    timings.setdefault("write", 0.0)
    for layers in iter_animation_frames(job, chunk, renderer=renderer, timings=timings,
                                        pipelined=pipelined):
        if layers.frame in done:
            continue
        t = time.perf_counter()
        write_frame(folder, layers, options, job.size)
        timings["write"] += time.perf_counter() - t
        report(layers.frame, layers.reused_bones, layers.drawn_bones)


@contextmanager
def _one_thread_per_library() -> Iterator[None]:
    """OpenCV and numba on one thread while export processes fill the cores (their own
    thread pools on top only add contention); the previous settings come back after. A
    user's explicit setting (environment) wins."""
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


def _worker_main(job: AnimationJob, folder: str, options: ExportOptions, done: set[int],
                 tasks, results) -> None:
    """A worker process: its own renderer, chunks from ``tasks`` until a None."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    # Mesa's rasteriser threads too (read when Mesa loads, after this); see
    # _one_thread_per_library.
    os.environ.setdefault("LP_NUM_THREADS", "1")
    timings: dict[str, float] = {}
    try:
        with _one_thread_per_library(), FrameRenderer() as renderer:
            while True:
                index = tasks.get()
                if index is None:
                    break
                _render_chunk(job, job.chunks()[index], done, Path(folder), options,
                              renderer, timings,
                              lambda f, r, d: results.put(("frame", f, r, d)), False)
        results.put(("finished", timings))
    except BaseException as exc:  # reported to the parent, which raises
        results.put(("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))


def export_animation(job: AnimationJob, folder: str | os.PathLike,
                     options: ExportOptions = ExportOptions(), *, workers: int = 1,
                     progress: Callable[[int, int], None] | None = None,
                     renderer: FrameRenderer | None = None) -> ExportReport:
    """Render and write every frame of ``job`` into ``folder``, resuming a previous run.

    Parameters
    ----------
    job : AnimationJob
    folder : str or PathLike
        Export folder (created).
    options : ExportOptions
    workers : int
        Processes rendering in parallel; 1 renders in this process.
    progress : callable, optional
        ``progress(done, total)`` after each frame.
    renderer : FrameRenderer, optional
        Reused when given (this process renders chunks also when it runs workers).

    Returns
    -------
    ExportReport
    """
    start_time = time.perf_counter()
    if int(workers) < 1:
        raise InputError(f"expected at least one worker, got {workers}", argument="--workers")
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError("exists and is not a folder", path=folder)
    folder.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(folder)
    fingerprint = job_fingerprint(job, options)
    manifest = read_manifest(folder)
    wanted = set(range(*job.frame_range))
    done: set[int] = set()
    if manifest is not None and manifest["fingerprint"] == fingerprint:
        done = {f for f in manifest["done"] if f in wanted and
                frame_path(folder, "composite", f).is_file()}
    chunks = job.chunks()
    todo = [i for i, c in enumerate(chunks) if not set(c) <= done]
    total = job.frame_count
    timings: dict[str, float] = {}
    counts = [0, 0]
    rendered = 0

    def finished(frame: int, reused: int, drawn: int) -> None:
        nonlocal rendered
        done.add(frame)
        rendered += 1
        counts[0] += reused
        counts[1] += drawn
        write_manifest(folder, fingerprint, job.frame_range, done)
        if progress is not None:
            progress(len(done), total)

    write_manifest(folder, fingerprint, job.frame_range, done)
    if progress is not None:
        progress(len(done), total)
    if todo:
        own = renderer is None
        renderer = FrameRenderer() if own else renderer
        try:
            if int(workers) == 1 or len(todo) == 1:
                for i in todo:
                    _render_chunk(job, chunks[i], set(done), folder, options, renderer,
                                  timings, finished)
            else:
                _run_workers(job, folder, options, done, todo, int(workers), timings,
                             finished, renderer)
        finally:
            if own:
                renderer.close()
    outputs = _assemble(job, folder, options, timings)
    write_manifest(folder, fingerprint, job.frame_range, done, outputs)
    reused_share = counts[0] / counts[1] if counts[1] else 0.0
    return ExportReport(total, rendered, time.perf_counter() - start_time,
                        {k: round(v, 4) for k, v in timings.items()}, tuple(outputs),
                        reused_share)


def _run_workers(job, folder, options, done, todo, workers, timings, finished,
                 renderer: FrameRenderer) -> None:
    """Chunks over ``workers`` processes taking them from one queue: this process and
    ``workers - 1`` spawned ones.

    This process renders too: its imports, compiled kernels and GL context are warm while a
    spawned worker takes seconds to start, and its frames need no messages. Which process
    renders a chunk changes nothing in it (smoothing restarts at every chunk).
    """
    context = mp.get_context("spawn")
    tasks, results = context.Queue(), context.Queue()
    for i in todo:
        tasks.put(i)
    count = min(workers, len(todo)) - 1
    for _ in range(count):
        tasks.put(None)
    procs = [context.Process(target=_worker_main,
                             args=(job, str(folder), options, set(done), tasks, results),
                             daemon=True) for _ in range(count)]
    for p in procs:
        p.start()
    running = count

    def handle(message) -> None:
        nonlocal running
        kind = message[0]
        if kind == "frame":
            finished(*message[1:])
        elif kind == "finished":
            running -= 1
            for key, value in message[1].items():
                timings[key] = timings.get(key, 0.0) + value
        else:
            raise SheetanimError(f"a render worker failed: {message[1]}")

    def after_own_frame(frame: int, reused: int, drawn: int) -> None:
        finished(frame, reused, drawn)
        while True:  # the workers' frames so far, without waiting
            try:
                handle(results.get_nowait())
            except queue.Empty:
                return

    try:
        with _one_thread_per_library():
            while True:
                try:  # the tasks were all put before: empty means the workers took the rest
                    index = tasks.get(timeout=1.0)
                except queue.Empty:
                    break
                if index is None:  # a worker's stop: leave it for the worker
                    tasks.put(None)
                    break
                _render_chunk(job, job.chunks()[index], set(done), folder, options, renderer,
                              timings, after_own_frame, False)
        while running:
            try:
                message = results.get(timeout=1.0)
            except queue.Empty:
                if not any(p.is_alive() for p in procs):
                    raise SheetanimError("a render worker died without reporting") from None
                continue
            handle(message)
    finally:
        for p in procs:
            if p.is_alive() and running:
                p.terminate()
        for p in procs:
            p.join(timeout=10)


def _assemble(job: AnimationJob, folder: Path, options: ExportOptions,
              timings: dict) -> list[str]:
    """Videos and the sprite sheet from the composited PNGs."""
    t = time.perf_counter()
    frames = list(range(*job.frame_range))
    paths = [frame_path(folder, "composite", f) for f in frames]
    fps = options.fps or job.motion.fps
    outputs = []
    for kind in ("mp4", "gif"):
        if kind in options.formats:
            write_video(folder / f"animation.{kind}", read_frames(paths), fps)
            outputs.append(f"animation.{kind}")
    if "sprite" in options.formats:
        write_png(folder / "sprite_sheet.png", sprite_sheet(read_frames(paths), len(paths)))
        outputs.append("sprite_sheet.png")
    timings["assemble"] = timings.get("assemble", 0.0) + time.perf_counter() - t
    return outputs


def parse_frame_range(text: str | None, frames: int) -> tuple[int, int]:
    """``START:END`` (end exclusive, either side optional, negative counts from the end)."""
    if text is None or text.strip() in ("", ":"):
        return 0, frames
    a, sep, b = text.partition(":")
    try:
        start = int(a) if a.strip() else 0
        stop = int(b) if sep and b.strip() else frames
    except ValueError:
        raise InputError(f"expected START:END frame numbers, got {text!r}",
                         argument="--frames") from None
    start = start + frames if start < 0 else start
    stop = stop + frames if stop < 0 else stop
    stop = min(stop, frames)
    if not 0 <= start < stop:
        raise InputError(f"expected a non-empty range within 0:{frames}, got {text!r}",
                         argument="--frames")
    return start, stop


def formats_from_text(text: str | Sequence[str]) -> tuple[str, ...]:
    """``'png,svg,mp4'`` as a tuple (validated by :class:`ExportOptions`)."""
    items = text.split(",") if isinstance(text, str) else list(text)
    return ExportOptions(tuple(items)).formats
