"""The drawing itself as the surface's texture: projective texturing from the sheet's views.

Where :func:`sheetanim.appearance.project_vertex_colours` gives each vertex one colour (so a
fill boundary between vertices blurs and details smaller than a face vanish), this carries
the drawn pixels themselves (SheetAnim 5.3's colour projection, per pixel):

1. **Fill images.** Each view's box of the sheet with its ink lines removed
   (:func:`~sheetanim.appearance._colour.view_fill`) and the gaps inpainted
   (``cv2.inpaint``); outside the mask every pixel takes the nearest fill's colour, so a
   coordinate a little off the drawn outline still finds the figure's colour, never paper.
2. **Texture coordinates.** Every vertex, skinned into each view's registered pose, projects
   through that view's camera to a point of the view's image: its texture coordinate there.
   A frame renders them interpolated per pixel like a UV map, in the bone pass
   (:class:`~sheetanim.render.SurfaceTexture`), so a fill boundary stays as sharp as drawn.
3. **Weights.** A view counts where it sees the vertex (not behind the surface at its pose,
   inside its box, not by a crossing of two parts there) by how squarely: front-facing
   surface from the front view, side-facing from the side, blended between.
4. **Unseen surface** (the back) takes the coordinates and weights of the nearest squarely
   seen vertex of the same bone over the surface: the back of a sleeve is the sleeve.
"""

from __future__ import annotations

from collections.abc import Mapping

import cv2
import numpy as np
from scipy import ndimage

from sheetanim.appearance._colour import (
    BORDER_MARGIN,
    RELIABLE_FACING,
    _rgb_over_white,
    nearest_source,
    towards_camera,
    vertex_normals,
    view_fill,
    visible_points,
)
from sheetanim.errors import InputError
from sheetanim.registration import ViewPose, blended_transforms
from sheetanim.render import FrameRenderer, SurfaceTexture
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import SheetView

#: Radius of cv2.inpaint's neighbourhood over the removed lines, pixels: small, so the two
#: fills either side of a line meet near its middle instead of blending across it.
INPAINT_RADIUS_PX = 2.0
#: Band along a crossing of two parts (one in front of the other), as a fraction of the
#: figure's height, whose vertices take no texture from that view.
PART_MARGIN = 2 * BORDER_MARGIN
#: Depth step between neighbouring pixels of two bones that makes their border a crossing
#: (one part in front of another), not a join along the surface, metres.
CROSSING_DEPTH_M = 0.02


def fill_image(image: np.ndarray, view: SheetView) -> np.ndarray:
    """(h, w, 3) uint8: the view's box of ``image`` with its lines inpainted away.

    Parameters
    ----------
    image : (H, W, 3|4) uint8
        The sheet the view was traced from (RGBA over white).
    view : SheetView

    Returns
    -------
    (h, w, 3) uint8
        The box's size. Fill pixels as drawn; ink lines and the paper fringe inside the mask
        inpainted from the fills round them; outside the mask the nearest fill's colour.
    """
    rgb = _rgb_over_white(image)
    width, height = (int(v) for v in view.image_size)
    if rgb.shape[:2] != (height, width):
        raise InputError(f"the {view.name} view was traced from a {width}x{height} image, got "
                         f"{rgb.shape[1]}x{rgb.shape[0]}", argument="image")
    x0, y0, x1, y1 = (int(v) for v in view.box)
    crop = np.ascontiguousarray(rgb[y0:y1, x0:x1])
    fill = view_fill(crop, view)
    if not fill.any():
        return crop
    out = crop.copy()
    _, (rows, cols) = ndimage.distance_transform_edt(~fill, return_indices=True)
    outside = ~view.mask
    out[outside] = crop[rows[outside], cols[outside]]
    holes = (view.mask & ~fill).astype(np.uint8)
    if holes.any():
        out = cv2.inpaint(out, holes, INPAINT_RADIUS_PX, cv2.INPAINT_TELEA)
    return out


