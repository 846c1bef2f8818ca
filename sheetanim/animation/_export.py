"""Export an animation: frames rendered (in parallel processes) and written, resumably.

:func:`export_animation` renders an :class:`~sheetanim.animation.AnimationJob`'s frames and
writes them (:mod:`sheetanim.io.frame_writers`): composited PNGs always, per-layer PNGs and
SVGs on request, then MP4, GIF and a sprite sheet assembled from the PNGs.

* **Parallel.** ``workers > 1`` renders in this process and in worker processes
  (:mod:`sheetanim.animation._workers`: started for the export, or given warm), each taking
  chunks (:meth:`AnimationJob.chunks`) from one queue and writing their files itself. Chunks
  restart the smoothing, so frames are byte-identical to one worker's.
* **Resume.** ``DIR/manifest.json`` records a fingerprint of the job and the frames whose
  files are complete, rewritten atomically after each frame. A rerun with the same
  fingerprint skips complete chunks and rewrites no complete frame; an interrupted chunk is
  rendered again from its start (its smoothing state must be rebuilt) and only its missing
  frames are written. Every file is written then renamed, so no half-written frame appears.
* **One export at a time.** The folder is locked while an export uses it
  (:mod:`sheetanim.io.folder_lock`): a second one is refused, naming the process that holds
  it; the lock of a process that died is taken over.
* **Memory.** Frames stream: a worker holds one frame at a time, the parent only messages.
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sheetanim import __version__
from sheetanim._timing import timed
from sheetanim.animation._exchange import assemble_exchange
from sheetanim.animation._frames import AnimationJob
from sheetanim.animation._workers import RenderWorkers, render_chunk
from sheetanim.errors import InputError
from sheetanim.io.folder_lock import folder_lock
from sheetanim.io.frame_writers import (
    FORMATS,
    check_video_fps,
    frame_path,
    read_frames,
    read_manifest,
    remove_stale_temporaries,
    write_manifest,
    write_video,
)
from sheetanim.render import FrameRenderer


@dataclass(frozen=True)
class ExportOptions:
    """What to write.

    Parameters
    ----------
    formats : tuple of str
        Among ``png`` (the composited sequence, always written), ``svg``, ``mp4``, ``gif``,
        ``sprite`` (sheet and atlas JSON), ``ora`` (each frame's layers as OpenRaster),
        ``xdts`` (the PNG cells' exposure sheet): :mod:`sheetanim.animation._exchange`.
    layers : bool
        Also write ``lines/``, ``colour/``, ``details/`` PNG sequences.
    fps : float, optional
        Video frame rate, 1 to 240 (:data:`~sheetanim.io.frame_writers.VIDEO_FPS_RANGE`);
        default the motion's. The motion is expected at this rate already
        (:func:`sheetanim.motion.resample`, the ``render`` command's ``--fps``): this only
        times the frames.
    hold : int
        Frames each drawing is held in the videos (2: on twos, the motion at half ``fps``).
    """

    formats: tuple[str, ...] = ("png",)
    layers: bool = False
    fps: float | None = None
    hold: int = 1

    def __post_init__(self) -> None:
        formats = tuple(dict.fromkeys(str(f).strip().lower() for f in self.formats if f))
        bad = [f for f in formats if f not in FORMATS]
        if bad:
            raise InputError(f"expected formats among {', '.join(FORMATS)}, got "
                             f"{', '.join(bad)}", argument="--format")
        object.__setattr__(self, "formats", formats)
        if self.fps is not None:
            object.__setattr__(self, "fps", check_video_fps(self.fps, "--fps"))
        if int(self.hold) != self.hold or not 1 <= self.hold <= 8:
            raise InputError(f"expected each drawing held 1 to 8 frames, got {self.hold!r}",
                             argument="hold")
        object.__setattr__(self, "hold", int(self.hold))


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
    files : tuple of str
        The export's files, relative to the folder: every frame's composited PNG, then every
        frame's SVG and OpenRaster file when ``svg`` and ``ora`` were asked, then ``outputs``
        (the ``layers`` PNGs left out).
    """

    frames: int
    rendered: int
    seconds: float
    stages: dict[str, float] = field(default_factory=dict)
    outputs: tuple[str, ...] = ()
    reused_share: float = 0.0
    files: tuple[str, ...] = ()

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
    if job.texture is not None:
        add(job.texture.coordinates, job.texture.weights, *job.texture.images)
    if job.details is not None:
        add(job.details.faces, job.details.barycentric, job.details.offsets,
            job.details.widths, job.details.colours)
    if job.redraws is not None:
        for r in job.redraws.redraws:
            add(r.frame, r.bones, r.bound.view, r.bound.stroke_index, r.bound.faces,
                r.bound.barycentric, r.bound.offsets, r.bound.pressure, r.bound.widths,
                r.bound.colours, r.bound.pixels_per_metre)
    return digest.hexdigest()[:32]


def export_animation(job: AnimationJob, folder: str | os.PathLike,
                     options: ExportOptions = ExportOptions(), *,
                     workers: int | RenderWorkers = 1,
                     progress: Callable[[int, int], None] | None = None,
                     renderer: FrameRenderer | None = None) -> ExportReport:
    """Render and write every frame of ``job`` into ``folder``, resuming a previous run.

    Parameters
    ----------
    job : AnimationJob
    folder : str or PathLike
        Export folder (created).
    options : ExportOptions
    workers : int or RenderWorkers
        Processes rendering in parallel, this one included: 1 renders here only; more start
        ``workers - 1`` for this export; a :class:`~sheetanim.animation.RenderWorkers`
        (started earlier, warm) renders with this process.
    progress : callable, optional
        ``progress(done, total)`` after each frame.
    renderer : FrameRenderer, optional
        Reused when given (this process renders chunks also when it runs workers).

    Returns
    -------
    ExportReport
    """
    start_time = time.perf_counter()
    if isinstance(workers, RenderWorkers):
        pool = workers.count + 1
    else:
        try:
            pool = int(workers)
        except (TypeError, ValueError):
            pool = 0
        if pool < 1:
            raise InputError(f"expected at least one worker, got {workers!r}",
                             argument="--workers")
        pool = None if pool == 1 else pool
    if options.fps is None and {"mp4", "gif"} & set(options.formats):
        # Refused before any frame renders, not after: a video of this rate would not encode.
        check_video_fps(job.motion.fps, "--fps (the motion's frame rate)")
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError("exists and is not a folder", path=folder)
    folder.mkdir(parents=True, exist_ok=True)
    with folder_lock(folder):  # a second export into it is refused, naming this process
        return _export_held(job, folder, options, workers, pool, progress, renderer,
                            start_time)


def _export_held(job: AnimationJob, folder: Path, options: ExportOptions,
                 workers: int | RenderWorkers, pool: int | None,
                 progress: Callable[[int, int], None] | None, renderer: FrameRenderer | None,
                 start_time: float) -> ExportReport:
    """:func:`export_animation` once the folder is held (``pool``: processes, None for one)."""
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
            if pool is None or len(todo) == 1:
                for i in todo:
                    render_chunk(job, chunks[i], set(done), folder, options, renderer,
                                 timings, finished)
            elif isinstance(workers, RenderWorkers):
                workers.run(job, folder, options, done, todo, timings, finished, renderer)
            else:
                with RenderWorkers(min(pool, len(todo)) - 1) as helpers:
                    helpers.run(job, folder, options, done, todo, timings, finished, renderer)
        finally:
            if own:
                renderer.close()
    outputs: list[str] = []
    try:
        _assemble(job, folder, options, timings, outputs)
    finally:  # the manifest lists the outputs verified, also when a later one failed
        write_manifest(folder, fingerprint, job.frame_range, done, outputs)
    reused_share = counts[0] / counts[1] if counts[1] else 0.0
    kinds = ["composite"] + [kind for kind in ("svg", "ora") if kind in options.formats]
    files = [frame_path(folder, kind, f).relative_to(folder).as_posix() for kind in kinds
             for f in range(*job.frame_range)]
    return ExportReport(total, rendered, time.perf_counter() - start_time,
                        {k: round(v, 4) for k, v in timings.items()}, tuple(outputs),
                        reused_share, tuple(files + outputs))


def _assemble(job: AnimationJob, folder: Path, options: ExportOptions, timings: dict,
              outputs: list[str]) -> None:
    """Videos and the sprite sheet from the composited PNGs.

    Each appended to ``outputs`` once it is written and verified.
    """
    paths = [frame_path(folder, "composite", f) for f in range(*job.frame_range)]
    fps = options.fps or job.motion.fps * options.hold
    with timed(timings, "assemble"):
        for kind in ("mp4", "gif"):
            if kind in options.formats:
                write_video(folder / f"animation.{kind}", read_frames(paths), fps,
                            hold=options.hold)
                outputs.append(f"animation.{kind}")
        assemble_exchange(range(*job.frame_range), folder, options.formats, fps,
                          options.hold, outputs)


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
