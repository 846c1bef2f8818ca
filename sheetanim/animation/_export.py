"""Export an animation: frames rendered (in parallel processes) and written, resumably.

:func:`export_animation` renders an :class:`~sheetanim.animation.AnimationJob`'s frames and
writes them (:mod:`sheetanim.io.frame_writers`): composited PNGs, per-layer PNGs, SVGs and
OpenRaster files as asked; MP4 and GIF encoded while the frames render
(:mod:`sheetanim.animation._stream`: in frame order, whichever process finished them, no PNG
on the way); a sprite sheet and exposure sheet assembled from the PNGs after.

* **Parallel.** ``workers > 1`` renders in this process and in worker processes
  (:mod:`sheetanim.animation._workers`: started for the export, or given warm), each taking
  chunks (:meth:`AnimationJob.chunks`) from one queue and writing their files itself. Chunks
  restart the smoothing, so frames are byte-identical to one worker's.
* **Resume.** ``DIR/manifest.json`` records a fingerprint of the job and the frames whose
  files are complete, rewritten atomically after each frame. A rerun with the same
  fingerprint skips complete chunks and rewrites no complete frame; an interrupted chunk is
  rendered again from its start (its smoothing state must be rebuilt) and only its missing
  frames are written. Every file is written then renamed, so no half-written frame appears.
  A video the previous run did not finish needs every frame again: from this export's PNGs
  where it writes them, else the chunks are rendered again (their files are not rewritten).
* **One export at a time.** The folder is locked while an export uses it
  (:mod:`sheetanim.io.folder_lock`): a second one is refused, naming the process that holds
  it; the lock of a process that died is taken over.
* **Memory.** Frames stream: a worker holds one frame at a time; the parent holds the video
  frames that came early, spilled to raw files past a budget.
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
from sheetanim.animation._stream import VideoStream
from sheetanim.animation._workers import RenderWorkers, render_chunk
from sheetanim.errors import InputError
from sheetanim.io.folder_lock import folder_lock
from sheetanim.io.frame_writers import (
    FORMATS,
    VIDEO_FORMATS,
    VideoWriter,
    check_video_fps,
    frame_path,
    read_frames,
    read_manifest,
    remove_stale_temporaries,
    write_manifest,
)
from sheetanim.render import FrameRenderer


@dataclass(frozen=True)
class ExportOptions:
    """What to write.

    Parameters
    ----------
    formats : tuple of str
        Among ``png`` (the composited sequence), ``svg``, ``mp4``, ``gif``, ``sprite``
        (sheet and atlas JSON), ``ora`` (each frame's layers as OpenRaster), ``xdts`` (the
        PNG cells' exposure sheet): :mod:`sheetanim.animation._exchange`. The PNGs are
        written when asked, and for ``layers``, ``sprite`` and ``xdts``, which are made of
        them (:attr:`writes_png`); a video alone leaves none.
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
        object.__setattr__(self, "formats", formats or ("png",))
        if self.fps is not None:
            object.__setattr__(self, "fps", check_video_fps(self.fps, "--fps"))
        if int(self.hold) != self.hold or not 1 <= self.hold <= 8:
            raise InputError(f"expected each drawing held 1 to 8 frames, got {self.hold!r}",
                             argument="hold")
        object.__setattr__(self, "hold", int(self.hold))

    @property
    def writes_png(self) -> bool:
        """The composited PNG sequence is written (asked, or made into other files)."""
        return self.layers or bool({"png", "sprite", "xdts"} & set(self.formats))

    @property
    def videos(self) -> tuple[str, ...]:
        """The video formats asked, in :data:`~sheetanim.io.frame_writers.VIDEO_FORMATS`."""
        return tuple(kind for kind in VIDEO_FORMATS if kind in self.formats)

    @property
    def frame_marker(self) -> str | None:
        """The kind of file written last for each frame (its presence: the frame complete).

        None when no file is written per frame (a video alone).
        """
        if self.writes_png:
            return "composite"
        return next((kind for kind in ("ora", "svg") if kind in self.formats), None)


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
        ``details``, ``raster``, ``write``, ``video``: frames handed to the encoder), plus
        ``assemble`` (the videos finished and verified, sprite sheet).
    outputs : tuple of str
        Whole-animation files written, relative to the folder.
    reused_share : float
        Share of drawn bones whose strokes the smoothing reused.
    files : tuple of str
        The export's files, relative to the folder: every frame's composited PNG when
        written, then every frame's SVG and OpenRaster file when ``svg`` and ``ora`` were
        asked, then ``outputs`` (the ``layers`` PNGs left out).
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
        sorted(job.synthesis_options.items()), options.layers, sorted(options.formats),
        options.fps, options.hold)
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
    frames = range(*job.frame_range)
    done, outputs = _resumed(folder, fingerprint, frames, options)
    videos = [kind for kind in options.videos if f"animation.{kind}" not in outputs]
    chunks = job.chunks()
    # A frame is needed for its files, or for a video when no PNG of it can be read back.
    files_needed = options.frame_marker is not None
    needed = {f for f in frames if (files_needed and f not in done)
              or (videos and not options.writes_png)}
    todo = [i for i, c in enumerate(chunks) if needed & set(c)]
    total = job.frame_count
    timings: dict[str, float] = {}
    counts = [0, 0]
    rendered = 0

    def tick(frame: int) -> None:
        needed.discard(frame)
        if progress is not None:
            progress(total - len(needed), total)

    def finished(frame: int, reused: int, drawn: int) -> None:
        nonlocal rendered
        done.add(frame)
        rendered += 1
        counts[0] += reused
        counts[1] += drawn
        if options.frame_marker is not None:
            write_manifest(folder, fingerprint, job.frame_range, done, sorted(outputs))
        tick(frame)

    write_manifest(folder, fingerprint, job.frame_range, done, sorted(outputs))
    if progress is not None:
        progress(total - len(needed), total)
    stream = _video_stream(job, folder, options, videos, {f for i in todo for f in chunks[i]})
    video = None
    if stream is not None:
        def video(frame: int, rgb: np.ndarray) -> None:
            stream.put(frame, rgb)
            if frame in done:  # its files are there: the video was what it was needed for
                tick(frame)
    try:
        if todo:
            _render(job, folder, options, workers, pool, renderer, chunks, todo, done,
                    timings, finished, video)
    except BaseException:
        if stream is not None:
            stream.abort()
        raise
    try:
        with timed(timings, "assemble"):
            if stream is not None:
                stream.finish(outputs)
            assemble_exchange(frames, folder, options.formats,
                              options.fps or job.motion.fps * options.hold, options.hold,
                              outputs)
    finally:  # the manifest lists the outputs verified, also when a later one failed
        write_manifest(folder, fingerprint, job.frame_range, done, outputs)
    reused_share = counts[0] / counts[1] if counts[1] else 0.0
    kinds = (["composite"] if options.writes_png else []) + [
        kind for kind in ("svg", "ora") if kind in options.formats]
    files = [frame_path(folder, kind, f).relative_to(folder).as_posix() for kind in kinds
             for f in frames]
    return ExportReport(total, rendered, time.perf_counter() - start_time,
                        {k: round(v, 4) for k, v in timings.items()}, tuple(outputs),
                        reused_share, tuple(files + outputs))


