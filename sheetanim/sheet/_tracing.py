"""Tracing a drawn character's views on a model sheet: masks and closed outer contours.

The pipeline, all OpenCV:

1. **Ink.** The sheet is composited over white (alpha < 128 is background). Ink is whatever is
   darker or more saturated than its surroundings: an adaptive mean threshold on the darkest
   channel (so yellow crayon counts as much as pencil), with a window a fifth of the image, so
   the uneven light of a photographed page does not count.
2. **Figures.** Ink is gap-closed (morphological closing with a kernel scaled to the
   figure's size), its holes filled (flood fill from the border), and the
   components large enough to be a character are the figures; specks and text are too small.
3. **Views.** One figure is a front view; two figures separated by a run of empty columns are
   the front (left) and side (right) views, the sheet split at the middle of the gap. User
   boxes override the split.
4. **Outline.** Per view: the largest filled component is the character, grown by
   EDGE_GROWTH of its height to the lines' outer edge; its outer boundary
   (``cv2.findContours``, every pixel) lightly smoothed is the contour.

Gap closing keeps only the closing's additions that border a region they enclose (a bridge
across a gap), not those filling concave corners open to the outside (between the legs).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter1d

from sheetanim.errors import InputError
from sheetanim.sheet._views import VIEW_NAMES, SheetView

#: A figure's filled area and height, relative to the largest figure's, below which a
#: component is a speck, a label or a stray mark rather than a character.
FIGURE_MIN_AREA = 0.12
FIGURE_MIN_HEIGHT = 0.35
#: A figure must also span this fraction of its box's height (smaller marks are specks).
FIGURE_MIN_BOX_HEIGHT = 0.04
#: Gap-closing kernel, relative to the figure's height.
CLOSING_KERNEL = 0.02
#: How far the traced region grows to reach the lines' outer edge, relative to the figure's
#: height: at least 1 px, at most EDGE_GROWTH_MAX_PX (antialiasing and blur stay a few pixels
#: wide on big sheets).
EDGE_GROWTH = 0.004
EDGE_GROWTH_MAX_PX = 2
#: The contour's smoothing, pixels (Gaussian sigma along the curve).
CONTOUR_SMOOTHING_PX = 1.0


def trace_views(image: np.ndarray, *, boxes: Mapping[str, Sequence[int]] | None = None,
                views: Sequence[str] | None = None,
                source: str | None = None) -> dict[str, SheetView]:
    """Find the character's views on a model sheet and trace each one's mask and contour.

    Parameters
    ----------
    image : (H, W, 4) uint8
        RGBA sheet (see :func:`sheetanim.io.sheet_image.read_sheet_image`); (H, W, 3) RGB and
        (H, W) grey are accepted too.
    boxes : mapping of view name to (4,) int, optional
        ``(x0, y0, x1, y1)`` (x1, y1 exclusive) per view, overriding the automatic split. Must
        name exactly the views traced.
    views : sequence of str, optional
        The views the image holds, in left-to-right order: ``('front',)``, ``('side',)`` or
        ``('front', 'side')``. By default as many as figures are found (one: front; two: front
        on the left, side on the right).
    source : str, optional
        File the image came from; named in errors and kept in each view.

    Returns
    -------
    dict of str to SheetView
        Keyed by view name.

    Raises
    ------
    InputError
        Nothing drawn, two characters where one view was expected, more than two figures,
        line art with no closed outline, or bad boxes.
    """
    rgba = _as_rgba(image, source)
    height, width = rgba.shape[:2]
    ink = ink_mask(rgba)
    if boxes is not None:
        names = tuple(views) if views is not None else tuple(boxes)
        _check_view_names(names, source)
        if set(boxes) != set(names):
            raise InputError(f"expected a box for each of the views {list(names)}, got boxes "
                             f"for {sorted(boxes)}", argument="boxes", path=source)
        view_boxes = {name: _checked_box(boxes[name], name, width, height, source)
                      for name in names}
        whole = None
    else:
        names = None if views is None else tuple(views)
        if names is not None:
            _check_view_names(names, source)
        whole = _filled_components(ink)
        view_boxes = _split_views(whole[2], height, width, names, source)
    out = {}
    for name, box in view_boxes.items():
        x0, y0, x1, y1 = box
        # A view boxed as the whole image has the whole image's components: not traced twice.
        same = whole if box == (0, 0, width, height) else None
        mask = _trace_outline(ink[y0:y1, x0:x1], name, source, same)
        contour = _outer_contour(mask) + np.array([x0, y0], np.float64)
        out[name] = SheetView(name=name, image_size=(width, height), box=box, mask=mask,
                              contour=contour, source=source)
    return out


def ink_mask(image: np.ndarray) -> np.ndarray:
    """Pixels that are drawn: darker or more saturated than the page around them.

    Parameters
    ----------
    image : (H, W, 4) uint8
        RGBA; alpha < 128 counts as background.

    Returns
    -------
    (H, W) bool
    """
    rgba = _as_rgba(image, None)
    # The darkest channel sees both dark ink and saturated colour on a light page. Compositing
    # over white commutes with taking it, so only one channel is blended.
    darkest = np.minimum(np.minimum(rgba[..., 0], rgba[..., 1]), rgba[..., 2])
    alpha = rgba[..., 3]
    if (alpha < 255).any():
        a = np.where(alpha < 128, 0.0, alpha / 255.0).astype(np.float32)
        darkest = np.rint(darkest * a + 255.0 * (1.0 - a)).astype(np.uint8)
    height, width = darkest.shape
    window = max(15, int(0.2 * min(height, width)) | 1)
    # Adaptive mean: a pixel is ink when it is this much darker than its window's mean, which
    # follows the shading of a photographed page.
    offset = 8
    ink = cv2.adaptiveThreshold(darkest, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV,
                                window, offset) > 0
    return ink


def _as_rgba(image: np.ndarray, source: str | None) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8:
        raise InputError(f"expected a uint8 image, got {image.dtype}", argument="image",
                         path=source)
    if image.ndim == 2:
        image = np.stack([image, image, image, np.full_like(image, 255)], axis=-1)
    elif image.ndim == 3 and image.shape[2] == 3:
        image = np.concatenate([image, np.full_like(image[..., :1], 255)], axis=-1)
    if image.ndim != 3 or image.shape[2] != 4 or min(image.shape[:2]) < 8:
        raise InputError(f"expected an (H, W, 4) RGBA image at least 8 px a side, got "
                         f"{image.shape}", argument="image", path=source)
    return image


def _check_view_names(names: tuple[str, ...], source: str | None) -> None:
    if not names or len(names) > 2 or len(set(names)) != len(names) or any(
            n not in VIEW_NAMES for n in names):
        raise InputError(f"expected views ('front',), ('side',) or ('front', 'side'), got "
                         f"{names}", argument="views", path=source)


def _checked_box(box: Sequence[int], name: str, width: int, height: int,
                 source: str | None) -> tuple[int, int, int, int]:
    values = np.asarray(box)
    if values.shape != (4,) or not np.all(np.isfinite(values)):
        raise InputError(f"expected (x0, y0, x1, y1), got {box!r}", argument=f"boxes[{name}]",
                         path=source)
    x0, y0, x1, y1 = (int(round(float(v))) for v in values)
    if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height) or min(x1 - x0, y1 - y0) < 8:
        raise InputError(f"expected a box of at least 8x8 px inside the {width}x{height} image, "
                         f"got {[x0, y0, x1, y1]}", argument=f"boxes[{name}]", path=source)
    return x0, y0, x1, y1


def _closing_kernel_px(ink: np.ndarray) -> int:
    """Closing kernel size: CLOSING_KERNEL of the ink's height, so gaps scale with the figure.

    (Stroke width is no guide: colour fills and crayon hatching read as very wide strokes.)
    """
    rows = np.flatnonzero(ink.any(axis=1))
    extent = float(rows[-1] - rows[0] + 1) if rows.size else 1.0
    size = max(CLOSING_KERNEL * extent, 3.0)
    return int(min(size, 0.05 * extent + 3)) | 1


def _filled_components(ink: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gap-closed, hole-filled ink: (filled bool, labels int32, stats (n, 5)) of components.

    Label 0 is the background; stats rows are ``cv2.CC_STAT_*`` (left, top, width, height,
    area).
    """
    filled = _fill_holes(_close_gaps(ink))
    _, labels, stats, _ = cv2.connectedComponentsWithStats(filled.astype(np.uint8),
                                                               connectivity=8)
    return filled, labels, stats


