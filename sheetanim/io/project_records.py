"""A project's layers as JSON records (serialisation only), as ``project.json`` stores them.

:class:`~sheetanim.project.ProjectLayers` is written under ``layers``::

    {"strokes": {view: [stroke, ...]}, "details": {view: [stroke, ...]},
     "paint": {view: "paint/VIEW.png"}, "style": str or null,
     "edits": [edit, ...], "frame_drawings": {"redraws": [...], "details": [...]},
     "motion": {"bvh": path, "mapping": {canonical: source or null}, "frame": n} or null,
     "key_poses": {"fps", "pixels_per_metre", "seconds_per_key", "path": [[x, y], ...],
                   "path_seconds": [t, ...], "poses": [pose, ...]} or absent}

A stroke is :mod:`sheetanim.io.strokes_json`'s object, a camera
:mod:`sheetanim.io.camera_record`'s. An edit is ``{"frame", "joint", "position": [x, y] or
[x, y, z]}`` plus ``"camera"`` for a pixel target. A frame redraw is ``{"frame", "bones",
"bound"}``, a frame detail ``{"frame", "bound"}``; ``bound`` is
:class:`~sheetanim.appearance.BoundDetails`' arrays as lists. The paint arrays themselves
are PNG files, which :mod:`sheetanim.io.project_file` reads and writes. A sketched key pose
is ``{"frame", "joints": {name: {"drawn": [x, y], "position": [x, y, z]}}, "thickness":
{name: count}}``; projects written before key poses have no ``key_poses`` and read as none.

Schema 1 (before typed layers) kept the same records in a flat ``extras`` object
(``strokes``, ``details``, ``style``, ``edits``, ``frame_drawings``, ``motion`` as
``{"bvh", "mapping"}`` and the current ``frame`` beside it) and the paint as image layers
``colours_VIEW``; :func:`layers_from_extras` reads them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from sheetanim.appearance import BoundDetails, FrameDetail, FrameDrawings, FrameRedraw
from sheetanim.errors import InputError
from sheetanim.io.camera_record import camera_from_record, camera_record
from sheetanim.io.strokes_json import stroke_from_record, stroke_record
from sheetanim.motion import SkeletonEdit
from sheetanim.project import (
    STROKE_LAYERS,
    MotionReference,
    ProjectLayers,
    SketchedMotion,
    SketchedPose,
)
from sheetanim.strokes import Stroke

#: Schema 1's ``extras`` keys, and the prefix of its paint layers' image-layer keys.
LEGACY_EXTRAS = (*STROKE_LAYERS, "style", "edits", "frame_drawings", "motion", "frame")
LEGACY_PAINT_PREFIX = "colours_"


def layers_record(layers: ProjectLayers) -> dict[str, Any]:
    """The JSON record of ``layers``, except ``paint`` (the caller writes the images)."""
    record: dict[str, Any] = {name: strokes_record(getattr(layers, name))
                              for name in STROKE_LAYERS}
    record.update(style=layers.style, edits=[edit_record(e) for e in layers.edits],
                  frame_drawings=frame_drawings_record(layers.frame_drawings),
                  motion=None if layers.motion is None else motion_record(layers.motion))
    if layers.key_poses is not None:
        record["key_poses"] = key_poses_record(layers.key_poses)
    return record


def layers_from_record(record: Any, paint: Mapping[str, np.ndarray]) -> ProjectLayers:
    """Inverse of :func:`layers_record`, with the paint images read by the caller."""
    if not isinstance(record, Mapping):
        raise InputError("expected layers as an object", argument="layers")
    motion = record.get("motion")
    return ProjectLayers(
        **{name: strokes_from_record(record.get(name), name) for name in STROKE_LAYERS},
        paint=paint, style=_style(record.get("style")),
        edits=edits_from_record(record.get("edits") or []),
        frame_drawings=frame_drawings_from_record(record.get("frame_drawings")),
        motion=None if motion is None else motion_from_record(motion),
        key_poses=key_poses_from_record(record.get("key_poses")))


def layers_from_extras(extras: Any, images: Mapping[str, np.ndarray]) -> ProjectLayers:
    """The layers of a schema-1 project: its ``extras`` object and its image layers.

    Raises
    ------
    InputError
        A key or image layer schema 1 never held, or a malformed record.
    """
    if not isinstance(extras, Mapping):
        raise InputError("expected extras to be an object", argument="extras")
    unknown = sorted(set(extras) - set(LEGACY_EXTRAS)) + sorted(
        k for k in images if not k.startswith(LEGACY_PAINT_PREFIX))
    if unknown:
        raise InputError(f"unknown layers {unknown}: expected extras among "
                         f"{', '.join(LEGACY_EXTRAS)} and image layers "
                         f"{LEGACY_PAINT_PREFIX}VIEW", argument="extras")
    motion = extras.get("motion")
    if motion is not None:
        if not isinstance(motion, Mapping):
            raise InputError("expected motion as {bvh, mapping}", argument="motion")
        motion = {**motion, "frame": extras.get("frame", 0)}
    return layers_from_record({**extras, "motion": motion if motion and motion.get("bvh")
                               else None},
                              {k.removeprefix(LEGACY_PAINT_PREFIX): v for k, v in images.items()})


def strokes_record(layer: Mapping[str, tuple[Stroke, ...]]) -> dict[str, list[dict]]:
    """``{view: [stroke record, ...]}``."""
    return {view: [stroke_record(s) for s in strokes] for view, strokes in layer.items()}


def strokes_from_record(records: Any, layer: str) -> dict[str, tuple[Stroke, ...]]:
    """Inverse of :func:`strokes_record` (None reads as no strokes).

    ``layer`` names it in errors.
    """
    if records is None:
        return {}
    if not isinstance(records, Mapping):
        raise InputError(f"expected {layer} as {{view: [stroke, ...]}}", argument=layer)
    out = {}
    for view, items in records.items():
        if not isinstance(items, list):
            raise InputError(f"expected {layer}.{view} as a list of strokes", argument=layer)
        try:
            out[str(view)] = tuple(stroke_from_record(r, f"{layer}.{view}[{n}]")
                                   for n, r in enumerate(items))
        except InputError as exc:
            raise InputError(exc.message, argument=layer) from exc
    return out


def edit_record(edit: SkeletonEdit) -> dict[str, Any]:
    """A skeleton edit's record."""
    record: dict[str, Any] = {"frame": edit.frame, "joint": edit.joint,
                              "position": [float(v) for v in edit.position]}
    if edit.camera is not None:
        record["camera"] = camera_record(edit.camera)
    return record


