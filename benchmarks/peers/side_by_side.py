r"""A picture of the same frames from AnimatedDrawings and from sheetanim, one row a character.

Run from the repository root::

    .venv/bin/python benchmarks/peers/side_by_side.py AD_DIR SHEETANIM_DIR \
        [--characters char1,char2,char3,char4] [--suffix _dab] [--frames 0,110,170,250] \
        [--out docs/vs_animateddrawings.png]

``AD_DIR/<character><suffix>/`` and ``SHEETANIM_DIR/<character><suffix>/`` each hold one
tool's output for that character: PNG frames in ``frames/`` (sheetanim's), else a GIF (the
transparent GIF AnimatedDrawings writes with ``OUTPUT_VIDEO_PATH: video.gif``), else an MP4.
Each tool's frames of a character are cropped to the box holding the figure in all the chosen
frames, laid on white and scaled to one cell height, so both tools' figures are seen at the same
size whatever their camera framing. ``benchmarks/peers/animateddrawings_run.py`` says how to
install AnimatedDrawings.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import imageio.v3 as iio
import numpy as np

CELL = 220
LABEL = 28
GAP = 12
TOOLS = ("AnimatedDrawings", "sheetanim")


def read_frames(folder: Path, indices: list[int]) -> list[np.ndarray]:
    """The frames ``indices`` of one tool's output folder, RGBA.

    Parameters
    ----------
    folder : Path
        Holds ``frames/*.png``, a ``*.gif`` or a ``*.mp4``.
    indices : list of int
        Frame numbers, from 0.

    Returns
    -------
    list of (h, w, 4) uint8
        One image a frame; an MP4's alpha is opaque.
    """
    pngs = sorted((folder / "frames").glob("*.png"))
    if pngs:
        return [_rgba(iio.imread(pngs[i])) for i in indices]
    gifs = sorted(folder.glob("*.gif"))
    if gifs:
        return [_rgba(iio.imread(gifs[0], index=i, plugin="pillow", mode="RGBA"))
                for i in indices]
    videos = sorted(folder.glob("*.mp4"))
    if not videos:
        raise SystemExit(f"{folder}: no frames/*.png, *.gif or *.mp4")
    capture = cv2.VideoCapture(str(videos[0]))
    out = []
    for i in indices:
        capture.set(cv2.CAP_PROP_POS_FRAMES, i)
        ok, bgr = capture.read()
        if not ok:
            raise SystemExit(f"{videos[0]}: no frame {i}")
        out.append(_rgba(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)))
    return out


def _rgba(image: np.ndarray) -> np.ndarray:
    if image.shape[2] == 4:
        return image
    return np.dstack([image, np.full(image.shape[:2], 255, np.uint8)])


def _figure_box(frames: list[np.ndarray]) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` holding every frame's figure: opaque and not white."""
    union = np.zeros(frames[0].shape[:2], bool)
    for frame in frames:
        union |= (frame[..., 3] > 16) & (frame[..., :3].min(axis=2) < 245)
    ys, xs = np.nonzero(union)
    if len(xs) == 0:
        return 0, 0, frames[0].shape[1], frames[0].shape[0]
    pad = 8
    return (max(xs.min() - pad, 0), max(ys.min() - pad, 0),
            min(xs.max() + pad + 1, union.shape[1]), min(ys.max() + pad + 1, union.shape[0]))


def cells(frames: list[np.ndarray]) -> list[np.ndarray]:
    """Each frame cropped to the figures' common box, on white, in a ``CELL`` square (RGB)."""
    x0, y0, x1, y1 = _figure_box(frames)
    scale = CELL / max(x1 - x0, y1 - y0)
    out = []
    for frame in frames:
        crop = frame[y0:y1, x0:x1].astype(np.float32)
        alpha = crop[..., 3:] / 255.0
        rgb = crop[..., :3] * alpha + 255.0 * (1.0 - alpha)
        size = (max(round((x1 - x0) * scale), 1), max(round((y1 - y0) * scale), 1))
        small = cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
        cell = np.full((CELL, CELL, 3), 255, np.uint8)
        top, left = (CELL - size[1]) // 2, (CELL - size[0]) // 2
        cell[top:top + size[1], left:left + size[0]] = np.clip(small, 0, 255).astype(np.uint8)
        out.append(cell)
    return out


def _text(canvas: np.ndarray, text: str, x: int, y: int, scale: float = 0.6) -> None:
    cv2.putText(canvas, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (20, 20, 20), 1,
                cv2.LINE_AA)


def compose(rows: dict[str, dict[str, list[np.ndarray]]], indices: list[int]) -> np.ndarray:
    """The grid: a row a character, the frames of AnimatedDrawings then those of sheetanim.

    Parameters
    ----------
    rows : dict
        ``{character: {tool: [cell (CELL, CELL, 3) uint8, ...]}}``, tools as in ``TOOLS``.
    indices : list of int
        The frame numbers, written under the header.

    Returns
    -------
    (h, w, 3) uint8
    """
    n = len(indices)
    side = 70
    block = n * CELL
    width = side + 2 * block + GAP
    height = 2 * LABEL + len(rows) * CELL
    canvas = np.full((height, width, 3), 255, np.uint8)
    for t, tool in enumerate(TOOLS):
        x = side + t * (block + GAP)
        _text(canvas, tool, x + block // 2 - 9 * len(tool) // 2, 20, 0.7)
        for k, index in enumerate(indices):
            _text(canvas, f"frame {index}", x + k * CELL + CELL // 2 - 36, LABEL + 20, 0.5)
    for r, (name, tools) in enumerate(rows.items()):
        y = 2 * LABEL + r * CELL
        _text(canvas, name, 6, y + CELL // 2)
        for t, tool in enumerate(TOOLS):
            for k, cell in enumerate(tools[tool]):
                x = side + t * (block + GAP) + k * CELL
                canvas[y:y + CELL, x:x + CELL] = cell
        canvas[y, side:] = 225  # a thin rule between the characters
    canvas[LABEL:, side + block + GAP // 2] = 120  # the rule between the tools
    return canvas


def main() -> int:
    """Read both tools' frames, compose the grid and write it."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("ad", type=Path, help="AnimatedDrawings' output folder")
    parser.add_argument("sheetanim", type=Path, help="sheetanim's output folder")
    parser.add_argument("--characters", default="char1,char2,char3,char4")
    parser.add_argument("--suffix", default="_dab", help="after the character's name")
    parser.add_argument("--frames", default="0,110,170,250", help="frame numbers, from 0")
    parser.add_argument("--out", type=Path, default=Path("docs/vs_animateddrawings.png"))
    args = parser.parse_args()
    indices = [int(i) for i in args.frames.split(",")]
    rows = {}
    for name in args.characters.split(","):
        rows[name] = {tool: cells(read_frames(folder / f"{name}{args.suffix}", indices))
                      for tool, folder in zip(TOOLS, (args.ad, args.sheetanim), strict=True)}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(args.out, compose(rows, indices), compress_level=9)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
