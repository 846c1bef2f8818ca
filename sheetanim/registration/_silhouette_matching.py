"""Silhouette vertices of a posed mesh and their correspondence to a drawn contour.

The correspondence follows Kraevoy, Sheffer and van de Panne (2009), "Modeling from contour
drawings": every sample of the drawn outline picks one of its nearest silhouette vertices so
that the picks are close to the samples (proximity) and successive picks are near each other
on the mesh and advance the same way around the outline (smoothness, continuity). It is solved
exactly as a Viterbi pass over the candidates of successive samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import cv2
import numpy as np
from scipy.spatial import cKDTree

from sheetanim._checks import array_of_shape
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render import FrameBuffers


@dataclass(frozen=True, eq=False)
class MeshEdges:
    """Interior edges of a triangle mesh with the two faces beside each.

    Parameters
    ----------
    faces : (T, 3) int64
    """

    faces: np.ndarray

    @cached_property
    def _edges_and_faces(self) -> tuple[np.ndarray, np.ndarray]:
        f = np.asarray(self.faces, dtype=np.int64)
        half = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        owner = np.tile(np.arange(len(f)), 3)
        key = np.sort(half, axis=1)
        order = np.lexsort((key[:, 1], key[:, 0]))
        key, owner = key[order], owner[order]
        same = np.all(key[1:] == key[:-1], axis=1)
        first = np.flatnonzero(same)  # pairs (i, i + 1) sharing an edge; boundary edges dropped
        return key[first], np.column_stack([owner[first], owner[first + 1]])

    @property
    def edges(self) -> np.ndarray:
        """(E, 2) int64: vertex pairs of the edges shared by two faces."""
        return self._edges_and_faces[0]

    @property
    def edge_faces(self) -> np.ndarray:
        """(E, 2) int64: the two faces beside each edge."""
        return self._edges_and_faces[1]


@dataclass(frozen=True, eq=False)
class SilhouetteVertices:
    """Visible vertices on the outer silhouette of a posed mesh in one view.

    Parameters
    ----------
    indices : (m,) int64
        Mesh vertex indices, ordered along the outline.
    pixels : (m, 2) float64
        Their projections, source-image pixels.
    outline_position : (m,) float64
        Arc length, pixels, of each vertex's nearest point on the rendered outline.
    outline_length : float
        Length of the rendered outer outline, pixels.
    hidden : (h,) int64
        Rim vertices (on a front/back facing change) that project onto the outer outline
        but are hidden there, e.g. a far leg exactly behind the near one in a side view.
    hidden_pixels : (h, 2) float64
        Their projections.
    """

    indices: np.ndarray
    pixels: np.ndarray
    outline_position: np.ndarray
    outline_length: float
    hidden: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    hidden_pixels: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))


def outer_outline(mask: np.ndarray) -> np.ndarray:
    """The largest outer boundary of ``mask`` as pixel-centre points.

    (n, 2) float64: pixel-centre points of the largest outer boundary of ``mask``, counter-clockwise
    on screen (y down), like :class:`sheetanim.sheet.SheetView` contours.
    """
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.zeros((0, 2))
    points = max(contours, key=len)[:, 0, :].astype(np.float64) + 0.5
    return points if signed_area(points) >= 0 else points[::-1]


def mask_edge_outline(mask: np.ndarray) -> np.ndarray:
    """(n, 2) float64: the outer outline of ``mask`` on the pixel edges.

    :func:`outer_outline` gives the centres of the boundary pixels, half a pixel inside the
    edge where a rasterised surface's silhouette lies; this moves each point half a pixel
    outward along its normal so fitted silhouettes do not shrink by that half pixel.
    """
    points = outer_outline(mask)
    if len(points) < 3:
        return points
    tangent = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-9)
    probe = np.floor(points + normal).astype(np.int64)
    h, w = mask.shape
    inside = mask[np.clip(probe[:, 1], 0, h - 1), np.clip(probe[:, 0], 0, w - 1)]
    sign = -1.0 if np.mean(inside) > 0.5 else 1.0  # the normal must point out of the mask
    return points + 0.5 * sign * normal


def signed_area(points: np.ndarray) -> float:
    """Shoelace area of a closed polygon in image pixels.

    Positive when counter-clockwise on screen (y down).
    """
    x, y = points[:, 0], points[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) * -1.0


def resample_closed(points: np.ndarray, count: int) -> np.ndarray:
    """(count, 2) float64: ``count`` points evenly spaced by arc length on a closed polyline."""
    p = np.asarray(points, dtype=np.float64)
    closed = np.vstack([p, p[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.linspace(0.0, arc[-1], count, endpoint=False)
    return np.column_stack([np.interp(s, arc, closed[:, k]) for k in range(2)])


def silhouette_vertices(vertices: np.ndarray, edges: MeshEdges, camera: Camera,
                        buffers: FrameBuffers, weights: np.ndarray | None = None, *,
                        band_px: float = 2.0, depth_slack: float = 0.03
                        ) -> SilhouetteVertices:
    """Find the vertices of a posed mesh that lie on its visible outer silhouette.

    Parameters
    ----------
    vertices : (V, 3) float64
        Posed positions, world coordinates.
    edges : MeshEdges
        Edge topology of the mesh's faces.
    camera : Camera
        Orthographic camera the buffers were rendered with.
    buffers : FrameBuffers
        Render of exactly these vertices (bone ids = the mesh's face bones).
    weights : (V, J) float64, optional
        Skin weights; when given a vertex also needs its own bones in the pixels around it.
    band_px : float
        Largest distance, pixels, from the rendered outer outline.
    depth_slack : float
        Metres a vertex may lie behind the farthest surface around its pixel.

    Returns
    -------
    SilhouetteVertices
    """
    if not camera.is_orthographic:
        raise InputError("expected an orthographic camera", argument="camera")
    v = np.asarray(vertices, dtype=np.float64)
    f = edges.faces
    normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    facing = normals @ camera.pose[:3, 2] > 0.0
    ef = edges.edge_faces
    generator = facing[ef[:, 0]] != facing[ef[:, 1]]
    candidates = np.unique(edges.edges[generator])
    px = camera.project(v[candidates])
    depth = camera.view_depth(v[candidates])
    h, w = buffers.depth.shape
    col = np.clip(np.floor(px[:, 0]).astype(int), 0, w - 1)
    row = np.clip(np.floor(px[:, 1]).astype(int), 0, h - 1)
    # Depth falls steeply just inside a silhouette (by sqrt(2 r d) a distance d in from the
    # rim of a limb of radius r), so compare with the farthest covered pixel around the
    # vertex, with centimetres of slack, and ask that some pixel there shows the vertex's own
    # bones: an occluder in front (another limb, the torso) shows other bones.
    farthest = np.full(len(candidates), -np.inf)
    own_bone = np.zeros(len(candidates), bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            r, c = np.clip(row + dr, 0, h - 1), np.clip(col + dc, 0, w - 1)
            d = buffers.depth[r, c]
            farthest = np.maximum(farthest, np.where(np.isfinite(d), d, -np.inf))
            if weights is not None:
                ids = buffers.bone_ids[r, c].astype(np.int64)
                own_bone |= (ids >= 0) & (weights[candidates, np.maximum(ids, 0)] > 0.02)
    pixel_m = 2.0 * camera.ymag / camera.height
    visible = depth <= farthest + max(3.0 * pixel_m, depth_slack)
    if weights is not None:
        visible &= own_bone
    outline = outer_outline(buffers.mask)
    if len(outline) < 3:
        return SilhouetteVertices(np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0), 0.0)
    dist, nearest_point = cKDTree(outline).query(px)
    keep = visible & (dist <= band_px)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(
        np.diff(np.vstack([outline, outline[:1]]), axis=0), axis=1))])
    position = arc[nearest_point[keep]]
    order = np.argsort(position, kind="stable")
    hidden = ~visible & (dist <= band_px)
    return SilhouetteVertices(candidates[keep][order], px[keep][order], position[order],
                              float(arc[-1]), candidates[hidden], px[hidden])


def hidden_partner_targets(silhouette: SilhouetteVertices, match: ContourMatch,
                           posed_pixels: np.ndarray, vertex_bones: np.ndarray,
                           partner_bones: np.ndarray, max_distance: float
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Targets for hidden rim vertices that lie on the outline behind a partner limb.

    In a side view the far leg (or arm) is drawn exactly behind the near one: the contour is
    matched to the near limb only, and the far one, unconstrained, would stay as thick as it
    was and show past the near one once that is pulled in. Each hidden rim vertex whose bone's
    partner (``partner_bones``, e.g. left <-> right) owns the matched vertex nearest to it in
    the image, within ``max_distance`` pixels, gets that vertex's target.

    Parameters
    ----------
    silhouette : SilhouetteVertices
    match : ContourMatch
        The contour matched to ``silhouette``.
    posed_pixels : (V, 2) float64
        Projections of all posed mesh vertices.
    vertex_bones : (V,) int64
        Dominant bone of each vertex.
    partner_bones : (J,) int64
        The bone that stands in for each bone in the view (itself where none does).
    max_distance : float

    Returns
    -------
    vertices : (h,) int64
    targets : (h, 2) float64
    """
    matched, targets = match.targets()
    if len(matched) == 0 or len(silhouette.hidden) == 0:
        return np.zeros(0, np.int64), np.zeros((0, 2))
    dist, nearest = cKDTree(posed_pixels[matched]).query(silhouette.hidden_pixels)
    own = vertex_bones[silhouette.hidden]
    ok = ((dist <= max_distance) & (partner_bones[own] != own)
          & (vertex_bones[matched[nearest]] == partner_bones[own]))
    return silhouette.hidden[ok], targets[nearest[ok]]


@dataclass(frozen=True, eq=False)
class ContourMatch:
    """Contour samples and the silhouette vertex each one was matched to.

    Parameters
    ----------
    samples : (n, 2) float64
        Contour samples, pixels (only the matched ones).
    vertices : (n,) int64
        Mesh vertex matched to each sample.
    distances : (n,) float64
        Image distance between each sample and its vertex's projection, pixels.
    """

    samples: np.ndarray
    vertices: np.ndarray
    distances: np.ndarray

    def targets(self) -> tuple[np.ndarray, np.ndarray]:
        """Per matched vertex, the mean of its samples: ``(vertices (m,), targets (m, 2))``."""
        unique, inverse = np.unique(self.vertices, return_inverse=True)
        count = np.bincount(inverse, minlength=len(unique)).astype(np.float64)
        mean = np.column_stack([np.bincount(inverse, self.samples[:, k], len(unique))
                                for k in range(2)]) / count[:, None]
        return unique, mean


def match_contour(samples: np.ndarray, silhouette: SilhouetteVertices,
                  posed_pixels_3d: np.ndarray, *, candidates: int = 8,
                  max_distance: float = np.inf, smoothness: float = 1.0,
                  continuity: float = 1.0, vertex_bones: np.ndarray | None = None,
                  bone_segments: np.ndarray | None = None, bone_slack: float = 0.0,
                  bone_radii: np.ndarray | None = None, max_part_excess: float = np.inf
                  ) -> ContourMatch:
    """Match ordered contour samples to silhouette vertices by dynamic programming.

    Hand-written Viterbi (no library offers this correspondence): the state of sample ``i`` is
    one of its ``candidates`` nearest silhouette vertices in the image; the cost of a chain is

    * proximity: squared image distance of each sample to its vertex, in sample spacings;
    * smoothness: squared excess over two spacings of the 3D distance (in pixels) between the
      vertices of successive samples, so the chain does not jump between body parts that
      overlap in the image;
    * continuity: squared backward step along the rendered outline, so the vertex sequence
      runs around the outline the same way as the contour;
    * (optional) part consistency: a sample should take a vertex of a bone whose projected
      capsule (segment grown by the bone's radius) is about as near to it as the nearest
      bone's, so a drawn limb whose mesh limb is misplaced does not drag the torso's
      silhouette out into a web, and a thin arm is not pulled up onto a big head's outline.

    Parameters
    ----------
    samples : (n, 2) float64
        Contour samples evenly spaced along the closed drawn outline, counter-clockwise on
        screen.
    silhouette : SilhouetteVertices
    posed_pixels_3d : (V, 3) float64
        Posed mesh vertices in a pixel-scaled camera frame (x, y image pixels and depth in
        pixels), for the mesh distance of successive matches.
    candidates : int
        Nearest silhouette vertices considered per sample.
    max_distance : float
        Samples whose chosen vertex is farther than this, pixels, are dropped.
    smoothness, continuity : float
        Weights of the two chain terms relative to proximity.
    vertex_bones : (V,) int64, optional
        Dominant bone of each mesh vertex.
    bone_segments : (J, 2, 2) float64, optional
        Each bone's projected segment (start, end pixels) in the view's pose.
    bone_slack : float
        Pixels by which a sample's distance to its vertex's bone may exceed its distance to
        the nearest bone before the part term costs anything.
    bone_radii : (J,) float64, optional
        Each bone's projected radius, pixels: distances are to its capsule, not its segment.
    max_part_excess : float
        Samples whose vertex's bone is farther than this, pixels, beyond the nearest bone
        (after the slack) are dropped: they belong to another part.

    Returns
    -------
    ContourMatch
    """
    samples = array_of_shape(samples, ("n", 2), "samples", min_len=3, what="contour samples")
    m = len(silhouette.indices)
    if m == 0:
        return ContourMatch(np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros(0))
    k = min(candidates, m)
    spacing = max(float(np.mean(np.linalg.norm(np.diff(samples, axis=0), axis=1))), 1e-6)
    dist, cand = cKDTree(silhouette.pixels).query(samples, k=k)
    dist, cand = dist.reshape(len(samples), k), cand.reshape(len(samples), k)
    unary = (dist / spacing) ** 2
    excess = np.zeros_like(dist)
    if vertex_bones is not None and bone_segments is not None:
        to_bone = _segment_distances(samples, bone_segments)  # (n, J)
        if bone_radii is not None:
            to_bone = np.maximum(to_bone - np.asarray(bone_radii, dtype=np.float64), 0.0)
        own = np.take_along_axis(to_bone, vertex_bones[silhouette.indices[cand]], axis=1)
        excess = np.maximum(own - to_bone.min(axis=1, keepdims=True) - bone_slack, 0.0)
        unary = unary + (excess / spacing) ** 2
    points = posed_pixels_3d[silhouette.indices[cand]]  # (n, k, 3)
    gap = np.linalg.norm(points[:-1, :, None, :] - points[1:, None, :, :], axis=-1)
    pair = smoothness * (np.maximum(gap - 2.0 * spacing, 0.0) / spacing) ** 2
    length = max(silhouette.outline_length, 1e-6)
    pos = silhouette.outline_position[cand]
    step = (pos[1:, None, :] - pos[:-1, :, None] + 0.5 * length) % length - 0.5 * length
    orientation = 1.0 if _samples_ccw(samples) else -1.0
    pair = pair + continuity * (np.maximum(-orientation * step, 0.0) / spacing) ** 2
    # Forward pass: best cost of a chain ending in each state, with back-pointers.
    n = len(samples)
    back = np.empty((n - 1, k), dtype=np.int64)
    cost = unary[0].copy()
    for i in range(n - 1):
        total = cost[:, None] + pair[i]
        back[i] = np.argmin(total, axis=0)
        cost = total[back[i], np.arange(k)] + unary[i + 1]
    state = np.empty(n, dtype=np.int64)
    state[-1] = int(np.argmin(cost))
    for i in range(n - 2, -1, -1):
        state[i] = back[i, state[i + 1]]
    rows = np.arange(n)
    chosen_dist = dist[rows, state]
    keep = (chosen_dist <= max_distance) & (excess[rows, state] <= max_part_excess)
    return ContourMatch(samples[keep], silhouette.indices[cand[rows, state]][keep],
                        chosen_dist[keep])


def _segment_distances(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(n, J) distances from points (n, 2) to segments (J, 2, 2)."""
    a, b = segments[:, 0], segments[:, 1]
    ab = b - a
    t = np.einsum("njk,jk->nj", points[:, None, :] - a[None], ab) / np.maximum(
        np.sum(ab * ab, axis=1), 1e-12)
    closest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2)


def _samples_ccw(samples: np.ndarray) -> bool:
    return signed_area(samples) >= 0
