"""The drawing's own interior lines, carried on the surface (eyes, hairline, collar, stripes).

A sheet's outline is re-drawn in every frame by stroke synthesis along the frame's curves;
the lines drawn *inside* the figure are not outline and synthesis never draws them. They are
carried as details (:mod:`sheetanim.appearance._details`), in the drawing's own width and
colour:

1. **Found.** The ink the texture takes out of each view's fills
   (:func:`~sheetanim.appearance._colour.view_lines`, solid dark shapes such as an eye
   included) is vectorised as the ``line_art`` style is
   (:func:`sheetanim.strokes.style_strokes`: the ink's centre lines with their width and
   colour); flecks of grain are dropped. The stretches within the outline's band (the drawn
   outline, a line width inside the view's mask) are outline, and so are those along an
   occluding contour of the view's registered pose (an arm drawn in front of the body):
   synthesis draws both in every frame.
   What is left, cut into runs, is the view's interior lines.
2. **Bound.** Each run is bound to the surface under it in its view's registered pose
   (:func:`~sheetanim.appearance.bind_details_to_surface`).
3. **One view each.** A line seen in two views (a stripe round the arm in the front and the
   side) would be drawn twice: every bound sample is kept only from the view that sees its
   surface most squarely among the views that see it (the front preferred by
   :data:`FRONT_MARGIN_DEG`), as the texture takes the surface's colour
   (:mod:`sheetanim.appearance._texture`).

Per frame, :func:`~sheetanim.appearance.place_details` moves the samples with their faces and
hides those behind the frame's surface or on faces turned away, splitting strokes there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import cv2
import numpy as np
from scipy.spatial import cKDTree

from sheetanim.appearance._colour import (
    _rgb_over_white,
    towards_camera,
    view_lines,
    visible_points,
)
from sheetanim.appearance._details import BoundDetails, bind_details_to_surface
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.registration import ViewPose
from sheetanim.render import OCCLUDING, FrameRenderer, extract_bone_curves, skin
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import SheetView
from sheetanim.strokes import Stroke, coverage, line_ink_mask, style_strokes

#: Least band (pixels) either side of an outline's or contour's centre that counts as it.
OUTLINE_REACH_PX = 2.5
#: A drawn line this close to an occluding contour of the registered pose, as a share of the
#: figure's height, and running along it (:data:`CONTOUR_ALONG_COS`) is that contour.
CONTOUR_ALONG_SHARE = 0.03
#: Least absolute cosine between a drawn line's and a contour's tangents that runs along it.
CONTOUR_ALONG_COS = 0.8
#: Pieces cut from a longer line shorter than this many of its widths are crumbs.
CRUMB_WIDTHS = 2.0
#: A line the front view sees is taken from it unless another view sees its surface more
#: squarely by more than this many degrees: the front's lines are the drawing's main ones, and
#: a side view's face is registered less surely (its eye lands on the cheek).
FRONT_MARGIN_DEG = 20.0
#: Ink shapes at least this wide (pixels) are solid shapes (an eye), not lines.
SOLID_INK_PX = 9
#: Solid shapes are ink when no channel is brighter than this (a dark orange is crayon).
SOLID_INK_VALUE = 90
#: A view is a line drawing, whose inner lines are carried, when its lines run within
#: INKED_OUTLINE_PX of at least this share of its outline's centre line (the test by which
#: ``sheetanim.animation`` draws a sheet with its own lines).
INKED_OUTLINE_SHARE = 0.65
INKED_OUTLINE_PX = 3.0
#: A short stroke (under :data:`CRUMB_WIDTHS` of its width) inked thinner than this share of
#: the lines' width is grain, not a dot (an eye is inked as boldly as the lines).
CRUMB_BOLDNESS = 0.75
#: Samples drawn farther than this (pixels of their view) off the registered mesh are dropped.
OFF_SURFACE_PX = 4.0
#: How far behind another view's visible surface a sample still counts as seen by it, metres.
SEEN_DEPTH_M = 0.01


def line_width(strokes: Sequence[Stroke]) -> float:
    """The strokes' typical width, pixels: their median width weighed by length (0 if none)."""
    if not strokes:
        return 0.0
    widths = np.array([s.width for s in strokes])
    lengths = np.array([max(s.length, 1.0) for s in strokes])
    order = np.argsort(widths)
    cumulative = np.cumsum(lengths[order])
    return float(widths[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def _runs(stroke: Stroke, keep: np.ndarray, min_length_px: float = 0.0) -> list[Stroke]:
    """The stroke's runs of kept samples (``keep`` (n,) bool) as strokes of two samples or more.

    A stroke kept whole stays whole, so a dot (an eye) of a few samples survives; a piece
    cut from a longer line shorter than ``min_length_px`` is a crumb and is dropped.
    """
    if keep.all():
        return [stroke]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.view(np.int8), [0]])))
    out = []
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        piece = stroke.points[a:b]
        if b - a >= 2 and np.linalg.norm(np.diff(piece, axis=0), axis=1).sum() >= min_length_px:
            out.append(Stroke(piece, stroke.pressure[a:b], stroke.width, stroke.colour))
    return out


