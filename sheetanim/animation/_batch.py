"""A batch of shots rendered on Dask distributed: :func:`render_batch`.

Each shot (:class:`~sheetanim.io.shots_file.Shot`) is one ``sheetanim render``; its frames
are cut into the job's chunks (:meth:`AnimationJob.chunks`, the unit of parallel work and of
resuming of :func:`~sheetanim.animation.export_animation`), and every chunk is a Dask task.
So a batch spreads over the cores of one machine (a ``LocalCluster``, the default) or over
the machines of a cluster (``scheduler='tcp://host:8786'``), and its files are those a single
machine's render writes, byte for byte:

* **Tasks.** Per shot: ``prepare`` (build the job, say its fingerprint and chunks), one task
  per chunk still to render, then ``assemble`` (:func:`export_animation` finding every frame
  complete: it writes only the videos, sprite sheet and exchange files, from the PNGs in
  order). A worker builds a shot's job once and keeps it for the shot's further tasks
  (:data:`CACHED_JOBS` per worker process), with one renderer per worker thread.
* **Same files.** Chunks restart the smoothing, so whichever worker renders a chunk draws it
  as one process would; a worker whose job's fingerprint differs from the one prepared (another
  sheetanim or renderer) refuses the chunk rather than mix frames. A video asked without PNGs
  (``mp4`` alone), which one machine streams from its frames, is encoded from PNGs the chunks
  write, removed once it is (the folder then holds what one machine's export leaves).
* **Resume.** The client keeps each shot's ``manifest.json`` (:mod:`sheetanim.io.frame_writers`)
  as chunks finish and holds the shot's folder lock while they render; Ctrl-C cancels the
  tasks and leaves the finished frames, which a rerun (or ``sheetanim render``) skips.
* **Shared files.** Workers read the projects and motions and write the frames at the shots'
  paths: on a cluster those paths must name the same files on every machine.
"""

from __future__ import annotations

import logging
import os
import threading
import time
import uuid
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager, suppress
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from sheetanim.animation._export import ExportOptions, export_animation, job_fingerprint
from sheetanim.animation._frames import AnimationJob
from sheetanim.animation._render_project import project_job
from sheetanim.animation._setup import registered_poses
from sheetanim.animation._workers import one_thread_per_library, render_chunk
from sheetanim.errors import InputError, SheetanimError
from sheetanim.io.folder_lock import folder_lock
from sheetanim.io.frame_writers import (
    frame_path,
    read_manifest,
    remove_stale_temporaries,
    write_manifest,
)
from sheetanim.io.shots_file import Shot, check_unique_shots
from sheetanim.render import FrameRenderer, parse_camera_spec
from sheetanim.strokes import STYLE_NAMES

CACHED_JOBS = 4
"""Shots' jobs a worker process keeps (each holds a mesh, textures and stroke tables)."""

_jobs: OrderedDict[tuple[str, int], _BuiltShot] = OrderedDict()
_jobs_lock = threading.Lock()
_thread = threading.local()


@dataclass(frozen=True)
class ShotReport:
    """What a batch did for one shot.

    Parameters
    ----------
    name : str
    out : Path
    frames : int
        Frames of the shot's range (complete now).
    rendered : int
        Frames rendered by this batch (0 when all were complete already).
    seconds : float
        From the batch's start to the shot's last file.
    outputs : tuple of str
        Whole-animation files (``animation.mp4``...), relative to ``out``.
    stages : dict of str to float
        Seconds per stage summed over the workers, as :class:`ExportReport`'s; ``setup``:
        building the shot's job, on every worker that built it.
    """

    name: str
    out: Path
    frames: int
    rendered: int
    seconds: float
    outputs: tuple[str, ...] = ()
    stages: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class BatchReport:
    """What :func:`render_batch` did: one :class:`ShotReport` per shot, in the batch's order.

    Parameters
    ----------
    shots : tuple of ShotReport
    seconds : float
        Wall time of the whole batch, the cluster's start included.
    workers : int
        Worker processes the cluster had when the batch started.
    """

    shots: tuple[ShotReport, ...]
    seconds: float
    workers: int