def _resumed(folder: Path, fingerprint: str, frames: range,
             options: ExportOptions) -> tuple[set[int], list[str]]:
    """What a previous run of the same export finished: its frames and its outputs.

    A frame counts when its last file is there (none without files per frame: nothing of
    a video-only export outlives its run but the finished video).
    """
    manifest = read_manifest(folder)
    if manifest is None or manifest["fingerprint"] != fingerprint:
        return set(), []
    marker = options.frame_marker
    done = set() if marker is None else {
        f for f in manifest["done"] if f in frames and frame_path(folder, marker, f).is_file()}
    outputs = [name for name in manifest.get("outputs", [])
               if name in {f"animation.{kind}" for kind in options.videos}
               and (folder / name).is_file()]
    return done, outputs


def _video_stream(job: AnimationJob, folder: Path, options: ExportOptions,
                  videos: Sequence[str], rendered: set[int]) -> VideoStream | None:
    """The encoders of ``videos`` fed in frame order (None without any)."""
    if not videos:
        return None
    fps = options.fps or job.motion.fps * options.hold
    writers: list[VideoWriter] = []
    try:
        for kind in videos:
            writers.append(VideoWriter(folder / f"animation.{kind}", fps, hold=options.hold))
    except BaseException:
        for writer in writers:
            writer.abort()
        raise
    return VideoStream(writers, range(*job.frame_range), rendered,
                       lambda f: next(read_frames([frame_path(folder, "composite", f)])),
                       folder)


def _render(job: AnimationJob, folder: Path, options: ExportOptions,
            workers: int | RenderWorkers, pool: int | None, renderer: FrameRenderer | None,
            chunks: list[range], todo: list[int], done: set[int], timings: dict,
            finished: Callable[[int, int, int], None], video) -> None:
    """Chunks ``todo`` rendered here, or over ``workers`` and here."""
    own = renderer is None
    renderer = FrameRenderer() if own else renderer
    try:
        if pool is None or len(todo) == 1:
            for i in todo:
                render_chunk(job, chunks[i], set(done), folder, options, renderer, timings,
                             finished, video=video)
        elif isinstance(workers, RenderWorkers):
            workers.run(job, folder, options, done, todo, timings, finished, renderer, video)
        else:
            with RenderWorkers(min(pool, len(todo)) - 1) as helpers:
                helpers.run(job, folder, options, done, todo, timings, finished, renderer,
                            video)
    finally:
        if own:
            renderer.close()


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
