"""A frame's boundary curves redrawn with a captured stroke style (SheetAnim section 5.2).

The per-frame step of the animation: take one frame's geometry
(:mod:`sheetanim.render._frame_geometry`),
join its per-bone boundary curves where they continue each other (the silhouette of an arm runs
on into the shoulder's, so an animator's long stroke can too), synthesize every joined curve
with the style's strokes (:func:`sheetanim.strokes.synthesize_curves`) and draw the
result on a transparent layer.

The rigid fit of equation (3) has no scale, so frames must be drawn at the sheet's pixel scale:
:func:`sheet_scale_camera` gives an orthographic camera with the sheet camera's metres per
pixel.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render import FrameCurves, FrameGeometry
from sheetanim.strokes._raster import render_strokes
from sheetanim.strokes._stroke import Stroke, StrokeStyle
from sheetanim.strokes._synthesis import (
    sampled_boundaries,
    synthesis_tables,
    synthesize_curves,
)

JOIN_GAP_PX = 3.0
"""Curve ends closer than this (pixels) may be joined."""

JOIN_TURN_DEG = 50.0
"""Curves are joined only where the outline turns by less than this at the junction."""

MAX_PART_PX = 300.0
"""Longest boundary part one stroke replaces by default, pixels (the paper bounds parts by
the longest captured segment only; line art can hold 1000 px strokes, and a 300 px rigid copy
already misses a posed body by more than the fidelity tolerance)."""

_TANGENT_PX = 6.0  # length over which a curve end's direction is measured


def sheet_scale_camera(sheet_camera: Camera, center: np.ndarray, width: int, height: int, *,
                       azimuth_deg: float = 0.0, elevation_deg: float = 0.0) -> Camera:
    """An orthographic camera drawing the world at the sheet's pixel scale.

    Parameters
    ----------
    sheet_camera : Camera
        The sheet view's orthographic camera (``Registration.poses['front'].camera``).
    center : (3,) float64
        World point in the middle of the frame (e.g. the posed mesh's bounding-box centre).
    width, height : int
        Frame size, pixels.
    azimuth_deg, elevation_deg : float
        Viewpoint, as in :meth:`sheetanim.camera.Camera.orthographic_view`.
    """
    if not isinstance(sheet_camera, Camera) or not sheet_camera.is_orthographic:
        raise InputError("expected the sheet view's orthographic camera",
                         argument="sheet_camera")
    metres_per_px = 2.0 * sheet_camera.ymag / sheet_camera.height
    return Camera.orthographic_view(center, metres_per_px * height / 2.0, azimuth_deg,
                                    elevation_deg, width, height)


def _end_direction(points: np.ndarray, at_end: bool) -> np.ndarray:
    """Unit direction of travel at one end of a polyline (over about ``_TANGENT_PX``)."""
    p = points[::-1] if not at_end else points
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    back = np.cumsum(step[::-1])
    k = min(int(np.searchsorted(back, _TANGENT_PX)) + 1, len(p) - 1)
    d = p[-1] - p[-1 - k]
    d = d if at_end else -d
    return d / max(float(np.linalg.norm(d)), 1e-12)


def joined_curves(curves: FrameCurves | Iterable, *, gap_px: float = JOIN_GAP_PX,
                  max_turn_deg: float = JOIN_TURN_DEG) -> list[tuple[np.ndarray, bool]]:
    """Open curves chained end to start where one continues the other.

    Every bone's boundary is traced with its region on the same side, so where the outline
    passes from one bone to the next the first curve ends where the second starts. Ends are
    paired greedily, closest first, when they lie within ``gap_px`` and the outline turns by
    less than ``max_turn_deg`` there; a chain that comes back to its start is closed. Hand
    written: no library chains polylines by their ends.

    Parameters
    ----------
    curves : FrameCurves, or iterable of BoneCurve or of ``(points (n, 2), closed)``
    gap_px, max_turn_deg : float

    Returns
    -------
    list of ``(points (n, 2) float64, closed)``
        Closed input curves as they are, then the chains, longest first.
    """
    if not (np.isfinite(gap_px) and gap_px >= 0):
        raise InputError(f"expected a gap >= 0, got {gap_px!r}", argument="gap_px")
    items = []
    for n, curve in enumerate(curves):
        if hasattr(curve, "points"):
            points, closed = curve.points, curve.closed
        else:
            try:
                points, closed = curve
            except (TypeError, ValueError) as error:
                raise InputError(f"curve {n}: expected a BoneCurve or (points, closed)",
                                 argument="curves") from error
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1:] != (2,) or not np.all(np.isfinite(points)):
            raise InputError(f"curve {n}: expected finite (n, 2) points", argument="curves")
        if len(points) >= 2:
            items.append((points, bool(closed)))
    out = [(p, True) for p, c in items if c]
    opened = [p for p, c in items if not c]
    if not opened:
        return out
    starts = np.array([p[0] for p in opened])
    ends = np.array([p[-1] for p in opened])
    gaps = np.linalg.norm(ends[:, None, :] - starts[None, :, :], axis=2)
    cos_limit = np.cos(np.radians(max_turn_deg))
    out_dir = np.array([_end_direction(p, True) for p in opened])
    in_dir = np.array([_end_direction(p, False) for p in opened])
    straight = out_dir @ in_dir.T >= cos_limit
    candidates = np.argwhere((gaps <= gap_px) & straight)
    following = np.full(len(opened), -1)
    preceding = np.full(len(opened), -1)
    for a, b in sorted(candidates.tolist(), key=lambda ab: gaps[ab[0], ab[1]]):
        if following[a] < 0 and preceding[b] < 0:
            following[a], preceding[b] = b, a
    seen = np.zeros(len(opened), dtype=bool)
    chains = []
    # Chains with a first curve, then whatever is left: cycles.
    for first in [k for k in range(len(opened)) if preceding[k] < 0] + list(range(len(opened))):
        if seen[first]:
            continue
        order, k = [], first
        while k >= 0 and not seen[k]:
            seen[k] = True
            order.append(k)
            k = following[k]
        closed = k == first
        chains.append((np.vstack([opened[k] for k in order]), bool(closed)))
    chains.sort(key=lambda pc: -len(pc[0]))
    return out + chains


def frame_strokes(geometry: FrameGeometry | FrameCurves, style: StrokeStyle, *,
                  join: bool = True, max_part_px: float | None = MAX_PART_PX,
                  **options) -> tuple[Stroke, ...]:
    """Strokes drawing one frame's boundary curves in ``style``.

    Parameters
    ----------
    geometry : FrameGeometry or FrameCurves
        The frame, drawn at the style's pixel scale (:func:`sheet_scale_camera`).
    style : StrokeStyle
        Strokes captured on the sheet (:func:`sheetanim.strokes.bundled_style`).
    join : bool
        Chain curves that continue each other first (:func:`joined_curves`).
    max_part_px : float or None
        Longest part, pixels (``max_window`` in samples of ``style.spacing``); None bounds
        parts by the longest captured segment only.
    **options
        Passed to :func:`sheetanim.strokes.synthesize_curves` (``break_penalty``,
        ``push_weight_boundary``, ``smoothing``, ``max_window``, ``workers``).

    Returns
    -------
    tuple of Stroke
        In curve order, then along each curve.
    """
    curves = geometry.curves if isinstance(geometry, FrameGeometry) else geometry
    if not isinstance(curves, FrameCurves):
        raise InputError(f"expected FrameGeometry or FrameCurves, got "
                         f"{type(geometry).__name__}", argument="geometry")
    if not isinstance(style, StrokeStyle):
        raise InputError(f"expected a StrokeStyle, got {type(style).__name__}",
                         argument="style")
    if max_part_px is not None and "max_window" not in options:
        if not (np.isfinite(max_part_px) and max_part_px > 0):
            raise InputError(f"expected a positive length, got {max_part_px!r}",
                             argument="max_part_px")
        lmin = synthesis_tables(style).overlap + 1
        options["max_window"] = max(int(round(max_part_px / style.spacing)), lmin, 3)
    pieces = joined_curves(curves) if join else [(c.points, c.closed) for c in curves]
    return synthesize_curves(sampled_boundaries(pieces, style), style, **options)


def render_frame_strokes(strokes, size: tuple[int, int], *, scale: float = 1.0,
                         background: np.ndarray | None = None, **raster_options) -> np.ndarray:
    """The strokes on a transparent RGBA layer, or composited over ``background``.

    Parameters
    ----------
    strokes : sequence of Stroke
    size : (2,) int
        (width, height) of the frame the strokes were made in.
    scale : float
        Output pixels per frame pixel.
    background : (H, W, 3) or (H, W, 4) uint8, optional
        Output-sized image the layer is laid over (opaque result).
    **raster_options
        Passed to :func:`sheetanim.strokes.render_strokes`.

    Returns
    -------
    (H, W, 4) uint8
        RGBA, straight alpha.
    """
    layer = render_strokes(strokes, size, scale=scale, **raster_options)
    if background is None:
        return layer
    back = np.asarray(background)
    if back.dtype != np.uint8 or back.ndim != 3 or back.shape[:2] != layer.shape[:2] \
            or back.shape[2] not in (3, 4):
        raise InputError(f"expected a {layer.shape[1]}x{layer.shape[0]} RGB(A) uint8 image, "
                         f"got {back.shape} {back.dtype}", argument="background")
    alpha = layer[..., 3:4].astype(np.float32) / 255.0
    rgb = layer[..., :3] * alpha + back[..., :3] * (1.0 - alpha)
    return np.concatenate([np.rint(rgb).astype(np.uint8),
                           np.full(layer.shape[:2] + (1,), 255, np.uint8)], axis=2)