def render_batch(shots: Sequence[Shot], *, scheduler: Any = None, workers: int | None = None,
                 progress: Callable[[Shot, int, int], None] | None = None) -> BatchReport:
    """Render every shot on a Dask cluster; files identical to ``sheetanim render``'s.

    Parameters
    ----------
    shots : sequence of Shot
        :func:`sheetanim.io.shots_file.read_shots_file`'s, or made in Python.
    scheduler : str or distributed.Client, optional
        A running scheduler's address (``'tcp://host:8786'``) or a connected client; default a
        ``LocalCluster`` started for the batch (and closed after it).
    workers : int, optional
        The local cluster's worker processes (one thread each); default the CPU count.
    progress : callable, optional
        ``progress(shot, done, total)`` whenever frames of ``shot`` complete.

    Returns
    -------
    BatchReport

    Raises
    ------
    InputError
        A shot's options (naming the shot), ``workers`` with ``scheduler``, or a scheduler
        that cannot be reached.
    KeyboardInterrupt
        Cancelled: the tasks are cancelled and the finished frames kept for a rerun.
    """
    started = time.perf_counter()
    shots = tuple(shots)
    check_shots(shots)
    with _connect(scheduler, workers) as client:
        count = len(client.scheduler_info(n_workers=-1)["workers"])
        reports = _Batch(client, shots, progress).run(started)
    return BatchReport(reports, time.perf_counter() - started, count)


def check_shots(shots: Sequence[Shot]) -> None:
    """Refuse, before any cluster starts, what the shots' files alone show wrong.

    Names and folders unique, the cameras and styles known. (The frame range needs the
    motion, and a project's registration its files: the shot's ``prepare`` task checks those,
    naming the shot.)

    Raises
    ------
    InputError
        Naming the shot, its key and its file.
    """
    if not shots:
        raise InputError("expected at least one shot", argument="shots")
    check_unique_shots(shots)
    for shot in shots:
        try:
            parse_camera_spec(shot.camera)
        except InputError as exc:
            raise shot.error("camera", exc.message) from None
        if shot.style not in (None, "drawn", *STYLE_NAMES):
            raise shot.error("style", f"expected one of {', '.join(STYLE_NAMES)} or drawn, got "
                             f"{shot.style!r}")
        ExportOptions(shot.formats)  # the formats, for shots not read from a file


@contextmanager
def _connect(scheduler: Any, workers: int | None) -> Iterator[Any]:
    """A client of ``scheduler``, or of a local cluster of ``workers`` processes."""
    from distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        yield scheduler
        return
    if scheduler is not None:
        if workers is not None:
            raise InputError("expected --workers only without --scheduler (a cluster's "
                             "workers are started with `dask worker`)", argument="--workers")
        try:
            client = Client(str(scheduler), timeout="20s")
        except (OSError, ValueError, TimeoutError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler}: {exc}",
                             argument="--scheduler") from None
        with client:
            yield client
        return
    count = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InputError(f"expected at least one worker, got {workers!r}", argument="--workers")
    # Spawned processes of one thread each (a GL context must not be forked, and sheetanim's
    # kernels run fastest one per core); OpenGL on EGL and Mesa on one thread, set before
    # either loads in the worker.
    env = {"PYOPENGL_PLATFORM": os.environ.get("PYOPENGL_PLATFORM", "egl"),
           "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS", "1")}
    with LocalCluster(n_workers=count, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR, env=env) as cluster, \
            Client(cluster) as client:
        yield client