def edits_from_record(records: Any) -> tuple[SkeletonEdit, ...]:
    """The edits of a list of :func:`edit_record` records."""
    if not isinstance(records, list):
        raise InputError("expected a list of skeleton edit records", argument="edits")
    return tuple(_edit(record, f"edits[{n}]") for n, record in enumerate(records))


def _edit(record: Any, where: str) -> SkeletonEdit:
    if not isinstance(record, Mapping):
        raise InputError(f"{where}: expected an edit object {{frame, joint, position}}",
                         argument="edits")
    camera = record.get("camera")
    return _named("edits", lambda: SkeletonEdit(
        int(record["frame"]), str(record["joint"]), np.array(record["position"], np.float64),
        None if camera is None else camera_from_record(camera)), where)


def motion_record(motion: MotionReference) -> dict[str, Any]:
    """``{"bvh", "mapping", "frame"}``."""
    return {"bvh": motion.path, "mapping": dict(motion.mapping), "frame": motion.frame}


def motion_from_record(record: Any) -> MotionReference:
    """Inverse of :func:`motion_record`."""
    if not isinstance(record, Mapping):
        raise InputError("expected motion as {bvh, mapping, frame}", argument="motion")
    return MotionReference(record.get("bvh"), record.get("mapping") or {},
                           record.get("frame", 0))


def key_poses_record(keys: SketchedMotion) -> dict[str, Any]:
    """The record of sketched key poses (see the module notes)."""
    return {"fps": keys.fps, "pixels_per_metre": keys.pixels_per_metre,
            "seconds_per_key": keys.seconds_per_key, "path": keys.path.round(3).tolist(),
            "path_seconds": keys.path_seconds.round(4).tolist(),
            "poses": [{"frame": p.frame,
                       "joints": {n: {"drawn": [round(float(v), 3) for v in d],
                                      "position": [round(float(v), 6) for v in x]}
                                  for n, d, x in zip(p.names, p.drawn, p.positions,
                                                     strict=True)},
                       "thickness": dict(p.thickness)} for p in keys.poses]}


def key_poses_from_record(record: Any) -> SketchedMotion | None:
    """Inverse of :func:`key_poses_record` (None reads as no key poses)."""
    if record is None:
        return None
    _expect_object(record, "key poses", "{fps, pixels_per_metre, poses, ...}")
    poses = record.get("poses") or []
    if not isinstance(poses, list):
        raise InputError("expected key_poses.poses as a list")
    return SketchedMotion(
        tuple(_named("key_poses", lambda p=p: _sketched_pose(p), f"key_poses.poses[{n}]")
              for n, p in enumerate(poses)),
        record.get("fps", 30.0), record.get("pixels_per_metre", 200.0),
        np.reshape(np.asarray(record.get("path") or [], np.float64), (-1, 2)),
        np.asarray(record.get("path_seconds") or [], np.float64),
        record.get("seconds_per_key", 1.0))


