"""Exporting frames of the animation to files (no Qt; runs on a worker thread).

Formats: PNG and SVG per frame, an animated GIF, a sprite sheet (PNG grid), and MP4 when
imageio's ffmpeg plugin is installed. Every file goes through sheetanim's atomic writers.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import atomic_path
from sheetanim.io.images import write_png
from sheetanim.io.svg_writer import write_strokes_svg
from sheetanim_gui.frame_preview import (
    FrameView,
    PreviewScene,
    StyleSpec,
    curve_strokes,
    draw_curves,
    draw_strokes,
    frame_curves,
    styled_strokes,
)

FORMATS = ("png", "svg", "gif", "mp4", "sprites")
FORMAT_LABELS = {"png": "PNG frames", "svg": "SVG frames", "gif": "Animated GIF",
                 "mp4": "MP4 video", "sprites": "Sprite sheet"}


def available_formats() -> tuple[str, ...]:
    """Formats this installation can write (MP4 needs the imageio-ffmpeg package)."""
    has_ffmpeg = importlib.util.find_spec("imageio_ffmpeg") is not None
    return tuple(f for f in FORMATS if f != "mp4" or has_ffmpeg)


@dataclass(frozen=True)
class ExportSettings:
    """What to export.

    Parameters
    ----------
    folder : Path
    first, last : int
        Frame range, inclusive, 0-based.
    size : int
        Square frame size, pixels.
    formats : tuple of str
        From :data:`FORMATS`.
    azimuth_deg, elevation_deg : float
        Camera.
    styled : bool
        Redraw the curves with the stroke style (else plain lines).
    fps : float
    """

    folder: Path
    first: int
    last: int
    size: int = 512
    formats: tuple[str, ...] = ("png", "svg")
    azimuth_deg: float = 30.0
    elevation_deg: float = 5.0
    styled: bool = False
    fps: float = 30.0


def check_settings(settings: ExportSettings, frames: int) -> None:
    if not 0 <= settings.first <= settings.last < frames:
        raise InputError(f"expected a frame range within 1..{frames}, got "
                         f"{settings.first + 1}..{settings.last + 1}", argument="frames")
    if not 16 <= settings.size <= 4096:
        raise InputError(f"expected a size of 16..4096 px, got {settings.size}",
                         argument="size")
    unknown = [f for f in settings.formats if f not in available_formats()]
    if not settings.formats or unknown:
        raise InputError(f"expected formats among {', '.join(available_formats())}, got "
                         f"{', '.join(settings.formats) or 'none'}", argument="formats")


def export_frames(scene: PreviewScene, style: StyleSpec | None, settings: ExportSettings,
                  progress: Callable[[int, int], None], check_cancel: Callable[[], None]
                  ) -> list[Path]:
    """Render and write the frames; returns the files written.

    ``progress(done, total)`` is called after each frame; ``check_cancel()`` raises to stop.
    """
    from sheetanim.render import FrameRenderer

    check_settings(settings, scene.motion.frames)
    folder = Path(settings.folder)
    view = FrameView(settings.azimuth_deg, settings.elevation_deg, settings.size)
    built = style.build() if settings.styled and style is not None else None
    if settings.styled and built is None:
        raise InputError("the stroke style has no strokes yet: draw style strokes over the "
                         "front view or choose a preset", argument="styled")
    if built is not None:
        scene = PreviewScene(scene.mesh, scene.motion, built, style.height_px)
    frames = range(settings.first, settings.last + 1)
    written: list[Path] = []
    images: list[np.ndarray] = []
    keep_images = any(f in settings.formats for f in ("gif", "mp4", "sprites"))
    with FrameRenderer() as renderer:
        for done, frame in enumerate(frames, 1):
            check_cancel()
            if built is not None:
                strokes = styled_strokes(scene, frame, view, renderer)
                image = draw_strokes(strokes, settings.size)
            else:
                curves = frame_curves(scene, frame, view, renderer)
                strokes = curve_strokes(curves)
                image = draw_curves(curves, settings.size)
            stem = folder / f"frame_{frame + 1:04d}"
            if "png" in settings.formats:
                write_png(stem.with_suffix(".png"), image)
                written.append(stem.with_suffix(".png"))
            if "svg" in settings.formats:
                write_strokes_svg(stem.with_suffix(".svg"), strokes,
                                  (settings.size, settings.size), background="white")
                written.append(stem.with_suffix(".svg"))
            if keep_images:
                images.append(image)
            progress(done, len(frames))
    check_cancel()
    if "gif" in settings.formats:
        written.append(_write_video(folder / "animation.gif", images, settings.fps))
    if "mp4" in settings.formats:
        written.append(_write_video(folder / "animation.mp4", images, settings.fps))
    if "sprites" in settings.formats:
        written.append(folder / "sprite_sheet.png")
        write_png(written[-1], sprite_sheet(images))
    return written


def sprite_sheet(images: list[np.ndarray]) -> np.ndarray:
    """Frames tiled row by row in a near-square grid."""
    columns = math.ceil(math.sqrt(len(images)))
    rows = math.ceil(len(images) / columns)
    h, w = images[0].shape[:2]
    sheet = np.full((rows * h, columns * w, 3), 255, np.uint8)
    for n, image in enumerate(images):
        r, c = divmod(n, columns)
        sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] = image
    return sheet


def _write_video(path: Path, images: list[np.ndarray], fps: float) -> Path:
    import imageio.v3 as iio

    with atomic_path(path, suffix=path.suffix) as tmp:
        if path.suffix == ".gif":
            iio.imwrite(tmp, np.stack(images), extension=".gif", duration=1000.0 / fps, loop=0)
        else:
            iio.imwrite(tmp, np.stack(images), extension=path.suffix, fps=fps)
    return path
