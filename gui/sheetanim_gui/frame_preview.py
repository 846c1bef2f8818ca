"""One frame of the animation as the preview draws it (no Qt).

A registered document's frames come out of the animation pipeline itself
(:func:`sheetanim.animation.job_from_project` and
:func:`sheetanim.animation.iter_animation_frames`, as ``sheetanim render`` and the export
draw them): lines, colours, details and the strokes redrawn over frames, composited. Before
registration the template mesh's bone curves are drawn as lines; with a stroke style, they
are redrawn with that style's strokes (slow, so the preview shows the curves first).

The preview camera (:func:`preview_path`) is a fixed-azimuth path following the figure, its
pixel scale set so the figure fills about 80% of the height.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from sheetanim.animation import AnimationJob, FrameLayers, iter_animation_frames
from sheetanim.errors import InputError
from sheetanim.motion import Motion
from sheetanim.render import (
    CameraPath,
    FrameCurves,
    FrameRenderer,
    camera_for_frame,
    draw_bone_curves,
    drawn_box,
    frame_geometry,
    skin,
)
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.strokes import Stroke, StrokeStyle, frame_strokes, render_strokes

#: Ink of bone curves drawn as lines (RGB).
LINE_INK = (40, 40, 48)


@dataclass(frozen=True, eq=False)
class PreviewScene:
    """What the preview animates: a mesh, a motion on its skeleton and a stroke style.

    Parameters
    ----------
    mesh : RiggedMesh
        Registered mesh (or the template), rest pose.
    motion : Motion
        On ``mesh.skeleton``.
    style : StrokeStyle, optional
        Strokes to redraw the curves with; None draws the curves as lines.
    style_height_px : float
        Height of the figure the style was drawn at (the sheet's front view), pixels.
    """

    mesh: RiggedMesh
    motion: Motion
    style: StrokeStyle | None = None
    style_height_px: float = 800.0

    def __post_init__(self) -> None:
        if len(self.mesh.skeleton) != len(self.motion.skeleton):
            raise InputError("the mesh and the motion must share one skeleton",
                             argument="motion")

    @cached_property
    def figure_height(self) -> float:
        """Rest-pose height of the mesh, metres."""
        return float(np.ptp(self.mesh.vertices[:, 1]))


@dataclass(frozen=True)
class FrameView:
    """How a frame is looked at: orbit angles and output size (square)."""

    azimuth_deg: float = 30.0
    elevation_deg: float = 5.0
    size: int = 512


def preview_path(scene: PreviewScene, view: FrameView, frame: int,
                 size: int | None = None) -> CameraPath:
    """The preview's camera path at ``frame``.

    ``view``'s angles, centred on the root (so a pose correction does not move the camera), the
    figure ~80% of the image height.
    """
    size = view.size if size is None else size
    root = scene.motion.root_positions[frame]
    return CameraPath.fixed(view.azimuth_deg, view.elevation_deg,
                            metres_per_pixel=1.2 * scene.figure_height / size, follow=False,
                            centre=tuple(float(v) for v in root), centre_height=float(root[1]))


def frame_vertices(scene: PreviewScene, frame: int) -> np.ndarray:
    """(V, 3) float64: the mesh posed at ``frame``."""
    return skin(scene.mesh, scene.motion.rotations[frame], scene.motion.root_positions[frame])


def frame_camera(scene: PreviewScene, frame: int, view: FrameView, size: int | None = None,
                 vertices: np.ndarray | None = None):
    """The camera of ``frame`` on :func:`preview_path`.

    The :class:`~sheetanim.camera.Camera` of ``frame`` on :func:`preview_path` (following the
    figure), given the frame's (V, 3) posed ``vertices`` when they are at hand.
    """
    size = view.size if size is None else size
    vertices = frame_vertices(scene, frame) if vertices is None else vertices
    return camera_for_frame(preview_path(scene, view, frame, size), 0, 1, vertices, size, size)


def frame_curves(scene: PreviewScene, frame: int, view: FrameView, renderer: FrameRenderer,
                 size: int | None = None) -> FrameCurves:
    """One frame's bone curves seen through the preview camera.

    (:func:`sheetanim.render.frame_geometry`).
    """
    return frame_geometry(scene.mesh, scene.motion, frame,
                          lambda f, vertices: frame_camera(scene, f, view, size, vertices),
                          renderer=renderer).curves


def draw_curves(curves: FrameCurves, size: int) -> np.ndarray:
    """(size, size, 3) uint8: bone curves as dark lines on white."""
    colours = np.tile(np.array(LINE_INK, np.uint8), (max(c.bone for c in curves) + 1, 1)) \
        if len(curves) else None
    return draw_bone_curves(curves, (size, size), colours=colours, thickness=2)


def styled_strokes(scene: PreviewScene, frame: int, view: FrameView,
                   renderer: FrameRenderer) -> tuple[Stroke, ...]:
    """The frame's curves redrawn with the scene's style, in ``view.size`` pixels.

    The frame is traced at the scale the style was drawn at (the figure as tall as on the
    sheet), since strokes are matched rigidly, without scaling, then scaled to the output.
    """
    if scene.style is None:
        raise InputError("the scene has no stroke style", argument="scene")
    work = max(64, int(round(scene.style_height_px / 0.8)))
    curves = frame_curves(scene, frame, view, renderer, size=work)
    scale = view.size / work
    return tuple(Stroke(s.points * scale, s.pressure, max(s.width * scale, 0.5), s.colour)
                 for s in frame_strokes(curves, scene.style))


def draw_strokes(strokes: tuple[Stroke, ...], size: int) -> np.ndarray:
    """(size, size, 3) uint8: strokes over white."""
    layer = render_strokes(strokes, (size, size)).astype(np.float32)
    alpha = layer[..., 3:4] / 255.0
    return np.clip(layer[..., :3] * alpha + 255.0 * (1.0 - alpha), 0, 255).astype(np.uint8)


@dataclass(frozen=True, eq=False)
class StyleSpec:
    """Where a stroke style comes from: the drawn strokes of the front view or a preset.

    Parameters
    ----------
    name : str
        ``'drawn'`` or a name of :data:`sheetanim.strokes.STYLE_NAMES`.
    strokes : tuple of Stroke
        The front view's drawn style strokes (``'drawn'``).
    contour : (m, 2) float64
        The front view's contour, source-image pixels.
    box : (4,) int
        The front view's box.
    image : (H, W, 4) uint8, optional
        The front view's source image (``'line_art'`` vectorises its lines within the box).
    """

    name: str
    strokes: tuple[Stroke, ...]
    contour: np.ndarray
    box: tuple[int, int, int, int]
    image: np.ndarray | None = None

    @property
    def height_px(self) -> float:
        """Height of the style's contour, pixels."""
        return float(np.ptp(self.contour[:, 1]))

    def build(self) -> StrokeStyle | None:
        """The captured style; None when there is nothing to draw with (no drawn strokes)."""
        from sheetanim.strokes import capture_strokes, style_strokes

        if self.name == "drawn":
            if not self.strokes:
                return None
            style = capture_strokes(self.strokes, self.contour)
            return style if style.strokes else None
        if self.name == "line_art":
            if self.image is None:
                return None
            x0, y0, x1, y1 = self.box
            strokes = style_strokes("line_art", self.contour - (x0, y0),
                                    image=self.image[y0:y1, x0:x1])
            strokes = tuple(s.transformed(np.eye(2), np.array([x0, y0])) for s in strokes)
        else:
            strokes = style_strokes(self.name, self.contour)
        return capture_strokes(strokes, self.contour)


def preview_job(source, scene: PreviewScene, view: FrameView, renderer: FrameRenderer,
                styled: bool) -> AnimationJob:
    """The animation job a registered document's preview frames come from.

    ``source`` is the document's :class:`~sheetanim_gui.export.ExportSource`; ``styled``
    draws the lines with its stroke style (else the plain bone curves). Smoothing is off:
    the preview draws single frames.
    """
    from sheetanim.animation import job_from_project

    size = (view.size, view.size)
    return job_from_project(source.project, source.motion, size=size,
                            camera=preview_path(scene, view, 0), style=source.style,
                            smoothing=None, sheet_image=source.sheet_image,
                            colour=source.sheet_image is not None, lines=styled,
                            renderer=renderer)


def job_frame(job: AnimationJob, scene: PreviewScene, frame: int, view: FrameView,
              renderer: FrameRenderer, cancelled=None) -> FrameLayers:
    """Frame ``frame`` of ``job`` seen from ``view``.

    (the job's colours, details and redraws do not depend on the camera, so one job serves every
    angle); ``cancelled()`` True stops it with :class:`sheetanim.animation.FrameCancelled`.
    """
    path = preview_path(scene, view, frame)
    if job.camera != path:
        job = replace(job, camera=path)
    return next(iter_animation_frames(job, range(frame, frame + 1), renderer=renderer,
                                      cancelled=cancelled))


def over_white(layer: np.ndarray) -> np.ndarray:
    """A straight-alpha RGBA layer over white paper.

    (H, W, 3) uint8: a straight-alpha RGBA layer over white paper, ``255 - round((255 - rgb) * alpha
    / 255)`` (OpenCV's saturating uint8 multiply, 4x faster than in float32, same pixels), worked
    out only inside the box of drawn pixels (a figure covers a fraction of the frame): ~0.7 ms at
    512 px instead of ~1.7.
    """
    import cv2

    out = np.full(layer.shape[:2] + (3,), 255, np.uint8)
    box = drawn_box(layer[..., 3])
    if box is None:
        return out
    drawn = layer[box]
    alpha = cv2.merge([np.ascontiguousarray(drawn[..., 3])] * 3)
    ink = cv2.multiply(255 - drawn[..., :3], alpha, scale=1.0 / 255.0)
    out[box] = 255 - ink
    return out
