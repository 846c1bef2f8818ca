"""One call from Python to what ``sheetanim render`` does: :func:`render_project`.

``sheetanim.render`` is the render stage package (skinning, cameras, buffers), so the
high-level call lives here, beside the job and the export it strings together::

    from sheetanim.animation import render_project

    report = render_project("hero.sheetanim", "motions/walk.bvh", "out", size=512,
                            fps=24, formats=("png", "mp4", "sprite"))
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

from sheetanim.animation._export import (
    ExportOptions,
    ExportReport,
    export_animation,
    formats_from_text,
    parse_frame_range,
)
from sheetanim.animation._frames import AnimationJob
from sheetanim.animation._setup import job_from_project, registered_poses, view_images
from sheetanim.animation._workers import RenderWorkers
from sheetanim.errors import InputError
from sheetanim.io.frame_writers import check_video_fps
from sheetanim.motion import Motion, apply_skeleton_edits, common_rate, resample, retarget
from sheetanim.project import Project
from sheetanim.render import CameraPath, FrameRenderer, parse_camera_spec
from sheetanim.strokes import SmoothingOptions


def project_motion(project: Project, motion: Motion | str | os.PathLike, *,
                   fps: float | None = None, on_twos: bool = False) -> Motion:
    """The motion a render of ``project`` draws, at its output rate.

    A BVH path is retargeted onto the registered mesh's skeleton; the skeleton corrections
    made in the application apply from their frame on (at the BVH's frames); then the
    motion is resampled to ``fps`` (default the BVH's rate rounded to 24, 25, 30 or 60), at
    half of it ``on_twos``.
    """
    source = _source_motion(project, motion)
    return resample(source, _drawing_rate(source, fps, on_twos))


def retimed_drawings(project: Project, ratio: float) -> Project:
    """``project`` with its redraws on frames moved to a motion resampled by ``ratio``.

    Strokes redrawn over a frame were drawn on the BVH's frames; at ``ratio`` output frames
    per source frame, frame ``f``'s redraw goes to frame ``round(f * ratio)``, the same
    moment. (Details drawn on frames show in every frame and need no move.)
    """
    drawings = project.layers.frame_drawings
    if abs(ratio - 1.0) < 1e-9 or not drawings.redraws:
        return project
    redraws = tuple(replace(r, frame=int(round(r.frame * ratio))) for r in drawings.redraws)
    return project.with_layers(frame_drawings=replace(drawings, redraws=redraws))


def _drawing_rate(source: Motion, fps: float | None, on_twos: bool) -> float:
    if fps is not None:  # before resampling to it (1e300 frames a second: no memory left)
        check_video_fps(fps, "fps")
    rate = fps if fps is not None else common_rate(source.fps)
    return rate / (2 if on_twos else 1)


def _source_motion(project: Project, motion: Motion | str | os.PathLike) -> Motion:
    """The motion on the registered skeleton with the project's corrections, at its rate."""
    registered_poses(project)  # fails early, naming `sheetanim register`
    skeleton = project.registered_mesh.skeleton
    if not isinstance(motion, Motion):
        from sheetanim.io.bvh import read_bvh

        motion = retarget(read_bvh(motion), skeleton).motion
    if len(motion.skeleton) != len(skeleton):
        raise InputError("expected a BVH file or a motion on the registered mesh's skeleton",
                         argument="motion")
    if project.layers.edits:
        motion = apply_skeleton_edits(motion, project.layers.edits)
    return motion


def render_project(project: Project | str | os.PathLike, motion: Motion | str | os.PathLike,
                   out: str | os.PathLike, *, size: int | tuple[int, int] = 512,
                   frames: str | tuple[int, int] | None = None,
                   camera: str | CameraPath = "front", framing: str = "shot",
                   fps: float | None = None, on_twos: bool = False, style: str | None = None,
                   formats: str | Sequence[str] = ("png",), layers: bool = False,
                   smoothing: bool | SmoothingOptions = True,
                   workers: int | RenderWorkers = 1,
                   progress: Callable[[int, int], None] | None = None) -> ExportReport:
    """Render ``motion`` with a registered project into ``out``, as ``sheetanim render``.

    Parameters
    ----------
    project : Project, or str or PathLike
        A registered project, or its ``NAME.sheetanim`` folder.
    motion : Motion, or str or PathLike
        A BVH file (retargeted onto the character), or a motion on the registered skeleton.
    out : str or PathLike
        Export folder; rerunning an interrupted render resumes it.
    size : int or (2,) int
        Frame side, or (width, height), pixels.
    frames : str or (2,) int, optional
        ``'START:END'`` or ``(start, stop)`` of the output-rate frames; default all.
    camera : str or CameraPath
        As ``--camera`` (``front``, ``side``, ``orbit:0:180@15`` ...) or a path.
    framing : str
        ``'shot'`` (one locked framing for every frame) or ``'follow'``.
    fps : float, optional
        Output rate the motion is resampled to; default the BVH's rounded to 24/25/30/60.
    on_twos : bool
        A drawing every other frame, each held two frames in the videos and sheets.
    style : str, optional
        Bundled stroke style; default the project's own strokes or the sheet's lines.
    formats : str or sequence of str
        ``'png,mp4'`` or ``('png', 'mp4')``: png, svg, mp4, gif, sprite, ora, xdts.
    layers : bool
        Also write the lines, colour and details PNG sequences.
    smoothing : bool or SmoothingOptions
        Temporal smoothing of the strokes (True: the defaults).
    workers : int or RenderWorkers
        Processes rendering in parallel (frames identical to one).
    progress : callable, optional
        ``progress(done, total)`` after each frame.

    Returns
    -------
    ExportReport
        With ``stages['setup']``: seconds from the call to the first frame's render.
    """
    started = time.perf_counter()
    if not isinstance(project, Project):
        from sheetanim.io.project_file import load_project

        project = load_project(project)
    with FrameRenderer() as renderer:
        job, options = project_job(project, motion, renderer=renderer, size=size,
                                   frames=frames, camera=camera, framing=framing, fps=fps,
                                   on_twos=on_twos, style=style, formats=formats,
                                   layers=layers, smoothing=smoothing)
        setup = time.perf_counter() - started
        report = export_animation(job, out, options, workers=workers, progress=progress,
                                  renderer=renderer)
    return replace(report, stages={"setup": round(setup, 4), **report.stages})


def project_job(project: Project, motion: Motion | str | os.PathLike, *,
                renderer: FrameRenderer, size: int | tuple[int, int] = 512,
                frames: str | tuple[int, int] | None = None,
                camera: str | CameraPath = "front", framing: str = "shot",
                fps: float | None = None, on_twos: bool = False, style: str | None = None,
                formats: str | Sequence[str] = ("png",), layers: bool = False,
                smoothing: bool | SmoothingOptions = True
                ) -> tuple[AnimationJob, ExportOptions]:
    """The job and export options :func:`render_project` renders, without rendering.

    Parameters are :func:`render_project`'s (``project`` loaded already); ``renderer``
    makes the job's set-up (colour projection). :func:`sheetanim.animation.render_batch`
    builds each shot with it, so a shot's frames are those of ``render_project``.

    Returns
    -------
    job : AnimationJob
    options : ExportOptions
    """
    source = _source_motion(project, motion)
    motion = resample(source, _drawing_rate(source, fps, on_twos))
    project = retimed_drawings(project, motion.fps / source.fps)
    width, height = (size, size) if isinstance(size, int) else size
    for value in (width, height):
        if int(value) != value or not 16 <= value <= 8192:
            raise InputError(f"expected 16..8192 pixels, got {value}", argument="--size")
    span = frames if isinstance(frames, tuple) else parse_frame_range(frames, motion.frames)
    path = parse_camera_spec(camera) if isinstance(camera, str) else camera
    if smoothing is True:
        smoothing = SmoothingOptions()
    hold = 2 if on_twos else 1
    options = ExportOptions(formats_from_text(formats), layers, motion.fps * hold, hold)
    # Each view's colours from its own image (two images of any sizes, or one sheet).
    job = job_from_project(project, motion, size=(int(width), int(height)), frames=span,
                           camera=path, style=style, smoothing=smoothing or None,
                           sheet_image=view_images(project) or None,
                           renderer=renderer, framing=framing)
    return job, options