def _inside_distance(view: SheetView) -> tuple[np.ndarray, np.ndarray]:
    """(h, w) float32 distance of each box pixel inside the mask to its edge; box origin (2,)."""
    mask = np.pad(np.asarray(view.mask, np.uint8), 1)
    dist = cv2.distanceTransform(mask, cv2.DIST_L2, 5)[1:-1, 1:-1]
    return dist, np.asarray(view.box[:2], np.float64)


def _lookup(grid: np.ndarray, points: np.ndarray, fill: float) -> np.ndarray:
    """Values of ``grid`` (h, w) at pixel points (n, 2); ``fill`` outside it."""
    h, w = grid.shape
    cols = np.floor(points[:, 0]).astype(np.int64)
    rows = np.floor(points[:, 1]).astype(np.int64)
    inside = (cols >= 0) & (cols < w) & (rows >= 0) & (rows < h)
    out = np.full(len(points), fill, np.float64)
    out[inside] = grid[rows[inside], cols[inside]]
    return out


def _outline_band(strokes: Sequence[Stroke], dist: np.ndarray) -> tuple[float, float]:
    """How far inside the mask's edge (pixels) the drawn outline's centre and band reach.

    The traced mask holds the ink and a pixel or two of growth, so the outline's centre line
    runs a few pixels inside its edge: the median depth of the samples near the edge; its
    band reaches half a line width (at least :data:`OUTLINE_REACH_PX`) further in.
    """
    width = line_width(strokes)
    depth = np.concatenate([_lookup(dist, s.points, 0.0) for s in strokes])
    near = depth[(depth > 0) & (depth <= 2.0 * width + 2.0 * OUTLINE_REACH_PX)]
    inset = float(np.median(near)) if len(near) >= 10 else 0.5 * width
    return inset, inset + max(0.5 * width, OUTLINE_REACH_PX)


def _inset_loops(dist: np.ndarray, inset: float) -> list[np.ndarray]:
    """Closed (n, 2) loops ``inset`` pixels inside the mask's edge (``dist``'s level set)."""
    level = (dist >= max(inset, 1.0)).astype(np.uint8)
    contours, _ = cv2.findContours(level, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return [np.vstack([c[:, 0], c[:1, 0]]).astype(np.float64) for c in contours if len(c) >= 3]


def _solid_ink(crop: np.ndarray, view: SheetView) -> np.ndarray:
    """(h, w) bool: the solid dark shapes among the ink the texture takes out of the fills.

    :func:`~sheetanim.appearance._colour.view_lines` opened by :data:`SOLID_INK_PX`, no
    channel above :data:`SOLID_INK_VALUE`: a solid black eye, which the thin-line detector
    sees only as a ring. Its thin lines and their antialiased fringes, which would join an
    eye to the hairline above it, are left to the thin-line detector. ``crop`` is the view's
    box, RGB over white.
    """
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (SOLID_INK_PX, SOLID_INK_PX))
    dark = view_lines(crop, view) & (crop.max(axis=2) <= SOLID_INK_VALUE)
    return cv2.morphologyEx(dark.astype(np.uint8), cv2.MORPH_OPEN, kernel) > 0