@dataclass
class _ShotState:
    """The client's record of one shot while the batch runs."""

    shot: Shot
    fingerprint: str = ""
    worker: str = ""  # the address of a worker that has built the shot's job
    frame_range: tuple[int, int] = (0, 0)
    done: set[int] = field(default_factory=set)
    chunks_left: int = 0
    rendered: int = 0
    timings: dict[str, float] = field(default_factory=dict)
    lock: ExitStack = field(default_factory=ExitStack)
    report: ShotReport | None = None

    @property
    def total(self) -> int:
        return self.frame_range[1] - self.frame_range[0]


class _Batch:
    """The client's side of one :func:`render_batch`: tasks submitted as results come."""

    def __init__(self, client, shots: tuple[Shot, ...],
                 progress: Callable[[Shot, int, int], None] | None) -> None:
        from distributed import as_completed

        self.client = client
        self.batch = uuid.uuid4().hex[:12]  # names this batch's jobs in the workers' caches
        self.states = [_ShotState(shot) for shot in shots]
        self.progress = progress
        self.pending = as_completed()
        self.futures: dict[Any, tuple[str, _ShotState]] = {}

    def _submit(self, kind: str, state: _ShotState, function, *args, part: str = "") -> None:
        key = f"sheetanim-{kind}-{state.shot.index}{part}-{self.batch}"
        # Preferably where the shot's job is built already (another worker builds its own
        # when this one is busy).
        where = {"workers": [state.worker], "allow_other_workers": True} if state.worker \
            else {}
        future = self.client.submit(function, self.batch, state.shot, *args, key=key,
                                    pure=False, priority=-state.shot.index, **where)
        self.futures[future] = (kind, state)
        self.pending.add(future)

    def run(self, started: float) -> tuple[ShotReport, ...]:
        """Every shot's tasks until all are done; the reports in the shots' order."""
        for state in self.states:
            self._submit("prepare", state, prepare_shot)
        try:
            for future in self.pending:
                kind, state = self.futures.pop(future)
                result = future.result()  # a task's error raises here, as it was raised
                if kind == "prepare":
                    self._prepared(state, result)
                elif kind == "chunk":
                    self._chunk_done(state, result)
                else:
                    state.report = _shot_report(state, result, time.perf_counter() - started)
        except BaseException:  # Ctrl-C or a failed task: nothing more renders
            self.client.cancel(list(self.futures), force=True)
            raise
        finally:
            for state in self.states:
                state.lock.close()
        return tuple(state.report for state in self.states)

    def _prepared(self, state: _ShotState, info: dict) -> None:
        """Hold the shot's folder, read what is complete, and submit its chunks."""
        shot = state.shot
        state.fingerprint, state.frame_range = info["fingerprint"], tuple(info["frame_range"])
        state.worker = info["worker"]
        state.timings["setup"] = state.timings.get("setup", 0.0) + info["setup"]
        marker = info["marker"]  # the file written last for each frame
        if shot.out.exists() and not shot.out.is_dir():
            raise shot.error("out", f"expected a folder, {shot.out} is a file")
        shot.out.mkdir(parents=True, exist_ok=True)
        state.lock.enter_context(folder_lock(shot.out))
        remove_stale_temporaries(shot.out)
        manifest = read_manifest(shot.out)
        if manifest is not None and manifest["fingerprint"] == info["finished"]:
            state.done = set(range(*state.frame_range))  # a video alone, encoded before
            self._report_progress(state)
            self._assemble(state)
            return
        if manifest is not None and manifest["fingerprint"] == state.fingerprint:
            state.done = {f for f in manifest["done"] if f in range(*state.frame_range)
                          and frame_path(shot.out, marker, f).is_file()}
        write_manifest(shot.out, state.fingerprint, state.frame_range, state.done)
        self._report_progress(state)
        todo = [(a, b) for a, b in info["chunks"] if not set(range(a, b)) <= state.done]
        state.chunks_left = len(todo)
        for a, b in todo:
            self._submit("chunk", state, render_shot_chunk, state.fingerprint, a, b,
                         sorted(state.done.intersection(range(a, b))), part=f"-{a}")
        if not todo:
            self._assemble(state)

    def _chunk_done(self, state: _ShotState, result: dict) -> None:
        state.worker = result["worker"]
        state.done.update(result["frames"])
        state.rendered += len(result["frames"])
        for key, value in result["timings"].items():
            state.timings[key] = state.timings.get(key, 0.0) + value
        write_manifest(state.shot.out, state.fingerprint, state.frame_range, state.done)
        self._report_progress(state)
        state.chunks_left -= 1
        if state.chunks_left == 0:
            self._assemble(state)

    def _assemble(self, state: _ShotState) -> None:
        state.lock.close()  # the assembling worker takes the folder's lock
        self._submit("assemble", state, assemble_shot, state.fingerprint)

    def _report_progress(self, state: _ShotState) -> None:
        if self.progress is not None:
            self.progress(state.shot, len(state.done), state.total)