def _close_gaps(ink: np.ndarray) -> np.ndarray:
    """Ink plus the bridges morphological closing puts across gaps in the line art.

    Closing also fills concave corners between separate strokes (between the legs, under the
    arms). Only the closing's additions that touch a region they enclose are kept, so
    concavities open to the outside stay open. (Hand-written: a reconstruction step OpenCV
    does not offer as one call.)
    """
    radius = _closing_kernel_px(ink) / 2.0
    # Closing by a disc as two distance transforms: linear time whatever the radius, where
    # cv2.morphologyEx with a large elliptic kernel is not.
    dilated = cv2.distanceTransform((~ink).astype(np.uint8), cv2.DIST_L2, 5) <= radius
    closed = cv2.distanceTransform(dilated.astype(np.uint8), cv2.DIST_L2, 5) > radius
    enclosed = _fill_holes(closed) & ~closed
    added = closed & ~ink
    if not added.any() or not enclosed.any():
        return ink.copy()
    count, labels = cv2.connectedComponents(added.astype(np.uint8), connectivity=8)
    # An addition bridges a gap when it borders an enclosed region.
    near_enclosed = cv2.dilate(enclosed.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    keep = np.zeros(count, bool)
    keep[np.unique(labels[added & near_enclosed])] = True
    keep[0] = False
    return ink | keep[labels]


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    """``mask`` with every region not reachable from the border filled in."""
    height, width = mask.shape
    padded = np.zeros((height + 2, width + 2), np.uint8)
    padded[1:-1, 1:-1] = mask
    flood = np.zeros((height + 4, width + 4), np.uint8)
    cv2.floodFill(padded, flood, (0, 0), 2)
    return padded[1:-1, 1:-1] != 2


def _figures(stats: np.ndarray, box_height: int) -> np.ndarray:
    """Labels of the components big enough to be a character, largest first."""
    if len(stats) <= 1:
        return np.zeros(0, np.int64)
    area = stats[1:, cv2.CC_STAT_AREA].astype(np.float64)
    tall = stats[1:, cv2.CC_STAT_HEIGHT].astype(np.float64)
    biggest = int(np.argmax(area))
    is_figure = ((area >= FIGURE_MIN_AREA * area[biggest])
                 & (tall >= FIGURE_MIN_HEIGHT * tall[biggest])
                 & (tall >= FIGURE_MIN_BOX_HEIGHT * box_height)
                 & (area >= 64))
    labels = np.flatnonzero(is_figure) + 1
    return labels[np.argsort(-area[labels - 1])]


def _split_views(stats: np.ndarray, height: int, width: int, names: tuple[str, ...] | None,
                 source: str | None) -> dict[str, tuple[int, int, int, int]]:
    """Each view's box, from the sheet's filled components' stats (see _filled_components)."""
    figures = _figures(stats, height)
    if figures.size == 0:
        raise InputError("nothing drawn on the sheet: expected a character drawn in dark or "
                         "coloured lines on a light background", path=source)
    wanted = len(names) if names is not None else min(figures.size, 2)
    if figures.size > 2:
        raise InputError(f"found {figures.size} figures: expected a front view, or a front and "
                         f"a side view next to each other (give --box-front/--box-side or "
                         f"crop the sheet)", path=source)
    if figures.size != wanted:
        if wanted == 1:
            raise InputError("found two characters in one view: expected one figure (give a "
                             "box per view, or a sheet with the front and side views)",
                             path=source)
        raise InputError(f"found {figures.size} figure: expected {wanted}, the front and side "
                         f"views next to each other", path=source)
    if wanted == 1:
        return {(names or ("front",))[0]: (0, 0, width, height)}
    spans = sorted((int(stats[f, cv2.CC_STAT_LEFT]),
                    int(stats[f, cv2.CC_STAT_LEFT] + stats[f, cv2.CC_STAT_WIDTH]))
                   for f in figures)
    (_, left_end), (right_start, _) = spans
    if right_start <= left_end:
        raise InputError("found two figures that overlap left to right: expected the front "
                         "and side views next to each other with empty columns between them "
                         "(give --box-front/--box-side)", path=source)
    split = (left_end + right_start) // 2
    left, right = names or ("front", "side")
    return {left: (0, 0, split, height), right: (split, 0, width, height)}


def _trace_outline(ink: np.ndarray, name: str, source: str | None,
                   components: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
                   ) -> np.ndarray:
    """The view's character mask: the largest filled component in the box.

    ``components``: :func:`_filled_components` of ``ink`` where already computed.
    """
    _filled, labels, stats = _filled_components(ink) if components is None else components
    figures = _figures(stats, ink.shape[0])
    if figures.size == 0:
        raise InputError(f"nothing drawn in the {name} view: expected a character drawn in "
                         f"dark or coloured lines on a light background", path=source)
    if figures.size > 1:
        raise InputError(f"found {figures.size} characters in the {name} view: expected one "
                         f"figure per view (give a box per view)", path=source)
    label = int(figures[0])
    mask = labels == label
    _x, _y, w, h, area = (int(v) for v in stats[label])
    enclosed = int((mask & ~ink).sum())
    # A closed outline encloses paper; an open stroke (an arc, a scribble) covers a sliver of
    # its bounding box and encloses next to nothing even after gap closing.
    if area < 0.1 * w * h and enclosed < 0.05 * area:
        raise InputError(f"the {name} view's line art has no closed outline (it encloses "
                         f"{enclosed} px of paper): expected the character's outline drawn "
                         f"as a closed line", path=source)
    # The threshold keeps the strokes' dark core; their visible edge (antialiasing, photo blur,
    # pencil grain) lies a pixel or two further out. Growing by EDGE_GROWTH of the figure's
    # height puts the outline there, as hand-checked masks of drawings do.
    radius = min(max(1, int(round(EDGE_GROWTH * h))), EDGE_GROWTH_MAX_PX)
    grow = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return _fill_holes(cv2.dilate(mask.astype(np.uint8), grow) > 0)


def _outer_contour(mask: np.ndarray) -> np.ndarray:
    """(n, 2) float64 outer boundary of ``mask`` at pixel centres, counter-clockwise on screen."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    points = max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64) + 0.5
    if len(points) >= 8:
        points = gaussian_filter1d(points, CONTOUR_SMOOTHING_PX, axis=0, mode="wrap")
    x, y = points[:, 0], points[:, 1]
    # Shoelace area in y-down pixels: negative means counter-clockwise as seen on screen.
    signed = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return points if signed < 0 else points[::-1].copy()
