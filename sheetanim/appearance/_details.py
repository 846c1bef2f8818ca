"""Details drawn on the sheet or on a generated frame, carried by the mesh (SheetAnim 5.3).

A detail (glasses, a pocket, a smile) is a set of strokes that are not style strokes. Its
strokes are resampled uniformly; each sample binds to the mesh surface it was drawn on: the
visible face under the sample's pixel in the drawing's view (the nearest covered pixel's face
for samples just off the figure), as barycentric coordinates plus a small offset in that
face's own frame. In every frame a sample moves with its face, and is dropped when the surface
point is hidden (depth test against the frame's depth buffer) or its face turned away, so
occlusion by moving parts and changing viewpoints is right; strokes split where samples are
hidden.

The paper binds each sample to its nearest mesh vertex and moves it by that vertex's motion;
binding to the face is the same idea with sub-vertex precision, and it turns with the surface.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy import ndimage

from sheetanim.appearance._colour import towards_camera, visible_points
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.render import FrameGeometry, FrameRenderer, skin
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.strokes import Stroke, resample_stroke

#: Sample spacing along detail strokes, pixels of the drawing.
SAMPLE_SPACING_PX = 1.0


class PoseLike(Protocol):
    """What binding needs of a pose.

    A :class:`~sheetanim.registration.ViewPose` or :class:`FramePose`.
    """

    rotations: np.ndarray
    root_position: np.ndarray
    camera: Camera


@dataclass(frozen=True, eq=False)
class FramePose:
    """The pose and camera of a generated frame, for details drawn on it.

    Parameters
    ----------
    rotations : (J, 4) float64
        Local joint rotations of the frame (``motion.rotations[frame]``).
    root_position : (3,) float64
    camera : Camera
        The frame's camera (any projection); strokes are in its pixels.
    """

    rotations: np.ndarray
    root_position: np.ndarray
    camera: Camera


@dataclass(frozen=True, eq=False)
class BoundDetails:
    """Detail stroke samples bound to the mesh surface.

    Parameters
    ----------
    view : str
        Where the details were drawn (``'front'``, ``'side'`` or e.g. ``'frame 12'``).
    stroke_index : (n,) int64
        Which input stroke each sample came from; samples of one stroke are consecutive.
    faces : (n,) int64
        Face each sample is bound to.
    barycentric : (n, 3) float64
        Barycentric coordinates of the surface anchor in that face.
    offsets : (n, 3) float64
        Sample minus anchor in the face's frame (edge 0-1, in-plane normal, face normal),
        metres; near zero for samples drawn on the figure.
    pressure : (n,) float64
    widths : (s,) float64
        Width of each input stroke, pixels of the drawing.
    colours : (s, 4) float64
    pixels_per_metre : float
        Scale of the drawing's camera at the figure; placed widths scale with the frame's.
    """

    view: str
    stroke_index: np.ndarray
    faces: np.ndarray
    barycentric: np.ndarray
    offsets: np.ndarray
    pressure: np.ndarray
    widths: np.ndarray
    colours: np.ndarray
    pixels_per_metre: float

    def __post_init__(self) -> None:
        n = len(np.asarray(self.faces))
        arrays = {"stroke_index": (np.int64, (n,)), "faces": (np.int64, (n,)),
                  "barycentric": (np.float64, (n, 3)), "offsets": (np.float64, (n, 3)),
                  "pressure": (np.float64, (n,)), "widths": (np.float64, None),
                  "colours": (np.float64, None)}
        for name, (dtype, shape) in arrays.items():
            value = frozen_array(getattr(self, name), dtype)
            if shape is not None and value.shape != shape:
                raise InputError(f"expected {name} of shape {shape}, got {value.shape}",
                                 argument=name)
            object.__setattr__(self, name, value)
        s = len(self.widths)
        if self.colours.shape != (s, 4) or (n and (self.stroke_index.min() < 0
                                                   or self.stroke_index.max() >= s)):
            raise InputError(f"expected ({s}, 4) colours and stroke indices below {s}",
                             argument="colours/stroke_index")

    def __len__(self) -> int:
        return len(self.faces)


def pixels_per_metre(camera: Camera, point: np.ndarray) -> float:
    """Image pixels per metre of a plane facing the camera through ``point`` (3,)."""
    if camera.is_orthographic:
        return camera.height / (2.0 * camera.ymag)
    depth = float(camera.view_depth(np.asarray(point, np.float64)[None])[0])
    return camera.height / (2.0 * max(depth, 1e-9) * np.tan(camera.yfov / 2.0))


def unproject(camera: Camera, pixels: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """World points at a known view depth whose projections are given pixels.

    (N, 3) float64: world points at view ``depth`` (N,) whose projections are ``pixels`` (N, 2); the
    inverse of :meth:`Camera.project` at a known depth.
    """
    px = np.asarray(pixels, np.float64)
    ndc_x = 2.0 * px[:, 0] / camera.width - 1.0
    ndc_y = 1.0 - 2.0 * px[:, 1] / camera.height
    if camera.is_orthographic:
        x, y = ndc_x * camera.xmag, ndc_y * camera.ymag
    else:
        half_y = np.tan(camera.yfov / 2.0)
        x = ndc_x * depth * half_y * camera.width / camera.height
        y = ndc_y * depth * half_y
    local = np.column_stack([x, y, -np.asarray(depth, np.float64)])
    return local @ camera.pose[:3, :3].T + camera.pose[:3, 3]


def _face_frames(triangles: np.ndarray) -> np.ndarray:
    """(T, 3, 3) float64: rows = unit edge 0-1, in-plane perpendicular, unit normal."""
    e1 = triangles[:, 1] - triangles[:, 0]
    n = np.cross(e1, triangles[:, 2] - triangles[:, 0])
    e1 = e1 / np.maximum(np.linalg.norm(e1, axis=1, keepdims=True), 1e-12)
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return np.stack([e1, np.cross(n, e1), n], axis=1)


def _barycentric_2d(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(N, 3) barycentric coordinates of 2D points in 2D triangles (N, 3, 2), clamped inside."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    v0, v1, v2 = b - a, c - a, points - a
    d00 = np.einsum("ij,ij->i", v0, v0)
    d01 = np.einsum("ij,ij->i", v0, v1)
    d11 = np.einsum("ij,ij->i", v1, v1)
    d20 = np.einsum("ij,ij->i", v2, v0)
    d21 = np.einsum("ij,ij->i", v2, v1)
    denom = d00 * d11 - d01 * d01
    safe = np.where(np.abs(denom) < 1e-12, 1.0, denom)
    v = np.where(np.abs(denom) < 1e-12, 1 / 3, (d11 * d20 - d01 * d21) / safe)
    w = np.where(np.abs(denom) < 1e-12, 1 / 3, (d00 * d21 - d01 * d20) / safe)
    bary = np.clip(np.column_stack([1.0 - v - w, v, w]), 0.0, None)
    return bary / np.maximum(bary.sum(axis=1, keepdims=True), 1e-12)


def _check_strokes(strokes) -> tuple[Stroke, ...]:
    strokes = tuple(strokes)
    for n, stroke in enumerate(strokes):
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, item {n} is {type(stroke).__name__}",
                             argument="strokes")
    return strokes


def bind_details_to_surface(strokes: Sequence[Stroke], view: str, posed_vertices: np.ndarray,
                            mesh: RiggedMesh, camera: Camera,
                            renderer: FrameRenderer) -> BoundDetails:
    """Bind detail strokes drawn over ``mesh`` posed at ``posed_vertices`` seen by ``camera``.

    Parameters
    ----------
    strokes : sequence of Stroke
        In ``camera``'s pixels.
    view : str
        Label kept in the result.
    posed_vertices : (V, 3) float64
    mesh : RiggedMesh
    camera : Camera
    renderer : FrameRenderer

    Returns
    -------
    BoundDetails
    """
    strokes = _check_strokes(strokes)
    verts = np.asarray(posed_vertices, np.float64)
    if verts.shape != mesh.vertices.shape:
        raise InputError(f"expected {mesh.vertices.shape} posed vertices, got {verts.shape}",
                         argument="posed_vertices")
    face_ids = renderer.render_face_ids(verts, mesh.faces, camera)
    covered = face_ids >= 0
    if strokes and not covered.any():
        raise InputError("the mesh is not in view of the camera the details were drawn in",
                         argument="camera")
    points, pressure, index = [], [], []
    for n, stroke in enumerate(strokes):
        sampled = resample_stroke(stroke, SAMPLE_SPACING_PX)
        points.append(sampled.points)
        pressure.append(sampled.pressure)
        index.append(np.full(len(sampled.points), n))
    ppm = pixels_per_metre(camera, verts.mean(axis=0))
    if not points:
        return BoundDetails(view, np.zeros(0), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)),
                            np.zeros(0), np.zeros(0), np.zeros((0, 4)), ppm)
    points = np.concatenate(points)
    h, w = covered.shape
    cols = np.clip(np.floor(points[:, 0]).astype(np.int64), 0, w - 1)
    rows = np.clip(np.floor(points[:, 1]).astype(np.int64), 0, h - 1)
    # Samples off the figure anchor at the nearest covered pixel and keep their offset.
    _, (near_r, near_c) = ndimage.distance_transform_edt(~covered, return_indices=True)
    on_figure = covered[rows, cols]
    rows, cols = near_r[rows, cols], near_c[rows, cols]
    faces = face_ids[rows, cols].astype(np.int64)
    tri = verts[mesh.faces[faces]]
    anchor_px = np.where(on_figure[:, None], points, np.column_stack([cols + 0.5, rows + 0.5]))
    corners = camera.project(tri.reshape(-1, 3)).reshape(-1, 3, 2)
    bary = _barycentric_2d(anchor_px, corners)
    anchor = np.einsum("nk,nka->na", bary, tri)
    drawn = unproject(camera, points, camera.view_depth(anchor))
    offsets = np.einsum("nab,nb->na", _face_frames(tri), drawn - anchor)
    return BoundDetails(view, np.concatenate(index), faces, bary, offsets,
                        np.concatenate(pressure), [s.width for s in strokes],
                        [s.colour for s in strokes], ppm)


def bind_details(strokes: Sequence[Stroke], view: str, pose: PoseLike, mesh: RiggedMesh,
                 renderer: FrameRenderer) -> BoundDetails:
    """Bind detail strokes drawn on a sheet view or a generated frame to the mesh.

    Parameters
    ----------
    strokes : sequence of Stroke
        Detail strokes in the pixels of ``pose.camera`` (source-image pixels for a sheet
        view's :class:`~sheetanim.registration.ViewPose`).
    view : str
        Label kept in the result (``'front'``, ``'side'``, ``'frame 12'``).
    pose : ViewPose or FramePose
        The pose (``rotations`` (J, 4), ``root_position`` (3,)) and ``camera`` the strokes were
        drawn over; the mesh's own skeleton is posed with them.
    mesh : RiggedMesh
        Registered mesh in its rest pose.
    renderer : FrameRenderer

    Returns
    -------
    BoundDetails
    """
    for attribute in ("rotations", "root_position", "camera"):
        if not hasattr(pose, attribute):
            raise InputError(f"expected a pose with rotations, root_position and camera; "
                             f"{type(pose).__name__} has no {attribute}", argument="pose")
    posed = skin(mesh, pose.rotations, pose.root_position)
    return bind_details_to_surface(strokes, view, posed, mesh, pose.camera, renderer)


def place_details(bound: BoundDetails, geometry: FrameGeometry, mesh: RiggedMesh, *,
                  depth_tolerance: float = 0.01, min_samples: int = 2) -> tuple[Stroke, ...]:
    """The details as strokes in one frame: samples follow their faces, hidden ones drop out.

    Parameters
    ----------
    bound : BoundDetails
    geometry : FrameGeometry
        The frame's posed vertices, camera and depth buffer.
    mesh : RiggedMesh
        The mesh the details are bound to (for its faces).
    depth_tolerance : float
        How far behind the frame's visible surface (metres) a sample still shows.
    min_samples : int
        Shortest visible run kept as a stroke.

    Returns
    -------
    tuple of Stroke
        In the frame's pixels; a stroke hidden in the middle comes out as two.
    """
    if len(geometry.vertices) != len(mesh.vertices):
        raise InputError("the frame's vertices do not belong to this mesh", argument="mesh")
    if len(bound) and bound.faces.max() >= len(mesh.faces):
        raise InputError("the details are bound to faces this mesh does not have",
                         argument="bound")
    if len(bound) == 0:
        return ()
    camera = geometry.camera
    tri = np.asarray(geometry.vertices, np.float64)[mesh.faces[bound.faces]]
    anchor = np.einsum("nk,nka->na", bound.barycentric, tri)
    frames = _face_frames(tri)
    points3 = anchor + np.einsum("nab,na->nb", frames, bound.offsets)
    visible = visible_points(anchor, camera, geometry.buffers.depth, depth_tolerance)
    # A face turned away hides its samples even where the depth test cannot tell (along the
    # silhouette, where the neighbourhood's farthest depth is the background).
    visible &= np.einsum("na,na->n", frames[:, 2], towards_camera(camera, anchor)) > 0.0
    px = camera.project(points3)
    visible &= np.all(np.isfinite(px), axis=1)
    scale = pixels_per_metre(camera, anchor.mean(axis=0)) / bound.pixels_per_metre
    out = []
    # Runs of consecutive visible samples of one stroke become strokes.
    key = np.where(visible, bound.stroke_index, -1)
    breaks = np.flatnonzero(np.diff(key) != 0) + 1
    for run in np.split(np.arange(len(key)), breaks):
        s = int(key[run[0]])
        if s < 0 or len(run) < max(2, min_samples):
            continue
        out.append(Stroke(px[run], bound.pressure[run], float(bound.widths[s] * scale),
                          bound.colours[s]))
    return tuple(out)