def _shot_report(state: _ShotState, result: dict, seconds: float) -> ShotReport:
    """The shot's report once its ``assemble`` task returned ``result``."""
    export = result["export"]
    state.timings["setup"] = state.timings.get("setup", 0.0) + result["setup"]
    stages = {k: round(v, 4) for k, v in state.timings.items()}
    stages.update(export.stages)
    return ShotReport(state.shot.name, state.shot.out, export.frames,
                      state.rendered + export.rendered, round(seconds, 4), export.outputs,
                      stages)


# ---- The workers' side: tasks, and the jobs and renderers they keep ----------------------


@dataclass(frozen=True)
class _BuiltShot:
    """A shot's job, its export options and those its chunks render with.

    A video with no PNG sequence asked (``mp4`` alone) is streamed from the frames as they
    render on one machine; spread over workers, its frames go through PNGs (``frames``
    options: the shot's with ``png``), removed once the video is encoded from them.
    ``fingerprint`` is the job's with ``frames``, ``own`` with ``options``.
    """

    job: AnimationJob
    options: ExportOptions
    frames: ExportOptions
    fingerprint: str
    own: str

    @property
    def transient_png(self) -> bool:
        return self.frames is not self.options


def prepare_shot(batch: str, shot: Shot) -> dict:
    """Task: build ``shot``'s job on this worker; its fingerprint, range and chunks."""
    from distributed import get_worker

    built, setup = _built(batch, shot)
    return {"fingerprint": built.fingerprint, "frame_range": built.job.frame_range,
            "chunks": [(c.start, c.stop) for c in built.job.chunks()],
            "marker": built.frames.frame_marker,
            "finished": built.own if built.transient_png else None,
            "worker": get_worker().address, "setup": setup}


def render_shot_chunk(batch: str, shot: Shot, fingerprint: str, start: int, stop: int,
                      done: list[int]) -> dict:
    """Task: render frames ``start:stop`` of ``shot`` from the chunk's start.

    Writes the frames not in ``done``; returns them (``frames``), the stage ``timings``
    (``setup``: the job built here for this task) and this ``worker``'s address.
    """
    from distributed import get_worker

    built, setup = _checked(batch, shot, fingerprint)
    frames: list[int] = []
    timings: dict[str, float] = {"setup": setup}
    with _naming(shot), one_thread_per_library():
        render_chunk(built.job, range(start, stop), set(done), shot.out, built.frames,
                     _renderer(), timings, lambda frame, reused, drawn: frames.append(frame),
                     False)
    return {"frames": frames, "timings": timings, "worker": get_worker().address}


def assemble_shot(batch: str, shot: Shot, fingerprint: str) -> dict:
    """Task: the shot's export with every frame complete (videos and sheets written).

    Returns its ExportReport (``export``) and the ``setup`` seconds of building the job here.
    """
    built, setup = _checked(batch, shot, fingerprint)
    manifest = read_manifest(shot.out)
    with _naming(shot):
        if built.transient_png and manifest and manifest["fingerprint"] == built.own:
            # Finished by an earlier batch (its PNGs gone): the shot's own export resumes.
            export = export_animation(built.job, shot.out, built.options, renderer=_renderer())
        else:
            export = export_animation(built.job, shot.out, built.frames, renderer=_renderer())
            if built.transient_png:
                _drop_transient_png(built, shot.out, export.outputs)
    return {"export": export, "setup": setup}


