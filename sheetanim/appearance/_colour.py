"""Colour carried from the model sheet to every frame (SheetAnim section 5.3).

1. **Colour layer.** The sheet's own fills (or a layer the animator painted, sheet-sized RGBA,
   alpha 0 = not painted) per view. :func:`colour_from_sheet` takes the drawing inside each
   view's mask and removes the ink lines, so colours do not carry the outline.
2. **Projection onto the mesh.** :func:`project_vertex_colours` skins the registered mesh into
   each view's pose, renders its depth and gives every vertex visible in a view the layer's
   colour at its projection. Vertices seen in both views blend by how squarely each view sees
   the surface; vertices seen in neither (the back) take the colour of the nearest seen vertex
   of the same bone over the surface, so the back of the shirt is the shirt's colour.
3. **Smoothing pass** (the paper's, after interpolation). :func:`smooth_vertex_colours`
   smooths the vertex colours over the mesh's edges, edge-aware (neighbours of a far colour
   barely count, so the shirt's border against the arm stays sharp), once per job. Speckle in
   an interpolated fill can only come from vertex-to-vertex noise, so it is removed at its
   source, for every frame, size and view at once, and it moves with the surface instead of
   shimmering in screen space. (It replaces a screen-space bilateral filter run on every
   frame, which changed the fill by 0.1 levels on average.)
4. **Per frame.** :func:`render_colour_layer` fills the posed figure from the vertex colours
   by GL interpolation (or the bone pass renders the fill itself).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.registration import ViewPose, blended_transforms
from sheetanim.render import FrameGeometry, FrameRenderer
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import SheetView

#: A pixel is ink line when its brightest channel is at most this share of the brightest
#: channel of its surroundings after a grey closing (lines are thin and darker than the fills
#: on both sides, even next to dark hair) and at least LINE_MIN_CONTRAST darker.
LINE_RELATIVE_DARKNESS = 0.8
LINE_MIN_CONTRAST = 18
#: Widest line the closing removes, relative to the view's figure height (at least 5 px)...
LINE_MAX_WIDTH = 0.012
#: ...unless the drawing's lines are wider (felt pen on a small drawing): of the widths 1.4x
#: apart up to this share of the height, the widest whose step found at least
#: LINE_WIDENING_GAIN more line pixels (relative, and 1% of the figure's area) than the one
#: before: past the lines' width a wider closing only adds the odd narrow dark fill.
LINE_WIDEST = 0.05
LINE_WIDENING_GAIN = 0.15
#: Largest channel difference from the paper's colour at which a pixel of the mask's rim is
#: still paper (the rim also holds the blend of paper into the outline).
PAPER_DISTANCE = 60
#: Vertices facing a view at least this squarely (normal . view direction) give their colour
#: to unseen vertices; silhouette vertices sample the least reliable pixels.
RELIABLE_FACING = 0.3
#: How far a vertex's projection may fall outside the painted region and still take the
#: nearest painted colour, pixels of the sheet (registration is not pixel-exact at edges).
EDGE_REACH_PX = 6.0


@dataclass(frozen=True, eq=False)
class VertexColours:
    """A colour for every vertex of a registered mesh.

    Parameters
    ----------
    colours : (V, 4) float64
        Straight RGBA in [0, 1]. Alpha 0 only where no view painted anything at all.
    seen : (V,) bool
        The vertex took its colour from a painted layer in at least one view (False: filled
        from the same bone's seen vertices).
    """

    colours: np.ndarray
    seen: np.ndarray

    def __post_init__(self) -> None:
        colours = frozen_array(self.colours)
        seen = frozen_array(self.seen, bool)
        if colours.ndim != 2 or colours.shape[1] != 4 or seen.shape != (len(colours),):
            raise InputError(f"expected (V, 4) colours and (V,) seen flags, got {colours.shape} "
                             f"and {seen.shape}", argument="colours/seen")
        if not np.all((colours >= 0) & (colours <= 1)):
            raise InputError("expected RGBA in [0, 1]", argument="colours")
        object.__setattr__(self, "colours", colours)
        object.__setattr__(self, "seen", seen)


# ----------------------------------------------------------------------------- colour layers


#: Band along part borders, as a fraction of the figure's height, where paint is not sampled.
BORDER_MARGIN = 0.008


def _rgb_over_white(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise InputError(f"expected an (H, W, 3|4) uint8 image, got {image.dtype} "
                         f"{image.shape}", argument="image")
    if image.shape[2] == 3:
        return image
    alpha = image[..., 3:].astype(np.float32) / 255.0
    rgb = image[..., :3].astype(np.float32) * alpha + 255.0 * (1.0 - alpha)
    return np.rint(rgb).astype(np.uint8)


def line_mask(image: np.ndarray, figure_height_px: float, *,
              width_px: int | None = None) -> np.ndarray:
    """(H, W) bool: thin dark ink lines (outlines, creases, eyes) in an RGB drawing.

    A grey closing of the brightest channel with a kernel wider than the lines fills them
    with the colour around them; pixels much darker than that are line. Flat fills, however
    dark (hair, shoes), survive the closing and are kept. ``width_px`` is the kernel's width
    (default LINE_MAX_WIDTH of ``figure_height_px``, at least 5 px; see
    :func:`line_width_px`).
    """
    rgb = _rgb_over_white(image)
    width = _default_line_width(figure_height_px) if width_px is None else int(width_px)
    return _dark_lines(rgb.max(axis=2), width)


def _default_line_width(figure_height_px: float) -> int:
    return max(5, int(round(LINE_MAX_WIDTH * figure_height_px)) | 1)


def _dark_lines(value: np.ndarray, width: int, fringe_px: int | None = None) -> np.ndarray:
    """Line pixels of a closing ``width`` wide, grown by ``fringe_px``.

    (default one pixel per 10 of ``width``, at least one).
    """
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (width, width))
    closed = cv2.morphologyEx(value, cv2.MORPH_CLOSE, kernel)
    v = value.astype(np.int32)
    c = closed.astype(np.int32)
    lines = (v <= LINE_RELATIVE_DARKNESS * c) & (c - v >= LINE_MIN_CONTRAST)
    # Antialiased fringes blend line into fill: one more pixel round every line, more round
    # wide felt-pen lines (their soft edge is wider).
    grow = 2 * (max(1, width // 10) if fringe_px is None else fringe_px) + 1
    return cv2.dilate(lines.astype(np.uint8), np.ones((grow, grow), np.uint8)) > 0


def line_width_px(image: np.ndarray, figure_height_px: float, inside: np.ndarray) -> int:
    """The closing width :func:`line_mask` needs for this drawing's lines, pixels (odd).

    LINE_MAX_WIDTH of the figure's height suits pen and pencil; a felt-pen outline on a
    small drawing can be three times wider, and a closing narrower than a line leaves it in
    the fills (a blue outline would colour the whole body blue). Of widths 1.4x apart, the
    widest whose step found many more line pixels inside the figure (``inside``, (H, W)
    bool) than the one before; past the lines' width a wider closing only adds narrow dark
    fills, a few per cent (the example sheet: 22-25% of the figure is line at every width).
    """
    rgb = _rgb_over_white(image)
    inside = np.asarray(inside, bool)
    if inside.shape != rgb.shape[:2]:
        raise InputError(f"expected an {rgb.shape[:2]} mask, got {inside.shape}",
                         argument="inside")
    widths = [_default_line_width(figure_height_px)]
    while (wider := int(round(widths[-1] * 1.4)) | 1) <= LINE_WIDEST * figure_height_px:
        widths.append(wider)
    # Counted where the default closing is 5 px wide (the shares are what matter): the wide
    # closings cost ~0.1 s a view at full size, on every job's set-up.
    scale = min(1.0, 5.0 / widths[0])
    value = rgb.max(axis=2)
    if scale < 1.0:
        size = (max(1, round(value.shape[1] * scale)), max(1, round(value.shape[0] * scale)))
        value = cv2.resize(value, size, interpolation=cv2.INTER_AREA)
        inside = cv2.resize(inside.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
    area = max(int(inside.sum()), 1)
    found = [int((_dark_lines(value, max(3, int(round(width * scale)) | 1), fringe_px=1)
                  & inside).sum()) for width in widths]
    # The widest step that still found many more line pixels than the one before it (a
    # felt pen's lines show none at all until the closing is as wide as they are).
    chosen = widths[0]
    for width, before, after in zip(widths[1:], found, found[1:], strict=False):
        if after - before >= max(LINE_WIDENING_GAIN * before, 0.01 * area):
            chosen = width
    return chosen


def _paper_fringe(rgb: np.ndarray, inside: np.ndarray, figure_height_px: float) -> np.ndarray:
    """(h, w) bool: paper-coloured pixels in the mask's outer band, or in small specks.

    Tracing grows the mask to the outline's outer edge, so its rim holds paper and the
    antialiased blend of paper into ink; those must not become fills.
    """
    band_px = max(3, int(round(LINE_MAX_WIDTH * figure_height_px)))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * band_px + 1, 2 * band_px + 1))
    band = inside & ~(cv2.erode(inside.astype(np.uint8), kernel) > 0)
    if inside.all():
        return np.zeros_like(inside)
    paper = np.median(rgb[~inside].reshape(-1, 3), axis=0)
    near_paper = (np.abs(rgb.astype(np.float32) - paper).max(axis=2) < PAPER_DISTANCE) & inside
    # Small paper specks enclosed by lines (a gap between the legs) are paper too; large
    # paper-coloured regions are a white fill.
    count, labels, stats, _ = cv2.connectedComponentsWithStats(near_paper.astype(np.uint8), 8)
    small = np.zeros(count, bool)
    small[1:] = stats[1:, cv2.CC_STAT_AREA] < (4 * band_px) ** 2
    return near_paper & (band | small[labels])


def view_lines(crop: np.ndarray, view: SheetView) -> np.ndarray:
    """(h, w) bool: the view's ink lines inside its mask, at the drawing's own line width.

    What :func:`view_fill` takes out of the fills (and the carried lines draw back).
    ``crop`` is the view's box of the sheet, RGB over white.
    """
    inside = view.mask
    line_width = line_width_px(crop, view.height_px, inside)
    return inside & line_mask(crop, view.height_px, width_px=line_width)


def view_fill(crop: np.ndarray, view: SheetView) -> np.ndarray:
    """(h, w) bool: the view's fill pixels, inside its mask off the ink lines and paper.

    ``crop`` is the view's box of the sheet, RGB over white.
    """
    inside = view.mask
    return inside & ~view_lines(crop, view) & ~_paper_fringe(crop, inside, view.height_px)


def colour_from_sheet(image: np.ndarray,
                      views: Mapping[str, SheetView]) -> dict[str, np.ndarray]:
    """The sheet's own fills as each view's colour layer, with the ink lines removed.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8
        The model sheet the views were traced from (RGBA is composited over white).
    views : mapping of view name to SheetView

    Returns
    -------
    dict of str to (H, W, 4) uint8
        Per view, a sheet-sized straight-RGBA layer: alpha 255 inside the view's mask, 0
        elsewhere; line pixels take the colour of the nearest fill pixel.
    """
    rgb = _rgb_over_white(image)
    out = {}
    for name, view in views.items():
        if not isinstance(view, SheetView):
            raise InputError(f"expected SheetViews, views[{name!r}] is "
                             f"{type(view).__name__}", argument="views")
        width, height = (int(v) for v in view.image_size)
        if rgb.shape[:2] != (height, width):
            raise InputError(f"the {name} view was traced from a {width}x{height} image, got "
                             f"{rgb.shape[1]}x{rgb.shape[0]}", argument="image")
        x0, y0, x1, y1 = (int(v) for v in view.box)
        crop = rgb[y0:y1, x0:x1]
        inside = view.mask
        fill = view_fill(crop, view)
        layer = np.zeros((height, width, 4), np.uint8)
        if fill.any():
            # Nearest-fill "inpainting": flat cel colours keep crisp boundaries between
            # regions, where diffusion (cv2.inpaint) would blur the sleeve into the arm and
            # pull the paper in through the outline.
            _, (rows, cols) = ndimage.distance_transform_edt(~fill, return_indices=True)
            filled = crop[rows, cols]
            layer[y0:y1, x0:x1, :3] = np.where(inside[..., None], filled, 0)
            layer[y0:y1, x0:x1, 3] = np.where(inside, 255, 0)
        out[name] = layer
    return out


# ----------------------------------------------------------------------------- vertex colours


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals.

    (V, 3) float64: area-weighted unit vertex normals (outward for counter-clockwise faces).
    """
    tri = vertices[faces]
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(vertices)
    for corner in range(3):
        np.add.at(normals, faces[:, corner], face_n)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.maximum(length, 1e-12)


def towards_camera(camera: Camera, points: np.ndarray) -> np.ndarray:
    """(N, 3) float64: unit vectors from each point toward the camera."""
    if camera.is_orthographic:
        return np.broadcast_to(camera.pose[:3, 2], points.shape)
    d = camera.pose[:3, 3] - points
    return d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)


