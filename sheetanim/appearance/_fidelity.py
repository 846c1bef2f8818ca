"""How closely a frame reproduces the drawing it was made from (the round trip).

A frame rendered in a sheet view's own pose and camera (:func:`sheetanim.animation.
sheet_pose_job`) lies over the drawn view pixel for pixel; held over the drawing it shows
what registration, colour projection and stroke synthesis lost:

* **silhouette IoU** of the frame's covered pixels (alpha at least half) against the view's
  mask;
* **line recall**: share of the drawing's line pixels with a frame line pixel within one line
  width, and **line precision**, the reverse. Lines are found in both images by one detector
  (:func:`sheetanim.appearance.line_mask` at the drawing's own line width), so a frame drawn
  in the sheet's pen scores as that pen; **interior** recall and precision count only the
  lines well inside the outline (eyes, a collar, stripes);
* **colour share**: share of the drawing's fill pixels (inside the mask, off its lines) whose
  colour in the frame's colour layer is within CIE76 Delta E :data:`COLOUR_DELTA_E` (OpenCV's
  Lab) of the drawing's; for a frame in another pose, which has no drawing to be held
  against, the **palette share** (:func:`palette_share`): its fill pixels within that
  difference of some drawn fill colour (a blurred fill boundary shows as colours nobody drew).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import cv2
import numpy as np

from sheetanim.appearance._colour import _rgb_over_white, line_mask, line_width_px
from sheetanim.errors import InputError

#: Largest CIE76 colour difference at which a fill pixel counts as reproduced (about what
#: tells two flat fills apart at a glance).
COLOUR_DELTA_E = 10.0
#: Lines farther than this many line widths inside the drawn outline are interior lines.
INTERIOR_WIDTHS = 2.0


@dataclass(frozen=True)
class RoundTripFidelity:
    """One frame against the drawing it should reproduce.

    Parameters
    ----------
    iou : float
        Silhouette intersection over union.
    line_recall, line_precision : float
        Drawn line pixels near a frame line; frame line pixels near a drawn line (1.0 when
        the image has no line pixels at all).
    colour_share : float
        Drawn fill pixels whose frame colour is within :data:`COLOUR_DELTA_E`.
    line_width_px : int
        The drawing's line width, the detector's closing and the lines' tolerance.
    interior_recall, interior_precision : float
        The same for the lines inside the figure only, farther than
        :data:`INTERIOR_WIDTHS` line widths from the drawn outline (eyes, a collar, stripes:
        the lines the outline's synthesis does not draw).
    """

    iou: float
    line_recall: float
    line_precision: float
    colour_share: float
    line_width_px: int
    interior_recall: float = 1.0
    interior_precision: float = 1.0

    def to_record(self) -> dict[str, float]:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def _rgb(image: np.ndarray, argument: str) -> np.ndarray:
    try:
        return _rgb_over_white(np.asarray(image))
    except InputError as exc:
        raise InputError(str(exc), argument=argument) from exc


def silhouette_iou(drawn: np.ndarray, ours: np.ndarray) -> float:
    """Intersection over union of two (H, W) bool masks (1.0 when both are empty)."""
    drawn, ours = np.asarray(drawn, bool), np.asarray(ours, bool)
    if drawn.shape != ours.shape:
        raise InputError(f"expected masks of one shape, got {drawn.shape} and {ours.shape}",
                         argument="mask")
    union = np.count_nonzero(drawn | ours)
    return float(np.count_nonzero(drawn & ours) / union) if union else 1.0


def near_share(lines: np.ndarray, others: np.ndarray, tolerance_px: float) -> float:
    """Share of ``lines`` pixels within ``tolerance_px`` of an ``others`` pixel.

    Both (H, W) bool; 1.0 when ``lines`` is empty, 0.0 when only ``others`` is.
    """
    lines, others = np.asarray(lines, bool), np.asarray(others, bool)
    if not lines.any():
        return 1.0
    if not others.any():
        return 0.0
    distance = cv2.distanceTransform((~others).astype(np.uint8), cv2.DIST_L2, 5)
    return float(np.count_nonzero(distance[lines] <= tolerance_px) / np.count_nonzero(lines))


def colour_agreement(drawing: np.ndarray, ours: np.ndarray) -> np.ndarray:
    """(H, W) float32: CIE76 Delta E between two RGB(A) uint8 images (alpha over white)."""
    a, b = _rgb(drawing, "drawing"), _rgb(ours, "frame")
    if a.shape != b.shape:
        raise InputError(f"expected images of one size, got {a.shape} and {b.shape}",
                         argument="frame")
    lab = [_lab(x).reshape(x.shape) for x in (a, b)]
    return np.linalg.norm(lab[0] - lab[1], axis=2)


def round_trip_fidelity(drawing: np.ndarray, mask: np.ndarray, frame: np.ndarray,
                        colour: np.ndarray | None = None) -> RoundTripFidelity:
    """Measure a sheet-pose frame against the drawn view.

    Parameters
    ----------
    drawing : (H, W, 3|4) uint8
        The view's box of the sheet.
    mask : (H, W) bool
        The view's traced silhouette.
    frame : (H, W, 4) uint8
        The frame's composite (straight RGBA); alpha >= 128 is its silhouette, its lines
        are found as the drawing's are.
    colour : (H, W, 4) uint8, optional
        The frame's colour layer; default the composite.

    Returns
    -------
    RoundTripFidelity
    """
    drawn_rgb = _rgb(drawing, "drawing")
    frame = np.asarray(frame)
    mask = np.asarray(mask, bool)
    if frame.shape != (*drawn_rgb.shape[:2], 4) or mask.shape != drawn_rgb.shape[:2]:
        raise InputError(f"expected an {drawn_rgb.shape[:2]} mask and RGBA frame, got "
                         f"{mask.shape} and {frame.shape}", argument="frame")
    drawn_lines, frame_lines, ours, width = _line_masks(drawn_rgb, mask, frame)
    fill = mask & ~drawn_lines
    delta = colour_agreement(drawn_rgb, frame if colour is None else colour)
    share = float(np.count_nonzero(delta[fill] <= COLOUR_DELTA_E) / max(fill.sum(), 1))
    depth = cv2.distanceTransform(np.pad(mask, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    inner = depth > INTERIOR_WIDTHS * width
    return RoundTripFidelity(silhouette_iou(mask, ours),
                             near_share(drawn_lines, frame_lines, width),
                             near_share(frame_lines, drawn_lines, width), share, int(width),
                             near_share(drawn_lines & inner, frame_lines, width),
                             near_share(frame_lines & inner, drawn_lines, width))


def _line_masks(drawn_rgb: np.ndarray, mask: np.ndarray, frame: np.ndarray):
    """The drawing's and the frame's line pixels, the frame's silhouette, the line width.

    One detector for both images, at the drawing's own line width.
    """
    height = float(np.ptp(np.flatnonzero(mask.any(axis=1)))) + 1.0 if mask.any() else 1.0
    width = line_width_px(drawn_rgb, height, mask)
    ours = frame[..., 3] >= 128  # covered by at least half: antialiased rims are not
    drawn_lines = line_mask(drawn_rgb, height, width_px=width) & mask
    return drawn_lines, line_mask(frame, height, width_px=width) & ours, ours, width


def fidelity_picture(drawing: np.ndarray, mask: np.ndarray, frame: np.ndarray,
                     colour: np.ndarray | None = None) -> np.ndarray:
    """(H, 3W, 3) uint8: drawing | frame | where they differ, for looking at a round trip.

    The difference: grey where both silhouettes are, red the frame's only, blue the
    drawing's only; yellow fill pixels off by more than :data:`COLOUR_DELTA_E`; magenta
    drawn lines no frame line covers, orange frame lines on no drawn line. Arguments as in
    :func:`round_trip_fidelity`.
    """
    rgb = _rgb(drawing, "drawing")
    mask = np.asarray(mask, bool)
    frame = np.asarray(frame)
    drawn_lines, frame_lines, ours, width = _line_masks(rgb, mask, frame)
    diff = np.full(rgb.shape, 255, np.uint8)
    diff[mask & ours] = (200, 200, 200)
    diff[ours & ~mask] = (230, 40, 40)
    diff[mask & ~ours] = (40, 80, 230)
    off = colour_agreement(rgb, frame if colour is None else colour) > COLOUR_DELTA_E
    diff[mask & ~drawn_lines & off] = (240, 210, 0)
    for lines, others, paint in ((frame_lines, drawn_lines, (255, 140, 0)),
                                 (drawn_lines, frame_lines, (220, 0, 220))):
        far = cv2.distanceTransform((~others).astype(np.uint8), cv2.DIST_L2, 5) > width
        diff[lines & far] = paint
    return np.hstack([rgb, _rgb(frame, "frame"), diff])


def palette_share(drawing: np.ndarray, mask: np.ndarray, colour: np.ndarray,
                  samples: int = 4096) -> float:
    """Share of a frame's fill pixels within :data:`COLOUR_DELTA_E` of a drawn fill colour.

    A measure for frames with no drawing to hold them against (a turned pose), where
    blurred fill boundaries show as in-between colours nobody drew.

    Parameters
    ----------
    drawing : (H, W, 3|4) uint8
        The view's box of the sheet.
    mask : (H, W) bool
        Its traced silhouette.
    colour : (h, w, 4) uint8
        Any frame's colour layer (straight RGBA; alpha >= 128 is counted).
    samples : int
        Drawn fill pixels kept as the palette (evenly spread; drawn colours repeat a lot).
    """
    from scipy.spatial import cKDTree

    drawn_rgb = _rgb(drawing, "drawing")
    mask = np.asarray(mask, bool)
    if mask.shape != drawn_rgb.shape[:2]:
        raise InputError(f"expected an {drawn_rgb.shape[:2]} mask, got {mask.shape}",
                         argument="mask")
    height = float(np.ptp(np.flatnonzero(mask.any(axis=1)))) + 1.0 if mask.any() else 1.0
    width = line_width_px(drawn_rgb, height, mask)
    fill = mask & ~line_mask(drawn_rgb, height, width_px=width)
    colour = np.asarray(colour)
    shown = colour[..., 3] >= 128
    if not fill.any() or not shown.any():
        return 0.0
    palette = _lab(drawn_rgb[fill])
    palette = palette[np.linspace(0, len(palette) - 1, min(samples, len(palette))).astype(int)]
    distance, _ = cKDTree(palette).query(_lab(colour[..., :3][shown]), k=1)
    return float(np.count_nonzero(distance <= COLOUR_DELTA_E) / len(distance))


def _lab(rgb: np.ndarray) -> np.ndarray:
    """(N, 3) float32 CIE Lab of (N, 3) uint8 RGB."""
    pixels = np.asarray(rgb, np.float32).reshape(1, -1, 3) / 255.0
    return cv2.cvtColor(pixels, cv2.COLOR_RGB2Lab).reshape(-1, 3)
