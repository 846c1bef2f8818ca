"""Strokes and details drawn over a generated frame.

(SheetAnim: the animator edits "the strokes produced by our method" at any frame).

Both are bound to the mesh surface as :mod:`sheetanim.appearance._details` binds details
(:func:`~sheetanim.appearance.bind_details_to_surface` at the frame's posed vertices and camera),
so they do not depend on the camera or image size they were drawn in: any later render of the
frame places them with :func:`~sheetanim.appearance.place_details`.

* A :class:`FrameRedraw` replaces the lines of one frame: each of its strokes belongs to the
  bone whose curve it runs along (most of its samples lie nearest that bone's curves in the
  drawing's frame), and when that frame is rendered, a bone with a visible redrawn stroke is
  drawn with its redrawn strokes instead of the synthesized ones (:func:`redrawn_strokes`).
  Other frames and the temporal smoothing's reference strokes are untouched: a redraw is a
  correction of one frame's output.
* A :class:`FrameDetail` is a detail drawn on a frame; from then on it is a detail like any
  drawn on the sheet, shown in every frame where its surface is visible.

The data types are :mod:`sheetanim.appearance`'s, their JSON records
:mod:`sheetanim.io.project_records`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from scipy.spatial import cKDTree

from sheetanim.appearance import (
    BoundDetails,
    FrameDetail,
    FrameRedraw,
    bind_details_to_surface,
    frame_number,
    place_details,
)
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render import FrameCurves, FrameGeometry, FrameRenderer, extract_bone_curves
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.strokes import Stroke, resample_stroke


def assign_bones(strokes: Sequence[Stroke], curves: FrameCurves,
                 spacing_px: float = 1.0) -> np.ndarray:
    """(s,) int64: for each stroke, the bone of the curves most of its samples lie nearest.

    Parameters
    ----------
    strokes : sequence of Stroke
        In the pixels the curves were traced in.
    curves : FrameCurves
        The frame's bone curves.
    spacing_px : float
        Stroke resampling, so long and short segments weigh by length.
    """
    strokes = tuple(strokes)
    if not strokes:
        return np.zeros(0, np.int64)
    if not len(curves):
        raise InputError("the frame has no curves to redraw (is the figure in view?)",
                         argument="curves")
    bones = curves.all_bones()
    tree = cKDTree(curves.all_points())
    out = []
    for stroke in strokes:
        if not isinstance(stroke, Stroke):
            raise InputError(f"expected Stroke objects, got {type(stroke).__name__}",
                             argument="strokes")
        _, nearest = tree.query(resample_stroke(stroke, spacing_px).points)
        votes = np.bincount(bones[nearest])
        out.append(int(np.argmax(votes)))
    return np.asarray(out, np.int64)


def bind_frame_redraw(strokes: Sequence[Stroke], frame: int, posed_vertices: np.ndarray,
                      mesh: RiggedMesh, camera: Camera, renderer: FrameRenderer,
                      curves: FrameCurves | None = None) -> FrameRedraw:
    """Strokes drawn over frame ``frame`` (seen by ``camera``) as a redraw of its lines.

    Parameters
    ----------
    strokes : sequence of Stroke
        In ``camera``'s pixels.
    frame : int
    posed_vertices : (V, 3) float64
        The mesh in that frame's pose.
    mesh : RiggedMesh
        Registered mesh, rest pose.
    camera : Camera
    renderer : FrameRenderer
    curves : FrameCurves, optional
        The frame's curves in ``camera``'s pixels; traced from a render when omitted.
    """
    frame = frame_number(frame)
    strokes = tuple(strokes)
    if curves is None:
        verts = np.asarray(posed_vertices, np.float64)
        if verts.shape != mesh.vertices.shape:
            raise InputError(f"expected {mesh.vertices.shape} posed vertices, got "
                             f"{verts.shape}", argument="posed_vertices")
        curves = extract_bone_curves(renderer.render(verts, mesh.faces, mesh.face_bones,
                                                     camera))
    bones = assign_bones(strokes, curves)
    bound = bind_details_to_surface(strokes, f"frame {frame}", posed_vertices, mesh, camera,
                                    renderer)
    return FrameRedraw(frame, bones, bound)


def bind_frame_detail(strokes: Sequence[Stroke], frame: int, posed_vertices: np.ndarray,
                      mesh: RiggedMesh, camera: Camera, renderer: FrameRenderer) -> FrameDetail:
    """Detail strokes drawn over frame ``frame`` (in ``camera``'s pixels), bound to the mesh."""
    frame = frame_number(frame)
    return FrameDetail(frame, bind_details_to_surface(strokes, f"frame {frame}",
                                                      posed_vertices, mesh, camera, renderer))


def _stroke_subset(bound: BoundDetails, keep: np.ndarray) -> BoundDetails:
    """The samples of the strokes ``keep`` (s,) bool, renumbered."""
    samples = keep[bound.stroke_index]
    renumber = np.cumsum(keep) - 1
    return BoundDetails(bound.view, renumber[bound.stroke_index[samples]], bound.faces[samples],
                        bound.barycentric[samples], bound.offsets[samples],
                        bound.pressure[samples], bound.widths[keep], bound.colours[keep],
                        bound.pixels_per_metre)


def redrawn_strokes(redraws: Sequence[FrameRedraw], geometry: FrameGeometry, mesh: RiggedMesh,
                    strokes_by_bone: Mapping[int, Sequence[Stroke]]) -> tuple[Stroke, ...]:
    """A frame's line strokes with the redrawn bones replaced.

    Parameters
    ----------
    redraws : sequence of FrameRedraw
        Drawn on this frame (others are ignored).
    geometry : FrameGeometry
        The frame being rendered (any camera and size).
    mesh : RiggedMesh
    strokes_by_bone : mapping of int to sequence of Stroke
        The synthesized (or plain curve) strokes of each bone, frame pixels.

    Returns
    -------
    tuple of Stroke
        Bones in increasing order; a bone whose redrawn strokes are all hidden in this view
        keeps its synthesized strokes.
    """
    placed: dict[int, list[Stroke]] = {}
    for redraw in redraws:
        if not isinstance(redraw, FrameRedraw):
            raise InputError(f"expected FrameRedraw objects, got {type(redraw).__name__}",
                             argument="redraws")
        if redraw.frame != geometry.frame:
            continue
        for bone in np.unique(redraw.bones):
            shown = place_details(_stroke_subset(redraw.bound, redraw.bones == bone),
                                  geometry, mesh)
            if shown:
                placed.setdefault(int(bone), []).extend(shown)
    out: list[Stroke] = []
    for bone in sorted(set(strokes_by_bone) | set(placed)):
        out.extend(placed[bone] if bone in placed else strokes_by_bone[bone])
    return tuple(out)
