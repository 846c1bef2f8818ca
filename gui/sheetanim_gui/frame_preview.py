"""One frame of the animation as the preview and the export draw it (no Qt).

Until the animation pipeline lands, a frame is the registered mesh's bone curves in the
motion's pose; with a stroke style, the curves are redrawn with that style's strokes
(:func:`sheetanim.frame_strokes.frame_strokes`, ~1 s a frame, so the preview shows the
curves first).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim.bone_curves import FrameCurves, extract_bone_curves
from sheetanim.camera import Camera
from sheetanim.curve_drawing import draw_bone_curves
from sheetanim.errors import InputError
from sheetanim.motion import Motion
from sheetanim.render import FrameRenderer
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skinning import skin
from sheetanim.stroke_raster import render_strokes
from sheetanim.strokes import Stroke, StrokeStyle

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


def frame_camera(scene: PreviewScene, frame: int, view: FrameView, size: int | None = None
                 ) -> Camera:
    """Orthographic camera following the root, the figure filling ~80% of the height."""
    size = view.size if size is None else size
    return Camera.orthographic_view(scene.motion.root_positions[frame],
                                    0.6 * scene.figure_height, view.azimuth_deg,
                                    view.elevation_deg, size, size)


def frame_curves(scene: PreviewScene, frame: int, view: FrameView, renderer: FrameRenderer,
                 size: int | None = None) -> FrameCurves:
    """Skin, render and trace one frame."""
    if not 0 <= frame < scene.motion.frames:
        raise InputError(f"frame {frame} is outside 0..{scene.motion.frames - 1}",
                         argument="frame")
    vertices = skin(scene.mesh, scene.motion.rotations[frame], scene.motion.root_positions[frame])
    buffers = renderer.render(vertices, scene.mesh.faces, scene.mesh.face_bones,
                              frame_camera(scene, frame, view, size))
    return extract_bone_curves(buffers)


def curve_strokes(curves: FrameCurves, width: float = 2.0) -> tuple[Stroke, ...]:
    """Bone curves as plain strokes (closed curves repeat their first point)."""
    colour = tuple(c / 255.0 for c in LINE_INK) + (1.0,)
    out = []
    for curve in curves:
        points = np.vstack([curve.points, curve.points[:1]]) if curve.closed else curve.points
        if len(points) >= 2:
            out.append(Stroke.from_points(points, width, colour))
    return tuple(out)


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
    try:  # the animation pipeline's per-frame step, once it is there
        from sheetanim.frame_strokes import frame_strokes as redraw
    except ImportError:
        from sheetanim.stroke_synthesis import synthesize_frame as redraw

    work = max(64, int(round(scene.style_height_px / 0.8)))
    curves = frame_curves(scene, frame, view, renderer, size=work)
    scale = view.size / work
    return tuple(Stroke(s.points * scale, s.pressure, max(s.width * scale, 0.5), s.colour)
                 for s in redraw(curves, scene.style))


def draw_strokes(strokes: tuple[Stroke, ...], size: int) -> np.ndarray:
    """(size, size, 3) uint8: strokes over white."""
    layer = render_strokes(strokes, (size, size), supersample=2).astype(np.float32)
    alpha = layer[..., 3:4] / 255.0
    return np.clip(layer[..., :3] * alpha + 255.0 * (1.0 - alpha), 0, 255).astype(np.uint8)


@dataclass(frozen=True, eq=False)
class StyleSpec:
    """Where a stroke style comes from: the drawn strokes of the front view or a preset.

    Parameters
    ----------
    name : str
        ``'drawn'`` or a name of :data:`sheetanim.stroke_styles.STYLE_NAMES`.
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
        return float(np.ptp(self.contour[:, 1]))

    def build(self) -> StrokeStyle | None:
        """The captured style; None when there is nothing to draw with (no drawn strokes)."""
        from sheetanim.stroke_capture import capture_strokes
        from sheetanim.stroke_styles import style_strokes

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