def _drop_transient_png(built: _BuiltShot, folder: Path, outputs: Sequence[str]) -> None:
    """The PNGs a video was encoded from removed, the manifest the shot's own export's."""
    with folder_lock(folder):
        frames = range(*built.job.frame_range)
        for f in frames:
            frame_path(folder, "composite", f).unlink(missing_ok=True)
        with suppress(OSError):  # kept when something else is in it
            frame_path(folder, "composite", frames.start).parent.rmdir()
        write_manifest(folder, built.own, built.job.frame_range, frames, outputs)


def _checked(batch: str, shot: Shot, fingerprint: str) -> tuple[_BuiltShot, float]:
    """``shot``'s job here (as :func:`_built`), refused when not the job the batch prepared."""
    built, setup = _built(batch, shot)
    if built.fingerprint != fingerprint:
        raise SheetanimError(
            f"shot {shot.index} ({shot.name!r}): this worker builds another job than the one "
            "prepared (the frames would differ); give every worker the same sheetanim, "
            "libraries and renderer")
    return built, setup


def _built(batch: str, shot: Shot) -> tuple[_BuiltShot, float]:
    """``shot``'s job, built on the first of this process's tasks of it.

    With the seconds spent building it now (0 when kept from an earlier task).
    """
    key = (batch, shot.index)
    seconds = 0.0
    with _jobs_lock:
        if key not in _jobs:
            started = time.perf_counter()
            with _naming(shot):
                _jobs[key] = _build(shot)
            seconds = time.perf_counter() - started
            while len(_jobs) > CACHED_JOBS:
                _jobs.popitem(last=False)
        _jobs.move_to_end(key)
        return _jobs[key], seconds


def _build(shot: Shot) -> _BuiltShot:
    """What ``sheetanim render`` would render for ``shot``."""
    from sheetanim.io.project_file import load_project
    from sheetanim.motion import default_motion

    project = load_project(shot.project)
    registered_poses(project)  # fails early, naming `sheetanim register`
    motion = shot.motion
    if isinstance(motion, str):  # a built-in motion, on the registered skeleton
        motion = default_motion(motion, project.registered_mesh.skeleton)
    job, options = project_job(project, motion, renderer=_renderer(), size=shot.size,
                               frames=shot.frames, camera=shot.camera, framing=shot.framing,
                               fps=shot.fps, on_twos=shot.on_twos, style=shot.style,
                               formats=shot.formats, layers=shot.layers)
    frames = options
    if options.videos and not options.writes_png:
        frames = replace(options, formats=(*options.formats, "png"))
    return _BuiltShot(job, options, frames, job_fingerprint(job, frames),
                      job_fingerprint(job, options))


def _renderer() -> FrameRenderer:
    """The calling thread's renderer (a GL context belongs to the thread that uses it)."""
    renderer = getattr(_thread, "renderer", None)
    if renderer is None:
        # Before OpenGL and Mesa load (a `dask worker` started without them set).
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        os.environ.setdefault("LP_NUM_THREADS", "1")
        renderer = _thread.renderer = FrameRenderer()
    return renderer


@contextmanager
def _naming(shot: Shot) -> Iterator[None]:
    """Errors of a shot's task name the shot and its file."""
    try:
        yield
    except InputError as exc:
        raise InputError(str(exc), argument=f"shot {shot.index} ({shot.name!r})",
                         path=shot.source) from None
    except SheetanimError as exc:
        raise SheetanimError(f"shot {shot.index} ({shot.name!r}): {exc}") from None