def project_texture(mesh: RiggedMesh, poses: Mapping[str, ViewPose],
                    images: Mapping[str, np.ndarray], views: Mapping[str, SheetView],
                    renderer: FrameRenderer, *,
                    depth_tolerance: float = 0.01) -> SurfaceTexture:
    """The registered mesh textured with the views' fill images.

    Parameters
    ----------
    mesh : RiggedMesh
        Registered mesh in its rest pose.
    poses : mapping of view name to ViewPose
        Each view's registered pose and camera.
    images : mapping of view name to (h, w, 3) uint8
        Fill images (:func:`fill_image`), each its view's box in size; one or two views.
    views : mapping of view name to SheetView
        The views (their boxes place the images on the sheet).
    renderer : FrameRenderer
    depth_tolerance : float
        How far behind the visible surface (metres) a vertex still counts as seen.

    Returns
    -------
    SurfaceTexture
        Images in the order front, side (those given).
    """
    if not isinstance(mesh, RiggedMesh):
        raise InputError(f"expected a RiggedMesh, got {type(mesh).__name__}", argument="mesh")
    names = [n for n in ("front", "side") if n in images]
    if not names or set(images) - set(names) or any(n not in poses or n not in views
                                                    for n in names):
        raise InputError(f"expected fill images of registered views (front, side), got "
                         f"{sorted(images)} for poses of {sorted(poses)}", argument="images")
    n = len(mesh.vertices)
    coordinates = np.zeros((n, 4), np.float32)
    weights = np.zeros((n, 2), np.float32)
    reliable = np.zeros(n, bool)
    for k, name in enumerate(names):
        pose, view = poses[name], views[name]
        x0, y0, x1, y1 = (int(v) for v in view.box)
        if np.asarray(images[name]).shape[:2] != (y1 - y0, x1 - x0):
            raise InputError(f"expected the {name} fill image at its box's size "
                             f"{x1 - x0}x{y1 - y0}", argument="images")
        linear, translation = blended_transforms(mesh, pose)
        posed = np.einsum("vab,vb->va", linear, mesh.vertices) + translation
        buffers = renderer.render(posed, mesh.faces, mesh.face_bones, pose.camera)
        px = pose.camera.project(posed)
        uv = (px - [x0, y0]) / [x1 - x0, y1 - y0]
        seen = visible_points(posed, pose.camera, buffers.depth, depth_tolerance) & np.all(
            (uv >= 0) & (uv <= 1), axis=1)
        interior = _away_from_crossings(buffers,
                                        max(2.0, PART_MARGIN * float(np.ptp(px[:, 1]))))
        cols = np.clip(px[:, 0].astype(np.int64), 0, pose.camera.width - 1)
        rows = np.clip(px[:, 1].astype(np.int64), 0, pose.camera.height - 1)
        seen &= interior[rows, cols]
        facing = np.einsum("va,va->v", vertex_normals(posed, mesh.faces),
                           towards_camera(pose.camera, posed))
        # Squarely seen surface wins; grazing (even slightly back-facing silhouette) vertices
        # keep a small weight so a vertex seen only there still takes that view.
        weights[:, k] = np.where(seen, np.clip(facing, 0.05, 1.0) ** 2, 0.0)
        coordinates[:, 2 * k:2 * k + 2] = uv
        reliable |= seen & (facing >= RELIABLE_FACING)
    if len(names) == 1:
        coordinates[:, 2:] = coordinates[:, :2]
    _fill_unseen(mesh, coordinates, weights, reliable)
    return SurfaceTexture(tuple(np.asarray(images[n], np.uint8) for n in names), coordinates,
                          weights)


def _away_from_crossings(buffers, margin_px: float) -> np.ndarray:
    """(H, W) bool: pixels farther than ``margin_px`` from where one part crosses another.

    The registered mesh never sits exactly on the drawing: where an arm passes in front of
    the trousers in a side view, the arm's vertices by the crossing would take the
    trousers' paint, so they take another view's or their part's colour instead. Joins
    along the surface (neck to chest) have no depth step and keep their texture, and the
    outline needs no band: the fill images carry the figure's colours past it.
    """
    ids = buffers.bone_ids.astype(np.int32)
    depth = np.where(ids >= 0, buffers.depth, 0.0)  # the background's is infinite
    edge = np.zeros(ids.shape, bool)
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis], b[axis] = slice(1, None), slice(None, -1)
        a, b = tuple(a), tuple(b)
        crossing = ((ids[a] != ids[b]) & (ids[a] >= 0) & (ids[b] >= 0)
                    & (np.abs(depth[a] - depth[b]) > CROSSING_DEPTH_M))
        edge[a] |= crossing
        edge[b] |= crossing
    if not edge.any():
        return np.ones(ids.shape, bool)
    distance = cv2.distanceTransform((~edge).astype(np.uint8), cv2.DIST_L2, 3)
    return distance > margin_px


def _fill_unseen(mesh: RiggedMesh, coordinates: np.ndarray, weights: np.ndarray,
                 reliable: np.ndarray) -> None:
    """Give vertices no view sees the coordinates and weights of the nearest seen one.

    The nearest squarely seen vertex of their bone over the surface (of any bone when theirs
    has none); in place.
    """
    seen = weights.sum(axis=1) > 0
    if seen.all():
        return
    if not seen.any():
        weights[:, 0] = 1.0
        return
    sources = reliable if reliable.any() else seen
    nearest = nearest_source(mesh, seen, reliable)
    fill = ~seen & (nearest >= 0)
    coordinates[fill] = coordinates[nearest[fill]]
    weights[fill] = weights[nearest[fill]]
    left = ~seen & (nearest < 0)  # islands cut off from every seen vertex
    coordinates[left] = coordinates[np.flatnonzero(sources)[0]]
    weights[left] = weights[np.flatnonzero(sources)[0]]
