"""Strokes and details drawn over a generated frame (SheetAnim: the animator edits "the strokes
produced by our method" at any frame).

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

Records (:meth:`FrameDrawings.to_record`) are plain JSON for ``Project.extras``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from sheetanim.appearance import BoundDetails, bind_details_to_surface, place_details
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.render import FrameCurves, FrameGeometry, FrameRenderer, extract_bone_curves
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.strokes import Stroke, resample_stroke

#: Key of the frame drawings in ``Project.extras``.
EXTRAS_KEY = "frame_drawings"


def _frame_number(frame: Any) -> int:
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or frame < 0:
        raise InputError(f"expected a frame number >= 0, got {frame!r}", argument="frame")
    return int(frame)


@dataclass(frozen=True, eq=False)
class FrameRedraw:
    """Strokes redrawn over one generated frame, bound to the mesh.

    Parameters
    ----------
    frame : int
        Motion frame they were drawn on and replace the lines of.
    bones : (s,) int64
        Bone each stroke is drawn for (the bone whose curve it runs along).
    bound : BoundDetails
        The ``s`` strokes' samples bound to the mesh surface.
    """

    frame: int
    bones: np.ndarray
    bound: BoundDetails

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", _frame_number(self.frame))
        if not isinstance(self.bound, BoundDetails):
            raise InputError(f"expected BoundDetails, got {type(self.bound).__name__}",
                             argument="bound")
        bones = frozen_array(self.bones, np.int64).reshape(-1)
        if len(bones) != len(self.bound.widths) or (len(bones) and bones.min() < 0):
            raise InputError(f"expected one bone index >= 0 per stroke "
                             f"({len(self.bound.widths)}), got {len(bones)}", argument="bones")
        object.__setattr__(self, "bones", bones)

    def to_record(self) -> dict[str, Any]:
        return {"frame": self.frame, "bones": self.bones.tolist(),
                "bound": self.bound.to_record()}

    @classmethod
    def from_record(cls, record: Any) -> FrameRedraw:
        return _from_record(record, "frame redraw", "{frame, bones, bound}", lambda r: cls(
            r["frame"], r["bones"], BoundDetails.from_record(r["bound"])))


@dataclass(frozen=True, eq=False)
class FrameDetail:
    """A detail drawn on a generated frame, bound to the mesh (shown in every frame).

    Parameters
    ----------
    frame : int
        Motion frame it was drawn on.
    bound : BoundDetails
    """

    frame: int
    bound: BoundDetails

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", _frame_number(self.frame))
        if not isinstance(self.bound, BoundDetails):
            raise InputError(f"expected BoundDetails, got {type(self.bound).__name__}",
                             argument="bound")

    def to_record(self) -> dict[str, Any]:
        return {"frame": self.frame, "bound": self.bound.to_record()}

    @classmethod
    def from_record(cls, record: Any) -> FrameDetail:
        return _from_record(record, "frame detail", "{frame, bound}", lambda r: cls(
            r["frame"], BoundDetails.from_record(r["bound"])))


def _from_record(record: Any, what: str, keys: str, build: Callable[[Mapping], Any]):
    """``build(record)``, with a malformed record reported as InputError naming ``what``."""
    if not isinstance(record, Mapping):
        raise InputError(f"expected a {what} object {keys}", argument="frame_drawings")
    try:
        return build(record)
    except InputError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"expected a {what} record ({exc})",
                         argument="frame_drawings") from exc


@dataclass(frozen=True, eq=False)
class FrameDrawings:
    """Everything drawn over generated frames, in the order it was drawn.

    Parameters
    ----------
    redraws : tuple of FrameRedraw
    details : tuple of FrameDetail
    """

    redraws: tuple[FrameRedraw, ...] = ()
    details: tuple[FrameDetail, ...] = ()

    def __post_init__(self) -> None:
        for name, kind in (("redraws", FrameRedraw), ("details", FrameDetail)):
            items = tuple(getattr(self, name))
            if not all(isinstance(item, kind) for item in items):
                raise InputError(f"expected {name} as {kind.__name__} objects", argument=name)
            object.__setattr__(self, name, items)

    def __bool__(self) -> bool:
        return bool(self.redraws or self.details)

    def redraws_at(self, frame: int) -> tuple[FrameRedraw, ...]:
        return tuple(r for r in self.redraws if r.frame == frame)

    @property
    def redrawn_frames(self) -> frozenset[int]:
        return frozenset(r.frame for r in self.redraws)

    def to_record(self) -> dict[str, Any]:
        return {"redraws": [r.to_record() for r in self.redraws],
                "details": [d.to_record() for d in self.details]}

    @classmethod
    def from_record(cls, record: Any) -> FrameDrawings:
        """Rebuild from :meth:`to_record`; InputError naming the bad entry."""
        if record is None:
            return cls()
        if not isinstance(record, Mapping):
            raise InputError("expected frame drawings as {redraws: [...], details: [...]}",
                             argument="frame_drawings")
        out = {}
        for name, kind in (("redraws", FrameRedraw), ("details", FrameDetail)):
            items = record.get(name) or []
            if not isinstance(items, list):
                raise InputError(f"expected frame_drawings.{name} as a list",
                                 argument="frame_drawings")
            parsed = []
            for n, item in enumerate(items):
                try:
                    parsed.append(kind.from_record(item))
                except InputError as exc:
                    raise InputError(f"frame_drawings.{name}[{n}]: {exc.message}",
                                     argument="frame_drawings") from exc
            out[name] = tuple(parsed)
        return cls(**out)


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
    frame = _frame_number(frame)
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
    frame = _frame_number(frame)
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
