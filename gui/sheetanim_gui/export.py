"""Exporting the animation to files through the library's pipeline.

(no Qt; runs on a worker thread).

The frames come out of the very pipeline ``sheetanim render`` uses:
:func:`sheetanim.animation.job_from_project` (registered mesh, the sheet's colours, the
drawn strokes and details) and :func:`sheetanim.animation.export_animation` (composited
PNGs in ``frames/``, SVGs in ``svg/``, per-layer PNGs, MP4, GIF and a sprite sheet, resumable
through its manifest). The GUI's own state reaches it as a project snapshot, the motion with
the pose corrections applied, and the sheet with the painted colour layer multiplied in.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError
from sheetanim.motion import Motion
from sheetanim.project import Project

FORMATS = ("png", "svg", "gif", "mp4", "sprites")
FORMAT_LABELS = {"png": "PNG frames", "svg": "SVG frames", "gif": "Animated GIF",
                 "mp4": "MP4 video", "sprites": "Sprite sheet"}
#: The GUI's format names as :class:`~sheetanim.animation.ExportOptions` spells them.
PIPELINE_FORMATS = {"png": "png", "svg": "svg", "gif": "gif", "mp4": "mp4",
                    "sprites": "sprite"}
#: Whole-animation files per format, in the export folder.
OUTPUT_FILES = {"gif": "animation.gif", "mp4": "animation.mp4", "sprites": "sprite_sheet.png"}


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
        From :data:`FORMATS` (PNG frames are always written: videos are made from them).
    azimuth_deg, elevation_deg : float
        The fixed camera when ``camera`` is empty.
    styled : bool
        Draw the lines with the stroke style (else the plain bone curves).
    layers : bool
        Also write the lines, colour and details layers as PNG sequences.
    fps : float
        Output frame rate: the motion is resampled to it, as ``sheetanim render --fps``.
    camera : str
        As ``sheetanim render --camera`` (``front``, ``side``, ``orbit`` ...); empty: the
        fixed ``azimuth_deg`` and ``elevation_deg``.
    on_twos : bool
        A drawing every other frame (the motion resampled to half ``fps``), each held two.
    background : (3,) int, optional
        RGB the PNG frames and sprite sheet are flattened onto; None keeps them transparent.
        (MP4 and GIF keep no alpha: the pipeline lays them over white.)
    """

    folder: Path
    first: int
    last: int
    size: int = 512
    formats: tuple[str, ...] = ("png", "svg")
    azimuth_deg: float = 30.0
    elevation_deg: float = 5.0
    styled: bool = False
    layers: bool = False
    fps: float = 30.0
    camera: str = ""
    on_twos: bool = False
    background: tuple[int, int, int] | None = None


@dataclass(frozen=True, eq=False)
class ExportSource:
    """What the document gives an export (taken on the GUI thread).

    Parameters
    ----------
    project : Project
        Snapshot of the document; registered.
    motion : Motion
        On the registered skeleton, pose corrections applied.
    sheet_image : mapping of view name to (H, W, 3|4) uint8, optional
        Each view's own image (the sheet it was traced from, its painted colour layer
        multiplied in); each view's colours are taken from its fills. None: no colour layer.
    style : str
        ``'drawn'`` or a bundled style name.
    """

    project: Project
    motion: Motion
    sheet_image: Mapping[str, np.ndarray] | None
    style: str


def document_source(doc) -> ExportSource:
    """What a :class:`~sheetanim_gui.document.Document` renders from.

    (taken on the GUI thread): a snapshot, the corrected motion and each view's sheet with its
    painted colours (views drawn on separate images each from its own). The preview and the
    export both draw from it.
    """
    from sheetanim_gui.colour_layer import painted_sheet

    project, motion = doc.snapshot(), doc.motion()
    if motion is None:
        raise InputError("no motion is loaded: File > Load Motion", argument="motion")
    painted = {sheet.key: painted_sheet(sheet.pixels, doc.colours[sheet.key])
               for sheet in doc.sheets}
    images = {name: painted[doc.sheet_of(name).key] for name in project.views}
    return ExportSource(project, motion, images, doc.style)