def interior_lines(image: np.ndarray, view: SheetView) -> tuple[Stroke, ...]:
    """The lines drawn inside ``view``'s figure, outline stretches cut away.

    Parameters
    ----------
    image : (H, W, 3|4) uint8
        The image the view was traced from.
    view : SheetView

    Returns
    -------
    tuple of Stroke
        In source-image pixels; widths, pressures and colours as drawn; only the solid dark
        shapes (:func:`_solid_ink`) when the view's lines do not outline the figure
        (:data:`INKED_OUTLINE_SHARE`: not a line drawing). Stretches within
        the outline's band (:func:`_outline_band`) are left out, and so are crumbs cut from
        longer lines (:data:`CRUMB_WIDTHS`).
    """
    image = np.asarray(image)
    width, height = (int(v) for v in view.image_size)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[:2] != (height, width) \
            or image.shape[2] not in (3, 4):
        raise InputError(f"expected the {width}x{height} RGB(A) uint8 image the {view.name} "
                         f"view was traced from, got {image.dtype} {image.shape}",
                         argument="image")
    x0, y0, x1, y1 = (int(v) for v in view.box)
    origin = np.array([x0, y0], np.float64)
    crop = _rgb_over_white(np.ascontiguousarray(image[y0:y1, x0:x1]))
    contour = np.asarray(view.contour) - origin
    # The thin lines and the solid shapes the texture takes out of the fills, so what the
    # colour layer loses the lines draw back.
    solid = _solid_ink(crop, view)
    strokes = style_strokes("line_art", contour, ink=line_ink_mask(crop) | solid, image=crop)
    if not strokes:
        return ()
    dist, _ = _inside_distance(view)
    inset, band = _outline_band(strokes, dist)
    boldest_crumb = CRUMB_BOLDNESS * line_width(strokes)
    if coverage(strokes, _inset_loops(dist, inset), tolerance_px=INKED_OUTLINE_PX) \
            < INKED_OUTLINE_SHARE:
        # Not a line drawing (flat fills, a toon render, crayon): its dark specks and
        # shading edges are no lines of the character, its solid dark shapes (eyes) are.
        strokes = style_strokes("line_art", contour, ink=solid, image=crop) \
            if solid.any() else ()
        boldest_crumb = 0.0
    out: list[Stroke] = []
    for stroke in strokes:
        if stroke.length < CRUMB_WIDTHS * stroke.width and stroke.width < boldest_crumb:
            continue  # a fleck of crayon grain, not a dot drawn as boldly as the lines
        keep = _lookup(dist, stroke.points, 0.0) > band
        for run in _runs(stroke, keep, CRUMB_WIDTHS * stroke.width):
            out.append(Stroke(run.points + origin, run.pressure, run.width, run.colour))
    return tuple(out)


def _tangents(points: np.ndarray) -> np.ndarray:
    """(n, 2) unit tangents of a polyline's samples (n, 2)."""
    if len(points) < 2:
        return np.zeros_like(points)
    t = np.gradient(points, axis=0)
    return t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)


def off_contours(strokes: Sequence[Stroke], buffers, camera: Camera,
                 parents: np.ndarray | None = None) -> tuple[Stroke, ...]:
    """The strokes with their stretches along the render's occluding contours cut away.

    A drawn line is taken for an occluding contour of the pose (an arm drawn over the body,
    a leg over the other) where it runs within a line width of one, or alongside one
    (within :data:`CONTOUR_ALONG_SHARE` of the figure's height, tangents within
    :data:`CONTOUR_ALONG_COS`): the registered pose lies a few pixels off the drawing, and
    the contours themselves are synthesized in every frame.

    Parameters
    ----------
    strokes : sequence of Stroke
        In ``camera``'s pixels.
    buffers : FrameBuffers
        The pose's render through ``camera``.
    camera : Camera
    parents : (J,) int, optional
        The skeleton's parents, so the contours are those every frame draws
        (:func:`~sheetanim.render.extract_bone_curves`).

    Returns
    -------
    tuple of Stroke
    """
    curves = extract_bone_curves(buffers, parents=parents).of_kind(OCCLUDING)
    if not curves or not strokes:
        return tuple(strokes)
    tree = cKDTree(np.concatenate([c.points for c in curves]))
    directions = np.concatenate([_tangents(c.points) for c in curves])
    rows = np.flatnonzero((buffers.bone_ids >= 0).any(axis=1))
    along = CONTOUR_ALONG_SHARE * (float(np.ptp(rows)) + 1.0 if len(rows) else 0.0)
    reach = max(line_width(strokes), OUTLINE_REACH_PX)
    out: list[Stroke] = []
    for stroke in strokes:
        distance, nearest = tree.query(stroke.points, distance_upper_bound=max(along, reach))
        found = np.isfinite(distance)
        cosine = np.zeros(len(distance))
        cosine[found] = np.abs(np.einsum("na,na->n", _tangents(stroke.points)[found],
                                         directions[nearest[found]]))
        contour = (distance <= reach) | (found & (cosine >= CONTOUR_ALONG_COS))
        out += _runs(stroke, ~contour, CRUMB_WIDTHS * stroke.width)
    return tuple(out)


def _facing(bound: BoundDetails, vertices: np.ndarray, mesh: RiggedMesh,
            camera: Camera, depth: np.ndarray) -> np.ndarray:
    """(n,) float64: how squarely a pose seen by ``camera`` sees each bound sample.

    The cosine between its face's normal and the direction to the camera; -1 where the
    sample is hidden behind that render's ``depth`` (H, W).
    """
    tri = vertices[mesh.faces[bound.faces]]
    anchor = np.einsum("nk,nka->na", bound.barycentric, tri)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    # Faces are drawn from both sides: the side the camera sees is the one that faces it.
    cosine = np.abs(np.einsum("na,na->n", normal, towards_camera(camera, anchor)))
    return np.where(visible_points(anchor, camera, depth, SEEN_DEPTH_M), cosine, -1.0)