def visible_points(points: np.ndarray, camera: Camera, depth: np.ndarray,
                   tolerance: float) -> np.ndarray:
    """(N,) bool: points not hidden behind the rendered surface.

    A point is visible when its view depth is within ``tolerance`` (metres) of the farthest
    surface among the 3x3 pixels round its projection: the neighbourhood keeps points on
    steep surfaces and at silhouettes (background depth is infinite) visible, where one
    pixel's depth can belong to the surface just beside them.
    """
    px = camera.project(points)
    h, w = depth.shape
    inside = np.all(np.isfinite(px), axis=1) & (px[:, 0] >= 0) & (px[:, 0] < w) \
        & (px[:, 1] >= 0) & (px[:, 1] < h)
    cols = np.clip(np.floor(px[:, 0]).astype(np.int64), 0, w - 1)
    rows = np.clip(np.floor(px[:, 1]).astype(np.int64), 0, h - 1)
    farthest = np.full(len(points), -np.inf)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            r = np.clip(rows + dr, 0, h - 1)
            c = np.clip(cols + dc, 0, w - 1)
            farthest = np.maximum(farthest, depth[r, c])
    return inside & (camera.view_depth(points) <= farthest + tolerance)


def _reachable_layer(layer: np.ndarray, reach_px: float) -> tuple[np.ndarray, np.ndarray]:
    """RGB with the painted colours pushed ``reach_px`` beyond the painted region.

    Also the (H, W) bool of where a colour is available.
    """
    painted = layer[..., 3] > 0
    if not painted.any():
        return layer[..., :3], painted
    distance, (rows, cols) = ndimage.distance_transform_edt(~painted, return_indices=True)
    return layer[rows, cols, :3], distance <= reach_px