def _sketched_pose(record: Any) -> SketchedPose:
    _expect_object(record, "key pose", "{frame, joints, thickness}")
    joints = record["joints"]
    _expect_object(joints, "key pose's joints", "{name: {drawn, position}}")
    names = tuple(joints)
    return SketchedPose(record["frame"], names,
                        np.reshape([joints[n]["drawn"] for n in names], (-1, 2)),
                        np.reshape([joints[n]["position"] for n in names], (-1, 3)),
                        record.get("thickness") or {})


def bound_details_record(bound: BoundDetails) -> dict[str, Any]:
    """The arrays of ``bound`` as lists (barycentric and offsets rounded to 1e-7)."""
    return {"view": bound.view, "stroke_index": bound.stroke_index.tolist(),
            "faces": bound.faces.tolist(), "barycentric": bound.barycentric.round(7).tolist(),
            "offsets": bound.offsets.round(7).tolist(), "pressure": bound.pressure.tolist(),
            "widths": bound.widths.tolist(), "colours": bound.colours.tolist(),
            "pixels_per_metre": bound.pixels_per_metre}


def bound_details_from_record(record: Any) -> BoundDetails:
    """Inverse of :func:`bound_details_record`."""
    if not isinstance(record, Mapping):
        raise InputError("expected a bound-details object", argument="details")
    return _named("details", lambda: BoundDetails(
        str(record["view"]), record["stroke_index"], record["faces"],
        np.reshape(record["barycentric"], (-1, 3)), np.reshape(record["offsets"], (-1, 3)),
        record["pressure"], record["widths"], np.reshape(record["colours"], (-1, 4)),
        float(record["pixels_per_metre"])), "bound details")


def frame_drawings_record(drawings: FrameDrawings) -> dict[str, list[dict]]:
    """``{"redraws": [...], "details": [...]}``."""
    return {"redraws": [{"frame": r.frame, "bones": r.bones.tolist(),
                         "bound": bound_details_record(r.bound)} for r in drawings.redraws],
            "details": [{"frame": d.frame, "bound": bound_details_record(d.bound)}
                        for d in drawings.details]}


def frame_drawings_from_record(record: Any) -> FrameDrawings:
    """Inverse of :func:`frame_drawings_record` (None reads as nothing drawn).

    InputError naming the bad entry.
    """
    if record is None:
        return FrameDrawings()
    if not isinstance(record, Mapping):
        raise InputError("expected frame drawings as {redraws: [...], details: [...]}",
                         argument="frame_drawings")
    out = {}
    for name, build in (("redraws", _frame_redraw), ("details", _frame_detail)):
        items = record.get(name) or []
        if not isinstance(items, list):
            raise InputError(f"expected frame_drawings.{name} as a list",
                             argument="frame_drawings")
        out[name] = tuple(_named("frame_drawings", lambda b=build, i=item: b(i),
                                 f"frame_drawings.{name}[{n}]")
                          for n, item in enumerate(items))
    return FrameDrawings(**out)


def _frame_redraw(record: Any) -> FrameRedraw:
    _expect_object(record, "frame redraw", "{frame, bones, bound}")
    return FrameRedraw(record["frame"], record["bones"],
                       bound_details_from_record(record["bound"]))


def _frame_detail(record: Any) -> FrameDetail:
    _expect_object(record, "frame detail", "{frame, bound}")
    return FrameDetail(record["frame"], bound_details_from_record(record["bound"]))


def _expect_object(record: Any, what: str, keys: str) -> None:
    if not isinstance(record, Mapping):
        raise InputError(f"expected a {what} object {keys}")


def _style(style: Any) -> str | None:
    if style is not None and not isinstance(style, str):
        raise InputError(f"expected a style name or null, got {style!r:.40}", argument="style")
    return style


def _named(argument: str, build: Callable[[], Any], where: str | None = None) -> Any:
    """``build()``, a malformed record as an InputError.

    ``build()``, a malformed record (a missing key, a wrong type) as InputError naming ``where`` and
    ``argument``.
    """
    try:
        return build()
    except InputError as exc:
        prefix = "" if where is None else f"{where}: "
        raise InputError(f"{prefix}{exc.message}", argument=argument) from exc
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{where or argument}: expected a record ({type(exc).__name__}: "
                         f"{exc})", argument=argument) from exc
