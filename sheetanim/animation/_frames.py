"""Animation frames end to end: geometry, strokes, colour and details per frame, as layers.

One :class:`AnimationJob` holds everything a frame needs (the registered mesh, the motion, the
camera path, the stroke style at the frames' pixel scale, vertex colours, bound details) and
is plain picklable data, so worker processes rebuild nothing but their own GL renderer.
:func:`iter_animation_frames` streams a contiguous run of frames as :class:`FrameLayers`: only
the current frame and the smoothing's per-bone reference strokes are held, so memory stays
flat over any number of frames. Export (writers, parallel workers, resume) is
:mod:`sheetanim.animation._export`.

Stages are plain functions of the frame's geometry, each optional:

* lines: the style's strokes synthesized per bone (:mod:`sheetanim.strokes._synthesis`) with
  temporal smoothing (:mod:`sheetanim.strokes._temporal_smoothing`), or without a style the bone
  curves
  themselves as plain strokes;
* colour: the posed figure filled from the drawing itself, projected onto the mesh as its
  texture at set-up (:func:`sheetanim.appearance.project_texture`) and sampled per pixel in
  the render pass (or from per-vertex colours), the pass's colour buffer;
* details: bound detail strokes placed and depth-tested
  (:func:`sheetanim.appearance.place_details`).

Determinism: smoothing state restarts at every multiple of ``chunk_frames`` from the range's
first frame (a chunk is the unit of parallel work and of resuming), so any split of the range
over workers renders the very same frames as one worker.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from sheetanim._timing import timed
from sheetanim.animation._redraws import redrawn_strokes
from sheetanim.appearance import BoundDetails, FrameDrawings, VertexColours, place_details
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.motion import Motion
from sheetanim.render import (  # noqa: F401  (FrameCancelled re-exported)
    BoneCurve,
    CameraPath,
    FrameCancelled,
    FrameGeometry,
    FrameRenderer,
    RegionOutlines,
    RegionPalette,
    SurfaceTexture,
    camera_for_frame,
    composite_layers,
    iter_frame_geometry,
    region_outlines,
    stop_if_cancelled,
)
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.strokes import (
    FramePose,
    SmoothingOptions,
    Stroke,
    StrokeStyle,
    render_strokes,
    sampled_boundaries,
    smooth_frame,
    synthesize_curves,
)

LAYERS = ("lines", "colour", "details")
MIN_CHUNK_FRAMES = 24
"""Shortest chunk an automatic split makes (see :func:`automatic_chunk_frames`)."""


def automatic_chunk_frames(frame_count: int) -> int:
    """Chunk length for a range of ``frame_count`` frames.

    An eighth of it, at least :data:`MIN_CHUNK_FRAMES`.

    Smoothing restarts at every chunk, and a restart pops like an unsmoothed frame (measured
    on the default walk at 512 px: flicker 0.015 at seams against 0.003 elsewhere), so chunks
    are long; eight of them still keep two workers busy to the end (a worker starts seconds
    after the first, and the last chunk decides when the export ends). The length depends on
    the range only, never on the worker count, so any number of workers renders the same
    frames.
    """
    return max(MIN_CHUNK_FRAMES, -(-int(frame_count) // 8))
CURVE_LINE_COLOUR = (0.1, 0.1, 0.12, 1.0)


def scaled_style(style: StrokeStyle, factor: float) -> StrokeStyle:
    """A captured style moved to another pixel scale.

    (:meth:`StrokeStyle.scaled`: capture is scale-covariant; the contour, spacing, stroke samples,
    widths and the style's b_p scale, indices into the contour stay).
    """
    return style.scaled(factor)


@dataclass(frozen=True, eq=False)
class AnimationJob:
    """What to render: every input of every frame, as picklable data.

    Parameters
    ----------
    mesh : RiggedMesh
        Registered mesh in its rest pose.
    motion : Motion
        On the mesh's skeleton.
    camera : CameraPath
        With its pixel scale fixed (``metres_per_pixel`` set), so frames agree on it.
    size : (2,) int
        (width, height) of the frames, pixels.
    frame_range : (2,) int
        ``[start, stop)`` of the motion's frames this job renders (orbit timing and chunk
        boundaries count from ``start``).
    style : StrokeStyle, optional
        Captured strokes at the frames' pixel scale (:func:`scaled_style`); None draws the
        bone curves as plain lines.
    smoothing : SmoothingOptions, optional
        None turns temporal smoothing off.
    colours : VertexColours, optional
        Per-vertex colours for the colour layer.
    texture : SurfaceTexture, optional
        The colour layer sampled per pixel from the sheet's views instead (no colours
        beside it). Neither: no colour layer.
    details : BoundDetails, optional
        None: no details layer.
    redraws : FrameDrawings, optional
        Strokes redrawn over single frames (:mod:`sheetanim.animation._redraws`): they replace the
        lines of the bones they were drawn for, in their frame only.
    line_width : float
        Width of plain curve lines (no style), pixels.
    chunk_frames : int, optional
        Smoothing restarts every this many frames (the unit of parallel work and resume);
        default :func:`automatic_chunk_frames` of the range.
    synthesis_options : dict
        Passed to :func:`sheetanim.strokes.synthesize_curve`.
    """

    mesh: RiggedMesh
    motion: Motion
    camera: CameraPath
    size: tuple[int, int]
    frame_range: tuple[int, int]
    style: StrokeStyle | None = None
    smoothing: SmoothingOptions | None = field(default_factory=SmoothingOptions)
    colours: VertexColours | None = None
    texture: SurfaceTexture | None = None
    details: BoundDetails | None = None
    redraws: FrameDrawings | None = None
    line_width: float = 2.0
    chunk_frames: int | None = None
    synthesis_options: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.mesh.skeleton) != len(self.motion.skeleton):
            raise InputError("the mesh and the motion must share one skeleton",
                             argument="motion")
        try:
            width, height = (int(v) for v in self.size)
            start, stop = (int(v) for v in self.frame_range)
        except (TypeError, ValueError) as exc:
            raise InputError("expected (width, height) and (start, stop) integers",
                             argument="size/frame_range") from exc
        if not (1 <= width <= 16384 and 1 <= height <= 16384):
            raise InputError(f"expected 1..16384 px a side, got {width}x{height}",
                             argument="size")
        if not 0 <= start < stop <= self.motion.frames:
            raise InputError(f"expected frames within 0:{self.motion.frames} (start < end), "
                             f"got {start}:{stop}", argument="frames")
        if self.camera.metres_per_pixel is None:
            raise InputError("expected a camera path with a fixed pixel scale "
                             "(CameraPath.fitted)", argument="camera")
        if self.chunk_frames is None:
            object.__setattr__(self, "chunk_frames", automatic_chunk_frames(stop - start))
        if int(self.chunk_frames) < 1:
            raise InputError(f"expected chunks of at least one frame, got {self.chunk_frames}",
                             argument="chunk_frames")
        if self.colours is not None and len(self.colours.colours) != len(self.mesh.vertices):
            raise InputError("expected one colour per mesh vertex", argument="colours")
        if self.texture is not None and (self.colours is not None
                                         or self.texture.vertex_count != len(self.mesh.vertices)):
            raise InputError("expected texture coordinates for every mesh vertex and no vertex "
                             "colours beside them", argument="texture")
        object.__setattr__(self, "size", (width, height))
        object.__setattr__(self, "frame_range", (start, stop))

    @cached_property
    def palette(self) -> RegionPalette | None:
        """The drawing's fill colours, for the colour regions of vector frames.

        From the texture's images, or the vertex colours; None without a colour layer.
        Made on first use, once a job (each worker process makes its own).
        """
        if self.texture is not None:
            return RegionPalette.from_images(self.texture.images)
        if self.colours is not None:
            rgb = np.clip(np.rint(self.colours.colours[:, :3] * 255), 0, 255)
            return RegionPalette.from_images([rgb.astype(np.uint8)[None]])
        return None

    @property
    def has_colour(self) -> bool:
        """The job makes a colour layer (from vertex colours or the texture)."""
        return self.colours is not None or self.texture is not None

    @property
    def frame_count(self) -> int:
        return self.frame_range[1] - self.frame_range[0]

    def chunks(self) -> list[range]:
        """The range cut at every ``chunk_frames`` from its start."""
        start, stop = self.frame_range
        step = int(self.chunk_frames)
        return [range(a, min(a + step, stop)) for a in range(start, stop, step)]

    def camera_at(self, frame: int, vertices: np.ndarray) -> Camera:
        """The camera of motion frame ``frame`` given its posed vertices."""
        return camera_for_frame(self.camera, frame - self.frame_range[0], self.frame_count,
                                vertices, self.size[0], self.size[1])


@dataclass(frozen=True, eq=False)
class FrameLayers:
    """One rendered frame, layer by layer.

    Parameters
    ----------
    frame : int
        Motion frame.
    lines : (H, W, 4) uint8
        Straight RGBA; alpha 0 where nothing is drawn (also for the other layers).
    colour : (H, W, 4) uint8 or None
    details : (H, W, 4) uint8 or None
    strokes : tuple of Stroke
        The line strokes, frame pixels.
    detail_strokes : tuple of Stroke
    reused_bones : int
        Bones drawn with strokes reused by the temporal smoothing.
    drawn_bones : int
        Bones with curves in the frame.
    geometry : FrameGeometry
        Kept for measurements (flicker); not needed to write the frame.
    palette : RegionPalette, optional
        The job's fill colours (:attr:`AnimationJob.palette`), for :attr:`colour_regions`.
    """

    frame: int
    lines: np.ndarray
    colour: np.ndarray | None
    details: np.ndarray | None
    strokes: tuple[Stroke, ...]
    detail_strokes: tuple[Stroke, ...]
    reused_bones: int
    drawn_bones: int
    geometry: FrameGeometry = field(repr=False)
    palette: RegionPalette | None = field(default=None, repr=False)

    @cached_property
    def composite(self) -> np.ndarray:
        """(H, W, 4) uint8: colour, then details, then lines, alpha-composited."""
        return composite_layers([self.colour, self.details, self.lines])

    def layers(self) -> dict[str, np.ndarray | None]:
        return {"lines": self.lines, "colour": self.colour, "details": self.details}

    @cached_property
    def colour_regions(self) -> RegionOutlines | None:
        """The colour layer's regions as curves sharing their borders, for vector output.

        (:func:`sheetanim.render.region_outlines` by the job's palette); None without a
        colour layer or where it covers nothing.
        """
        if self.colour is None:
            return None
        palette = self.palette or RegionPalette.from_images([self.colour[..., :3]])
        return region_outlines(self.colour, palette)


def curve_strokes(curves: Sequence[BoneCurve], width: float = 2.0,
                  colour=CURVE_LINE_COLOUR) -> tuple[Stroke, ...]:
    """Bone curves as plain strokes (closed curves repeat their first point)."""
    out = []
    for curve in curves:
        points = np.vstack([curve.points, curve.points[:1]]) if curve.closed else curve.points
        if len(points) >= 2:
            out.append(Stroke.from_points(points, width, colour))
    return tuple(out)


def _bone_synthesis(style: StrokeStyle, options: Mapping,
                    cancelled: Callable[[], bool] | None = None):
    def synthesize(curves: Sequence[BoneCurve]) -> tuple[Stroke, ...]:
        stop_if_cancelled(cancelled)
        boundaries = sampled_boundaries(curves, style)
        if not boundaries:
            return ()
        return synthesize_curves(boundaries, style, workers=1, **options)

    return synthesize


def iter_animation_frames(job: AnimationJob, frames: range, *,
                          renderer: FrameRenderer | None = None,
                          timings: dict[str, float] | None = None,
                          cancelled: Callable[[], bool] | None = None,
                          pipelined: bool | None = None) -> Iterator[FrameLayers]:
    """Render a contiguous run of frames, in order.

    Parameters
    ----------
    job : AnimationJob
    frames : range
        Consecutive motion frames (step 1) inside ``job.frame_range``. Smoothing starts
        afresh at its first frame and at every chunk boundary of the job.
    renderer : FrameRenderer, optional
        Reused when given; else one is made and closed.
    timings : dict, optional
        Seconds per stage are added to it: ``geometry`` (skin, render, curves), ``strokes``,
        ``colour``, ``details``, ``raster``.
    cancelled : callable, optional
        Asked before each bone's synthesis and each stage: True stops the frame at once with
        :class:`FrameCancelled` (an interactive preview drops a frame nobody waits for).
    pipelined : bool, optional
        Trace each frame's bone curves on a second thread while the next frame renders;
        by default when there is more than one frame. Processes that already fill the cores
        (parallel export) pass False: the second thread then only contends for them.

    Yields
    ------
    FrameLayers
    """
    if not isinstance(frames, range) or frames.step != 1:
        raise InputError("expected a range of consecutive frames", argument="frames")
    if len(frames) and (frames.start < job.frame_range[0] or frames.stop > job.frame_range[1]):
        raise InputError(f"expected frames within {job.frame_range[0]}:{job.frame_range[1]}",
                         argument="frames")
    timings, synthesize = _stages(job, timings, cancelled)
    own = renderer is None
    renderer = FrameRenderer() if own else renderer

    state = None
    stream = None
    try:
        # The colour fill comes from the same render pass as depth and bone ids.
        fill = None if job.colours is None else job.colours.colours.astype(np.float32)
        stream = iter_frame_geometry(job.mesh, job.motion, job.camera_at, frames=frames,
                                     renderer=renderer, vertex_colours=fill,
                                     texture=job.texture,
                                     pipelined=len(frames) > 1 if pipelined is None
                                     else bool(pipelined), cancelled=cancelled)
        while True:
            with timed(timings, "geometry"):
                geometry = next(stream, None)
            if geometry is None:
                break
            if (geometry.frame - job.frame_range[0]) % job.chunk_frames == 0:
                state = None
            layers, state = _frame_layers(job, geometry, state, synthesize, timings, cancelled)
            yield layers
    finally:
        if stream is not None:
            stream.close()
        if own:
            renderer.close()


def layers_from_geometry(job: AnimationJob, geometry: FrameGeometry, *,
                         cancelled: Callable[[], bool] | None = None,
                         timings: dict[str, float] | None = None) -> FrameLayers:
    """One frame's layers from geometry already made for it.

    (the same frame, camera and vertex colours: e.g. by the job without its style, for a quick draft
    first), as :func:`iter_animation_frames` would give it for a run of that one frame.

    Parameters
    ----------
    job : AnimationJob
    geometry : FrameGeometry
        Of a frame inside ``job.frame_range``.
    cancelled, timings
        As in :func:`iter_animation_frames` (``geometry`` stays 0).
    """
    if not isinstance(geometry, FrameGeometry):
        raise InputError(f"expected a FrameGeometry, got {type(geometry).__name__}",
                         argument="geometry")
    if not job.frame_range[0] <= geometry.frame < job.frame_range[1]:
        raise InputError(f"expected a frame within {job.frame_range[0]}:{job.frame_range[1]}, "
                         f"got {geometry.frame}", argument="geometry")
    timings, synthesize = _stages(job, timings, cancelled)
    return _frame_layers(job, geometry, None, synthesize, timings, cancelled)[0]


def _stages(job: AnimationJob, timings: dict[str, float] | None, cancelled):
    """The timings dict with every stage's key, and the job's per-bone synthesis.

    (None without a style).
    """
    timings = {} if timings is None else timings
    for key in ("geometry", "strokes", "colour", "details", "raster"):
        timings.setdefault(key, 0.0)
    synthesize = (_bone_synthesis(job.style, job.synthesis_options, cancelled) if job.style
                  else None)
    return timings, synthesize


def _frame_layers(job: AnimationJob, geometry: FrameGeometry, state, synthesize,
                  timings: dict[str, float], cancelled) -> tuple[FrameLayers, object]:
    """A frame's layers from its geometry and the smoothing state so far; the new state."""
    stop_if_cancelled(cancelled)
    f = geometry.frame
    with timed(timings, "strokes"):
        strokes, state, reused = _frame_strokes(job, geometry, state, synthesize)
    with timed(timings, "colour"):
        stop_if_cancelled(cancelled)
        # The fill is the bone pass's colour buffer: smoothed on the mesh at set-up.
        colour = geometry.buffers.colour if job.has_colour else None
    with timed(timings, "details"):
        detail_strokes: tuple[Stroke, ...] = ()
        if job.details is not None:
            detail_strokes = place_details(job.details, geometry, job.mesh)
    with timed(timings, "raster"):
        lines = render_strokes(strokes, job.size)
        details = (render_strokes(detail_strokes, job.size) if job.details is not None
                   else None)
        layers = FrameLayers(f, lines, colour, details, strokes, detail_strokes, reused,
                             len(geometry.curves.by_bone()), geometry,
                             job.palette if job.has_colour else None)
        _ = layers.composite
    return layers, state


def _frame_strokes(job: AnimationJob, geometry: FrameGeometry, state, synthesize):
    """A frame's line strokes, the new smoothing state and how many bones reused theirs."""
    f = geometry.frame
    reused = 0
    if synthesize is None:
        strokes = curve_strokes(geometry.curves, job.line_width)
    else:
        pose = FramePose.from_frame(f, job.motion.rotations[f],
                                    job.motion.global_rotations[f], geometry.vertices,
                                    job.mesh.vertex_bones, geometry.camera)
        smoothed = smooth_frame(geometry.curves, pose, state, synthesize,
                                job.smoothing)
        state = smoothed.state
        strokes = smoothed.strokes
        reused = len(smoothed.reused)
    # Strokes redrawn over this frame replace its output only (not the smoothing state).
    if job.redraws is not None and f in job.redraws.redrawn_frames:
        by_bone = smoothed.strokes_by_bone if synthesize is not None else {
            b: curve_strokes(c, job.line_width)
            for b, c in geometry.curves.by_bone().items()}
        strokes = redrawn_strokes(job.redraws.redraws_at(f), geometry, job.mesh,
                                  by_bone)
    return strokes, state, reused