def keep_samples(bound: BoundDetails, keep: np.ndarray) -> BoundDetails:
    """The samples ``keep`` (n,) bool of ``bound``; a stroke broken by dropped ones is split.

    Runs shorter than two samples are dropped; widths and colours follow their strokes.
    """
    keep = np.asarray(keep, bool)
    if keep.shape != (len(bound),):
        raise InputError(f"expected ({len(bound)},) bool, got {keep.shape}", argument="keep")
    key = np.where(keep, bound.stroke_index, -1)
    run = np.concatenate([[0], np.cumsum(np.diff(key) != 0)]) if len(key) else key
    counts = np.bincount(run, minlength=run.max() + 1 if len(run) else 0)
    keep = keep & (counts[run] >= 2) if len(run) else keep
    runs, index = np.unique(run[keep], return_inverse=True)
    source = bound.stroke_index[keep]
    first = np.zeros(len(runs), np.int64)
    first[index] = source
    return BoundDetails(bound.view, index, bound.faces[keep], bound.barycentric[keep],
                        bound.offsets[keep], bound.pressure[keep], bound.widths[first],
                        bound.colours[first], bound.pixels_per_metre)


def join_details(bounds: Sequence[BoundDetails]) -> BoundDetails | None:
    """Several BoundDetails as one (None when there are none).

    Widths are moved to the first one's pixel scale.
    """
    bounds = [b for b in bounds if len(b.widths)]
    if not bounds:
        return None
    if len(bounds) == 1:
        return bounds[0]
    offsets = np.cumsum([0] + [len(b.widths) for b in bounds[:-1]])
    scale = bounds[0].pixels_per_metre
    return BoundDetails(
        "+".join(b.view for b in bounds),
        np.concatenate([b.stroke_index + o for b, o in zip(bounds, offsets, strict=True)]),
        np.concatenate([b.faces for b in bounds]),
        np.concatenate([b.barycentric for b in bounds]),
        np.concatenate([b.offsets for b in bounds]),
        np.concatenate([b.pressure for b in bounds]),
        np.concatenate([b.widths * (scale / b.pixels_per_metre) for b in bounds]),
        np.concatenate([b.colours for b in bounds]), scale)


def bind_drawn_lines(lines: Mapping[str, Sequence[Stroke]], poses: Mapping[str, ViewPose],
                     mesh: RiggedMesh, renderer: FrameRenderer) -> BoundDetails | None:
    """Each view's interior lines bound to the surface, each surface point from one view.

    Parameters
    ----------
    lines : mapping of view name to sequence of Stroke
        :func:`interior_lines` of each view, source-image pixels of that view.
    poses : mapping of view name to ViewPose
        The registered poses (their cameras see the source images).
    mesh : RiggedMesh
        Registered mesh, rest pose.
    renderer : FrameRenderer

    Returns
    -------
    BoundDetails or None
        None when no view has a line left. The stretches along each pose's occluding
        contours are cut away first (:func:`off_contours`); a sample is kept from the view
        that sees its surface most squarely among those that see it, and only when it was
        drawn on the registered mesh (within :data:`OFF_SURFACE_PX`).
    """
    missing = sorted(set(lines) - set(poses))
    if missing:
        raise InputError(f"lines drawn on views {missing} that are not registered",
                         argument="lines")
    seen = {}
    for name, pose in poses.items():
        vertices = skin(mesh, pose.rotations, pose.root_position)
        buffers = renderer.render(vertices, mesh.faces, mesh.face_bones, pose.camera)
        seen[name] = (vertices, pose.camera, buffers)
    bound = {}
    for name, strokes in lines.items():
        vertices, camera, buffers = seen[name]
        strokes = off_contours(strokes, buffers, camera, mesh.skeleton.parents)
        if strokes:
            bound[name] = bind_details_to_surface(strokes, name, vertices, mesh, camera,
                                                  renderer)
    kept = []
    for name, b in bound.items():
        # Angle (degrees) between each view's line of sight and the surface normal, the
        # front's taken FRONT_MARGIN_DEG smaller: 180 where a view does not see the sample.
        angle = {other: np.degrees(np.arccos(_facing(b, v, mesh, cam, buf.depth)))
                 - (FRONT_MARGIN_DEG if other == "front" else 0.0)
                 for other, (v, cam, buf) in seen.items()}
        best = np.min(np.stack(list(angle.values())), axis=0)
        # A line drawn where the registered mesh does not reach (a part it lost) would
        # float beside the figure in every other frame.
        on_surface = np.linalg.norm(b.offsets, axis=1) * b.pixels_per_metre <= OFF_SURFACE_PX
        kept.append(keep_samples(b, (angle[name] <= best) & on_surface))
    return join_details(kept)