def check_settings(settings: ExportSettings, frames: int) -> None:
    """Refuse settings an export of ``frames`` frames cannot run with (InputError)."""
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


def export_frames(source: ExportSource, settings: ExportSettings,
                  progress: Callable[[int, int], None], check_cancel: Callable[[], None]
                  ) -> list[Path]:
    """Render and write the frames; returns the files written.

    ``progress(done, total)`` is called after each frame; ``check_cancel()`` raises to stop
    (from inside the pipeline's progress callback, so a cancel takes effect after the frame
    being written; a later export of the same settings resumes from the manifest).
    """
    from sheetanim.animation import ExportOptions, export_animation, job_from_project
    from sheetanim.render import CameraPath, FrameRenderer, parse_camera_spec

    check_settings(settings, source.motion.frames)
    if source.project.registration is None:
        raise InputError("the character is not registered yet: choose Character > Register "
                         "Mesh (Ctrl+R), then export", argument="project")
    folder = Path(settings.folder)
    formats = tuple(PIPELINE_FORMATS[f] for f in settings.formats)
    camera = parse_camera_spec(settings.camera) if settings.camera else \
        CameraPath.fixed(settings.azimuth_deg, settings.elevation_deg)
    project, motion = output_motion(source, settings)
    hold = 2 if settings.on_twos else 1
    options = ExportOptions(formats=formats, layers=settings.layers, fps=motion.fps * hold,
                            hold=hold)

    def report(done: int, total: int) -> None:
        check_cancel()
        progress(done, total)

    with FrameRenderer() as renderer:
        job = job_from_project(
            project, motion, size=(settings.size, settings.size),
            frames=output_span(settings, source.motion, motion), camera=camera,
            style=source.style, sheet_image=source.sheet_image,
            colour=source.sheet_image is not None, lines=settings.styled, renderer=renderer)
        check_cancel()
        result = export_animation(job, folder, options, workers=1, progress=report,
                                  renderer=renderer)
    written = [folder / name for name in result.files]
    if settings.background is not None:
        flatten_pngs(written, settings.background)
    return written


def output_motion(source: ExportSource, settings: ExportSettings) -> tuple[Project, Motion]:
    """The project and motion an export draws: the motion resampled to the output rate.

    At ``settings.fps`` (half of it on twos), rotations slerped and the root interpolated as
    ``sheetanim render --fps`` does; strokes redrawn on frames move to the same moments.
    """
    from sheetanim.animation import retimed_drawings
    from sheetanim.motion import resample

    motion = resample(source.motion, settings.fps / (2 if settings.on_twos else 1))
    return retimed_drawings(source.project, motion.fps / source.motion.fps), motion


def output_span(settings: ExportSettings, source: Motion, motion: Motion) -> tuple[int, int]:
    """The output frames (start, stop) of the source frames ``first..last`` the dialog shows.

    The same moments: source frame ``f`` lies at output frame ``f * motion.fps / source.fps``.
    """
    ratio = motion.fps / source.fps
    start = min(int(round(settings.first * ratio)), motion.frames - 1)
    return start, max(min(int(round((settings.last + 1) * ratio)), motion.frames), start + 1)


def flatten_pngs(files: list[Path], background: tuple[int, int, int]) -> None:
    """Lay the composited frames and the sprite sheet among ``files`` over ``background``.

    They become opaque RGB PNGs; the layer PNGs stay transparent, for compositing.
    """
    import imageio.v3 as iio

    from sheetanim.animation import over_background

    for path in files:
        if path.parent.name != "frames" and path.name != OUTPUT_FILES["sprites"]:
            continue
        image = iio.imread(path)
        if image.ndim != 3 or image.shape[-1] != 4:
            continue
        iio.imwrite(path, over_background(image, background))