def _check_layer(name: str, layer: np.ndarray, camera: Camera) -> np.ndarray:
    layer = np.asarray(layer)
    if layer.dtype != np.uint8 or layer.shape != (camera.height, camera.width, 4):
        raise InputError(f"expected the {name} layer as ({camera.height}, {camera.width}, 4) "
                         f"uint8 (the sheet's size), got {layer.dtype} {layer.shape}",
                         argument="layers")
    return layer


def _face_edges(faces: np.ndarray) -> np.ndarray:
    """(E, 2) int: every face's three edges, each pair once (lower index first)."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    return np.unique(np.sort(edges, axis=1), axis=0)


def _surface_graph(mesh: RiggedMesh, same_bone_only: bool):
    """Sparse symmetric edge-length graph of the rest mesh (optionally cut between bones)."""
    edges = _face_edges(mesh.faces)
    if same_bone_only:
        bones = mesh.vertex_bones
        edges = edges[bones[edges[:, 0]] == bones[edges[:, 1]]]
    length = np.linalg.norm(mesh.vertices[edges[:, 0]] - mesh.vertices[edges[:, 1]], axis=1)
    length = np.maximum(length, 1e-9)  # csgraph treats explicit zeros as missing edges
    n = len(mesh.vertices)
    return coo_matrix((length, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()


def _nearest_seen(graph, seen: np.ndarray) -> np.ndarray:
    """(V,) int64: the nearest seen vertex over the graph, -1 where none is reachable."""
    _, _, sources = dijkstra(graph, directed=False, indices=np.flatnonzero(seen),
                             min_only=True, return_predecessors=True)
    return np.asarray(sources, dtype=np.int64)


def nearest_source(mesh: RiggedMesh, seen: np.ndarray, reliable: np.ndarray) -> np.ndarray:
    """(V,) int64: for each vertex, the nearest source vertex over the rest surface.

    Sources are the ``reliable`` (squarely seen) vertices, else the ``seen`` ones. The
    nearest of the vertex's own bone; of any bone where its bone has none; -1 for islands
    cut off from every source.
    """
    sources = reliable if reliable.any() else seen
    nearest = _nearest_seen(_surface_graph(mesh, same_bone_only=True), sources)
    missing = (nearest < 0) & ~seen
    if missing.any():  # a bone no view saw squarely: the nearest such vertex of any bone
        anywhere = _nearest_seen(_surface_graph(mesh, same_bone_only=False), sources)
        nearest[missing] = anywhere[missing]
    return nearest


def _part_interior(bone_ids: np.ndarray, margin_px: float) -> np.ndarray:
    """(H, W) bool: pixels farther than ``margin_px`` from any change of bone or background.

    The registered mesh never sits exactly on the drawing, so next to an outline or where one
    part crosses another (an arm over the trousers in a side view) its pixels may sample the
    neighbouring part's paint. Vertices there take their colour from another view or from
    their own bone's interior instead.
    """
    ids = bone_ids.astype(np.int32)
    edge = np.zeros(ids.shape, bool)
    edge[:, 1:] |= ids[:, 1:] != ids[:, :-1]
    edge[:, :-1] |= ids[:, 1:] != ids[:, :-1]
    edge[1:] |= ids[1:] != ids[:-1]
    edge[:-1] |= ids[1:] != ids[:-1]
    edge |= ids < 0
    distance = cv2.distanceTransform((~edge).astype(np.uint8), cv2.DIST_L2, 3)
    return distance > margin_px


def project_vertex_colours(mesh: RiggedMesh, poses: Mapping[str, ViewPose],
                           layers: Mapping[str, np.ndarray], renderer: FrameRenderer, *,
                           depth_tolerance: float = 0.01,
                           reach_px: float = EDGE_REACH_PX) -> VertexColours:
    """Colour the registered mesh's vertices from the views' colour layers.

    Parameters
    ----------
    mesh : RiggedMesh
        Registered mesh in its rest pose.
    poses : mapping of view name to ViewPose
        Each view's pose and camera (``Registration.poses``).
    layers : mapping of view name to (H, W, 4) uint8
        Sheet-sized straight-RGBA layers (:func:`colour_from_sheet` or painted); alpha 0 is
        unpainted. Views may be missing: painting only one view works.
    renderer : FrameRenderer
    depth_tolerance : float
        How far behind the visible surface (metres) a vertex still counts as seen.
    reach_px : float
        How far outside the painted region a vertex's projection still takes the nearest
        painted colour.

    Returns
    -------
    VertexColours
    """
    if not isinstance(mesh, RiggedMesh):
        raise InputError(f"expected a RiggedMesh, got {type(mesh).__name__}", argument="mesh")
    unknown = sorted(set(layers) - set(poses))
    if unknown:
        raise InputError(f"layers for views {unknown} that have no pose; poses are for "
                         f"{sorted(poses)}", argument="layers")
    n = len(mesh.vertices)
    total = np.zeros((n, 3))
    weight = np.zeros(n)
    reliable = np.zeros(n, bool)
    for name, layer in layers.items():
        pose = poses[name]
        layer = _check_layer(name, layer, pose.camera)
        linear, translation = blended_transforms(mesh, pose)
        posed = np.einsum("vab,vb->va", linear, mesh.vertices) + translation
        buffers = renderer.render(posed, mesh.faces, mesh.face_bones, pose.camera)
        visible = visible_points(posed, pose.camera, buffers.depth, depth_tolerance)
        rgb, available = _reachable_layer(layer, reach_px)
        px = pose.camera.project(posed)
        cols = np.clip(np.floor(px[:, 0]).astype(np.int64), 0, pose.camera.width - 1)
        rows = np.clip(np.floor(px[:, 1]).astype(np.int64), 0, pose.camera.height - 1)
        height_px = float(np.ptp(px[:, 1])) if len(px) else 0.0
        interior = _part_interior(buffers.bone_ids, max(2.0, BORDER_MARGIN * height_px))
        use = visible & available[rows, cols] & interior[rows, cols]
        facing = np.einsum("va,va->v", vertex_normals(posed, mesh.faces),
                           towards_camera(pose.camera, posed))
        # Squarely seen surface wins; grazing (even slightly back-facing silhouette) vertices
        # keep a small weight so a vertex seen only there still takes that colour.
        w = np.where(use, np.clip(facing, 0.05, 1.0) ** 2, 0.0)
        reliable |= use & (facing >= RELIABLE_FACING)
        total += w[:, None] * rgb[rows, cols] / 255.0
        weight += w
    seen = weight > 0
    colours = np.zeros((n, 4))
    colours[seen, :3] = total[seen] / weight[seen, None]
    colours[seen, 3] = 1.0
    if seen.any() and not seen.all():
        nearest = nearest_source(mesh, seen, reliable)
        fill = ~seen & (nearest >= 0)
        colours[fill] = colours[nearest[fill]]
        left = ~seen & (nearest < 0)  # islands cut off from every seen vertex
        colours[left] = np.append(colours[seen, :3].mean(axis=0), 1.0)
    return VertexColours(np.clip(colours, 0.0, 1.0), seen)


def smooth_vertex_colours(colours: VertexColours, mesh: RiggedMesh, *,
                          iterations: int = 3, colour_sigma: float = 24.0) -> VertexColours:
    """The smoothing pass: vertex colours averaged with similar neighbours'.

    The smoothing pass: each vertex's colour averaged with its mesh neighbours', weighted by how
    close their colours are.

    A bilateral filter over the mesh's edges (Jacobi steps: every vertex moves towards the
    weighted mean of its neighbours at once); written here because libigl and trimesh smooth
    positions, not an edge-aware signal on the vertices.

    Parameters
    ----------
    colours : VertexColours
    mesh : RiggedMesh
        The mesh the colours belong to; its face edges are the neighbourhoods.
    iterations : int
        Steps; 0 returns ``colours``.
    colour_sigma : float
        Colour difference (0-255 levels, Euclidean over RGB) at which a neighbour's weight has
        fallen to exp(-1/2): fills further apart than a few sigmas do not mix.

    Returns
    -------
    VertexColours
        Alpha and ``seen`` unchanged; unpainted vertices (alpha 0) neither move nor count.
    """
    if len(colours.colours) != len(mesh.vertices):
        raise InputError(f"expected colours for {len(mesh.vertices)} vertices, got "
                         f"{len(colours.colours)}", argument="colours")
    if not (isinstance(iterations, int | np.integer) and iterations >= 0):
        raise InputError(f"expected a whole number of iterations >= 0, got {iterations!r}",
                         argument="iterations")
    if not (np.isfinite(colour_sigma) and colour_sigma > 0):
        raise InputError(f"expected a colour sigma > 0, got {colour_sigma}",
                         argument="colour_sigma")
    if iterations == 0:
        return colours
    edges = _face_edges(mesh.faces)
    painted = colours.colours[:, 3] > 0
    edges = edges[painted[edges[:, 0]] & painted[edges[:, 1]]]
    i, j = np.concatenate([edges[:, 0], edges[:, 1]]), np.concatenate([edges[:, 1], edges[:, 0]])
    n = len(mesh.vertices)
    rgb = colours.colours[:, :3].copy()
    scale = -0.5 / (colour_sigma / 255.0) ** 2
    for _ in range(int(iterations)):
        weight = np.exp(scale * np.sum((rgb[i] - rgb[j]) ** 2, axis=1))
        mix = coo_matrix((weight, (i, j)), shape=(n, n)).tocsr()
        total = mix.sum(axis=1).A1
        rgb = (rgb + mix @ rgb) / (1.0 + total)[:, None]
    out = colours.colours.copy()
    out[:, :3] = np.clip(rgb, 0.0, 1.0)
    return VertexColours(out, colours.seen)


# ----------------------------------------------------------------------------- per frame


def render_colour_layer(geometry: FrameGeometry, mesh: RiggedMesh, colours: VertexColours,
                        renderer: FrameRenderer) -> np.ndarray:
    """One frame's colour layer: the posed figure filled from its vertex colours.

    Parameters
    ----------
    geometry : FrameGeometry
        The frame's posed vertices and camera.
    mesh : RiggedMesh
        The mesh the vertex colours belong to (its faces are drawn).
    colours : VertexColours
        Usually smoothed (:func:`smooth_vertex_colours`).
    renderer : FrameRenderer

    Returns
    -------
    (H, W, 4) uint8
        Straight RGBA the camera's size; alpha 0 outside the figure.
    """
    if len(colours.colours) != len(geometry.vertices):
        raise InputError(f"expected colours for {len(geometry.vertices)} vertices, got "
                         f"{len(colours.colours)}", argument="colours")
    return renderer.render_colours(geometry.vertices, mesh.faces,
                                   colours.colours.astype(np.float32), geometry.camera)
