"""Animation frames on disk (serialisation only).

PNG and SVG sequences, MP4, GIF, sprite sheets, and the export's progress manifest.

Layout of an export folder ``DIR``::

    DIR/frames/frame_000012.png    composited frame, RGBA with alpha (``png``; written too
                                   for ``--layers``, ``sprite`` and ``xdts``, made from them)
    DIR/lines/frame_000012.png     each layer on its own, RGBA (``--layers``)
    DIR/colour/...  DIR/details/...
    DIR/svg/frame_000012.svg       colour regions under the strokes (:mod:`sheetanim.io.frame_svg`)
    DIR/ora/frame_000012.ora       the layers in one OpenRaster file (``--format ora``)
    DIR/animation.mp4, DIR/animation.gif, DIR/sprite_sheet.png + .json, DIR/animation.xdts
    DIR/manifest.json              what the export is and which frames are complete

Every file is written to a hidden temporary beside its target and renamed into place
(:mod:`sheetanim.io.atomic`), so no half-written frame ever appears under its name. MP4 and GIF
go through ffmpeg (the binary shipped in the ``imageio-ffmpeg`` wheel), one frame at a time as
the frames come (:class:`VideoWriter`: an export encodes while it renders); a video or sprite
sheet is decoded back before it is renamed into place, so a failed encode is an error, never
an empty file under the output's name.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator, Sequence
from contextlib import ExitStack
from fractions import Fraction
from pathlib import Path
from typing import Any

import cv2
import imageio.v3 as iio
import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import atomic_path, write_atomically
from sheetanim.io.images import write_png

FRAME_FOLDERS = {"composite": "frames", "lines": "lines", "colour": "colour",
                 "details": "details", "svg": "svg", "ora": "ora"}
MANIFEST = "manifest.json"
VIDEO_FORMATS = ("mp4", "gif")
FORMATS = ("png", "svg", "mp4", "gif", "sprite", "ora", "xdts")
MANIFEST_VERSION = 1
VIDEO_FPS_RANGE: tuple[float, float] = (1.0, 240.0)
#: x264's speed preset for MP4: flat-coloured line drawings at CRF 23, 1024 px, 60 frames of
#: AnimatedDrawings' char1: ``medium`` 38 ms CPU a frame, 341 KB, PSNR 39.6 dB; ``veryfast``
#: 22 ms, 349 KB, 39.2 dB (``ultrafast`` 10 ms but 3.7 times the size).
X264_PRESET = "veryfast"
#: Shortest GIF frame delay browsers play as written, hundredths of a second.
GIF_MIN_DELAY_CS = 2
"""Frame rates a video may have, frames per second (ffmpeg fails, writing nothing, far
outside it)."""


def frame_path(folder: str | os.PathLike, layer: str, frame: int) -> Path:
    """Where frame ``frame`` of ``layer`` (a key of :data:`FRAME_FOLDERS`) is written."""
    if layer not in FRAME_FOLDERS:
        raise InputError(f"expected one of {sorted(FRAME_FOLDERS)}, got {layer!r}",
                         argument="layer")
    suffix = {"svg": ".svg", "ora": ".ora"}.get(layer, ".png")
    return Path(folder) / FRAME_FOLDERS[layer] / f"frame_{int(frame):06d}{suffix}"


def remove_stale_temporaries(folder: str | os.PathLike) -> int:
    """Delete temporaries an interrupted export left (hidden ``.frame_*`` files).

    Returns how many.
    """
    removed = 0
    root = Path(folder)
    for sub in [root, *(root / name for name in FRAME_FOLDERS.values())]:
        if sub.is_dir():
            for path in sub.glob(".*"):
                if path.is_file() and (path.name.startswith(".frame_")
                                       or path.name.startswith(".animation")
                                       or path.name.startswith(f".{MANIFEST}")
                                       or path.name.startswith(".sprite_sheet")):
                    path.unlink(missing_ok=True)
                    removed += 1
    return removed


# ----------------------------------------------------------------------------- raster


def write_frame_layers(folder: str | os.PathLike, frame: int, composite: np.ndarray,
                       layers: dict[str, np.ndarray | None] | None = None) -> list[Path]:
    """Write a frame's composite PNG and, when given, each layer's PNG; returns the paths.

    The composite is written last, so its presence means the frame's layers are there too.
    """
    written = []
    for name, image in (layers or {}).items():
        if image is None:
            continue
        path = frame_path(folder, name, frame)
        write_png(path, image)
        written.append(path)
    path = frame_path(folder, "composite", frame)
    write_png(path, composite)
    written.append(path)
    return written


def over_background(image: np.ndarray, background=(255, 255, 255)) -> np.ndarray:
    """(H, W, 3) uint8: an RGBA image composited over an opaque colour."""
    image = np.asarray(image)
    if image.ndim == 3 and image.shape[2] == 3:
        return image
    alpha = image[..., 3:4].astype(np.float32) / 255.0
    back = np.asarray(background, np.float32)
    return np.rint(image[..., :3] * alpha + back * (1.0 - alpha)).astype(np.uint8)


def read_frames(paths: Iterable[str | os.PathLike]) -> Iterator[np.ndarray]:
    """The images at ``paths``, read one at a time."""
    for path in paths:
        yield iio.imread(path)


def gif_timing(fps: float, hold: int = 1) -> tuple[int, Fraction]:
    """The drawings a GIF keeps and the rate it plays them at.

    ``(step, rate)``: a GIF of drawings each shown ``hold`` frames at ``fps`` keeps every
    ``step``-th drawing, played at ``rate`` drawings a second.

    GIF delays are whole hundredths of a second and browsers slow down any under 20 ms
    (:data:`GIF_MIN_DELAY_CS`), so drawings faster than 50 a second are thinned out (120 fps:
    every third, at 40 fps) and the duration stays. ffmpeg's GIF muxer gives each frame the
    difference of its rounded times, so 24 fps alternates 4, 4, 5 hundredths without drift.
    """
    if int(hold) != hold or hold < 1:
        raise InputError(f"expected a hold of at least one frame, got {hold!r}",
                         argument="hold")
    rate = exact_rate(fps) / int(hold)
    step = max(1, int(np.ceil(float(rate) * GIF_MIN_DELAY_CS / 100.0 - 1e-9)))
    return step, rate / step


def exact_rate(fps: float) -> Fraction:
    """``fps`` (checked) as the fraction ffmpeg writes exactly: 30, 24000/1001."""
    return Fraction(check_video_fps(fps)).limit_denominator(1001)


class VideoWriter:
    """One MP4 (H.264) or GIF by the path's suffix, encoded as its frames come.

    Frames are composited over ``background`` (neither format keeps alpha well) and piped to
    ffmpeg one at a time as :meth:`write` gets them, so a video is encoded while the later
    frames still render; each is a drawing shown ``hold`` frames at ``fps``. MP4: at exactly
    ``fps`` (:func:`exact_rate`), each drawing repeated ``hold`` times; ``quality`` is x264's
    CRF and ``preset`` its speed (:data:`X264_PRESET`), odd sizes are padded by one pixel for
    4:2:0 sampling. GIF: delays in whole
    hundredths, never under 20 ms (:func:`gif_timing`); one palette made for the whole
    animation (``palettegen``), looping.

    The video goes to a hidden temporary beside ``path``; :meth:`finish` decodes it back
    (:func:`_verify_video`) and only then renames it into place; :meth:`abort` removes it.
    """

    def __init__(self, path: str | os.PathLike, fps: float, *, hold: int = 1,
                 background=(255, 255, 255), quality: int = 23,
                 preset: str = X264_PRESET) -> None:
        self.target = Path(path)
        self.kind = self.target.suffix.lower().lstrip(".")
        if self.kind not in VIDEO_FORMATS:
            raise InputError(f"expected a .mp4 or .gif path, got {self.target.name!r}",
                             path=self.target)
        self._step, gif_rate = gif_timing(fps, hold)
        self._rate, self._repeat = ((exact_rate(fps), int(hold)) if self.kind == "mp4"
                                    else (gif_rate, 1))
        self._background, self._quality, self._preset = background, int(quality), str(preset)
        self.count = self._sent = 0
        self._size: tuple[int, int] | None = None
        self._writer = None
        self._done = False
        self._temporary = ExitStack()
        self._tmp = self._temporary.enter_context(atomic_path(self.target,
                                                              suffix=self.target.suffix))

    def write(self, image: np.ndarray) -> None:
        """Encode the next drawing: (H, W, 4) straight RGBA or (H, W, 3) RGB uint8."""
        n = self.count
        self.count += 1
        if n % self._step and self.kind == "gif":
            return
        rgb = over_background(image, self._background)
        if self.kind == "mp4" and (rgb.shape[0] % 2 or rgb.shape[1] % 2):
            rgb = np.pad(rgb, ((0, rgb.shape[0] % 2), (0, rgb.shape[1] % 2), (0, 0)),
                         mode="edge")
        size = (rgb.shape[1], rgb.shape[0])
        if self._writer is None:
            self._size = size
            self._writer = self._open(size)
        elif size != self._size:
            raise InputError(f"expected frames of one size {self._size}, frame {n} is {size}",
                             argument="frames")
        rgb = np.ascontiguousarray(rgb)
        for _ in range(self._repeat):
            _send(self._writer, rgb, self.target, self._sent)
            self._sent += 1

    def _open(self, size: tuple[int, int]):
        import imageio_ffmpeg

        if self.kind == "mp4":
            writer = imageio_ffmpeg.write_frames(
                str(self._tmp), size, fps=self._rate, codec="libx264", pix_fmt_out="yuv420p",
                quality=None, macro_block_size=1,
                output_params=["-crf", str(self._quality), "-preset", self._preset],
                ffmpeg_log_level="error")
        else:
            writer = imageio_ffmpeg.write_frames(
                str(self._tmp), size, fps=self._rate, codec="gif", pix_fmt_out=None,
                quality=None, macro_block_size=1, ffmpeg_log_level="error",
                output_params=["-filter_complex",
                               "split[a][b];[a]palettegen[p];[b][p]paletteuse", "-loop", "0"])
        writer.send(None)  # start the generator
        return writer

    def finish(self) -> int:
        """Close the encoder, verify the video and rename it into place; the drawings read."""
        self._ended()
        try:
            self._close_encoder()
            if self.count == 0:
                raise InputError("no frames to write", argument="frames")
            _verify_video(self._tmp, self.target, self._sent, self._size)
        except BaseException as exc:
            self._temporary.__exit__(type(exc), exc, exc.__traceback__)
            raise
        self._temporary.close()  # renames the temporary onto the target
        return self.count

    def abort(self) -> None:
        """Stop the encoder and remove the temporary (nothing appears under the name).

        Does nothing once the video was finished or aborted.
        """
        if self._done:
            return
        self._ended()
        try:
            self._close_encoder()
        except Exception:  # already failing: the temporary goes either way
            pass
        error = InputError("video aborted", path=self.target)
        self._temporary.__exit__(InputError, error, None)

    def _ended(self) -> None:
        if self._done:
            raise InputError("the video was finished or aborted already", path=self.target)
        self._done = True

    def _close_encoder(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()


def write_video(path: str | os.PathLike, frames: Iterable[np.ndarray], fps: float, *,
                hold: int = 1, background=(255, 255, 255), quality: int = 23) -> int:
    """Stream ``frames`` into one :class:`VideoWriter`; returns the count read."""
    writer = VideoWriter(path, fps, hold=hold, background=background, quality=quality)
    try:
        for image in frames:
            writer.write(image)
    except BaseException:
        writer.abort()
        raise
    return writer.finish()


def _send(writer, rgb: np.ndarray, target: Path, count: int) -> None:
    """One frame into ffmpeg's pipe.

    Its failure means ffmpeg quit (its message is on stderr).
    """
    try:
        writer.send(rgb)
    except OSError:
        raise InputError(f"the video encoder stopped after {count} frames (ffmpeg's message "
                         "is above); nothing was written", path=target) from None


def check_video_fps(fps: float, argument: str = "fps") -> float:
    """``fps`` as a float within :data:`VIDEO_FPS_RANGE`, else an :class:`InputError`."""
    low, high = VIDEO_FPS_RANGE
    try:
        value = float(fps)
    except (TypeError, ValueError):
        value = float("nan")
    if not low <= value <= high:  # also refuses NaN
        raise InputError(f"expected a video frame rate of {low:g} to {high:g} frames a second, "
                         f"got {fps}", argument=argument)
    return value


def _verify_video(path: Path, target: Path, count: int, size: tuple[int, int]) -> None:
    """Decode the encoded video at ``path``.

    ``count`` frames of ``size`` (w, h), else an error naming ``target``.
    """
    decoded, shape = 0, None
    try:
        # A named plugin: on failure imageio would otherwise try every format it knows.
        plugin = "pillow" if path.suffix.lower() == ".gif" else "FFMPEG"
        for image in iio.imiter(path, plugin=plugin):
            shape = shape or image.shape[1::-1]
            decoded += 1
    except Exception as exc:
        problem = f"it does not decode ({type(exc).__name__})"
    else:
        problem = None if (decoded, shape) == (count, size) else (
            f"it decodes to {decoded} frames of {shape}, not {count} of {size}")
    if problem is not None:
        raise InputError(f"the video encoder failed: {problem}; nothing was written",
                         path=target)


def write_verified_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write ``image`` as PNG only once it reads back as ``image``.

    Write ``image`` as PNG to a temporary file, decode it back, and rename it onto ``path`` only
    when it reads back as ``image`` (an :class:`InputError` otherwise).
    """
    target = Path(path)
    with atomic_path(target, suffix=".png") as tmp:
        write_png(tmp, image)
        try:
            same = np.array_equal(iio.imread(tmp), np.asarray(image))
        except Exception:
            same = False
        if not same:
            raise InputError("the PNG written does not read back as the image; nothing was "
                             "written", path=target)


def sprite_sheet(frames: Iterable[np.ndarray], count: int, *, columns: int | None = None,
                 max_side: int = 8192, labels: Sequence[str] | None = None) -> np.ndarray:
    """Frames tiled row by row into one RGBA image (filled one frame at a time).

    Parameters
    ----------
    frames : iterable of (H, W, 4) or (H, W, 3) uint8
        ``count`` images of one size.
    count : int
    columns : int, optional
        Default: about square, at most as many as fit in ``max_side`` pixels.
    max_side : int
        Widest sheet, pixels: cells keep the frames' size (more rows, never smaller cells;
        :mod:`sheetanim.io.sprite_atlas` pages an export's sheet instead).
    labels : sequence of str, optional
        Drawn in each cell's top-left corner (e.g. frame numbers).

    Returns
    -------
    (rows * h, columns * w, 4) uint8
        Transparent where no frame is.
    """
    if count < 1:
        raise InputError("expected at least one frame", argument="count")
    columns = int(columns or int(np.ceil(np.sqrt(count))))
    sheet = None
    cell = None
    n = 0
    for n, image in enumerate(frames):
        if n >= count:
            break
        image = np.asarray(image)
        if image.ndim == 3 and image.shape[2] == 3:
            image = np.concatenate([image, np.full((*image.shape[:2], 1), 255, np.uint8)], 2)
        if sheet is None:
            cell = image.shape[1::-1]
            columns = max(1, min(columns, max_side // cell[0]))
            rows = int(np.ceil(count / columns))
            sheet = np.zeros((rows * cell[1], columns * cell[0], 4), np.uint8)
        if image.shape[1::-1] != cell:
            raise InputError(f"expected frames of one size {cell}, frame {n} is "
                             f"{image.shape[1::-1]}", argument="frames")
        r, c = divmod(n, columns)
        y, x = r * cell[1], c * cell[0]
        sheet[y:y + cell[1], x:x + cell[0]] = image
        if labels is not None and n < len(labels):
            cv2.putText(sheet, str(labels[n]), (x + 4, y + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                        (60, 60, 60, 255), 1, cv2.LINE_AA)
    if sheet is None:
        raise InputError("expected at least one frame", argument="frames")
    return sheet


# ----------------------------------------------------------------------------- manifest


def _ranges(frames: Iterable[int]) -> list[list[int]]:
    out: list[list[int]] = []
    for f in sorted(set(int(v) for v in frames)):
        if out and out[-1][1] == f:
            out[-1][1] = f + 1
        else:
            out.append([f, f + 1])
    return out


def write_manifest(folder: str | os.PathLike, fingerprint: str, frames: Sequence[int],
                   done: Iterable[int], outputs: Sequence[str] = (), *,
                   extra: dict[str, Any] | None = None) -> None:
    """Write ``DIR/manifest.json`` atomically.

    Parameters
    ----------
    fingerprint : str
        Identifies what the export renders; a rerun with another fingerprint starts over.
    frames : (2,) int
        ``[start, stop)`` of the frame range.
    done : iterable of int
        Frames whose files are all complete.
    outputs : sequence of str
        Finished whole-animation files (``animation.mp4``...), relative to the folder.
    """
    record = {"version": MANIFEST_VERSION, "fingerprint": fingerprint,
              "frames": [int(frames[0]), int(frames[1])], "done": _ranges(done),
              "outputs": list(outputs), **(extra or {})}
    text = json.dumps(record, indent=1).encode("utf-8")
    write_atomically(Path(folder) / MANIFEST, lambda handle: handle.write(text))


def read_manifest(folder: str | os.PathLike) -> dict[str, Any] | None:
    """The manifest as written, with ``done`` expanded to a set of frames.

    None when absent or unreadable (an export then starts over).
    """
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        done = {f for a, b in record["done"] for f in range(int(a), int(b))}
        record["done"] = done
        record["frames"] = [int(v) for v in record["frames"]]
        if not isinstance(record.get("fingerprint"), str):
            return None
        return record
    except (OSError, ValueError, KeyError, TypeError):
        return None
