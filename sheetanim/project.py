"""A sheetanim project: the model sheet's views, their joints, and what later steps add.

Plain data; :mod:`sheetanim.io.project_file` saves and loads it as a ``NAME.sheetanim/``
folder. It holds what the stages up to ``appearance`` produce (the sheet's views, the
registration, and in :class:`ProjectLayers` what the animator drew, painted and chose), so it
imports them; ``animation`` makes frames from a project.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np

from sheetanim.appearance import FrameDrawings
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.motion import SkeletonEdit
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import VIEW_NAMES, SheetView, ViewJoints
from sheetanim.strokes import Stroke

#: The stroke layers of a view: style strokes and details.
STROKE_LAYERS = ("strokes", "details")


@dataclass(frozen=True, eq=False)
class MotionReference:
    """The motion a project animates with: a BVH file, fixes to its joint mapping, a frame.

    Parameters
    ----------
    path : str
        The BVH file (not copied into the project).
    mapping : mapping of str to str or None
        Canonical joint -> source joint (None: absent), overriding the automatic mapping.
    frame : int
        The frame the animator was looking at, >= 0.
    """

    path: str
    mapping: Mapping[str, str | None] = field(default_factory=dict)
    frame: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.path, str) or not self.path:
            raise InputError(f"expected a BVH path, got {self.path!r}", argument="motion.path")
        if not isinstance(self.mapping, Mapping) or not all(
                isinstance(k, str) and (v is None or isinstance(v, str))
                for k, v in self.mapping.items()):
            raise InputError(f"expected a joint mapping {{canonical: source or None}}, got "
                             f"{self.mapping!r:.80}", argument="motion.mapping")
        if isinstance(self.frame, bool) or not isinstance(self.frame, (int, np.integer)) \
                or self.frame < 0:
            raise InputError(f"expected a frame >= 0, got {self.frame!r}",
                             argument="motion.frame")
        object.__setattr__(self, "mapping", MappingProxyType(dict(self.mapping)))
        object.__setattr__(self, "frame", int(self.frame))


@dataclass(frozen=True, eq=False)
class SketchedPose:
    """A key pose sketched as a stick figure, at a frame of the key-pose animation.

    Parameters
    ----------
    frame : int
        The frame it is the key of, >= 0.
    names : tuple of str
        Its joints (canonical names).
    drawn : (J, 2) float64
        Where each joint was drawn, stage pixels (x right, y down).
    positions : (J, 3) float64
        The pose lifted to 3D (as accepted), metres in the drawing's camera frame: x right,
        y up, z toward the viewer, the pelvis at the origin.
    thickness : mapping of str to int
        Extra strokes drawn over each joint or bone (by its child joint): depth cues.
    """

    frame: int
    names: tuple[str, ...]
    drawn: np.ndarray
    positions: np.ndarray
    thickness: Mapping[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = tuple(self.names)
        n = len(names)
        if isinstance(self.frame, bool) or not isinstance(self.frame, (int, np.integer)) \
                or self.frame < 0:
            raise InputError(f"expected a frame >= 0, got {self.frame!r}", argument="frame")
        if n == 0 or len(set(names)) != n or not all(isinstance(x, str) for x in names):
            raise InputError("expected unique joint names", argument="names")
        drawn, positions = np.asarray(self.drawn, np.float64), np.asarray(self.positions,
                                                                         np.float64)
        if drawn.shape != (n, 2) or positions.shape != (n, 3) or not (
                np.all(np.isfinite(drawn)) and np.all(np.isfinite(positions))):
            raise InputError(f"expected finite ({n}, 2) drawn and ({n}, 3) positions, got "
                             f"{drawn.shape} and {positions.shape}", argument="positions")
        if not isinstance(self.thickness, Mapping) or not all(
                isinstance(k, str) and isinstance(v, (int, np.integer)) and v >= 0
                and not isinstance(v, bool) for k, v in self.thickness.items()):
            raise InputError("expected thickness as {joint: count >= 0}", argument="thickness")
        for attr, value in (("names", names), ("drawn", frozen_array(drawn)),
                            ("positions", frozen_array(positions)),
                            ("thickness", MappingProxyType(
                                {k: int(v) for k, v in self.thickness.items()})),
                            ("frame", int(self.frame))):
            object.__setattr__(self, attr, value)


@dataclass(frozen=True, eq=False)
class SketchedMotion:
    """Key poses sketched as stick figures, the motion path drawn and the timing.

    Parameters
    ----------
    poses : tuple of SketchedPose
        The key poses, in frame order, one per frame.
    fps : float
        Frames per second of the animation they make.
    pixels_per_metre : float
        Stage pixels per metre of the skeleton they were drawn against.
    path : (n, 2) float64
        The motion path drawn, stage pixels; (0, 2) when none was.
    path_seconds : (n,) float64
        When each path point was drawn, seconds from the path's first, non-decreasing
        (the "act it out" timing).
    seconds_per_key : float
        The even timing chosen (1 s by default).
    """

    poses: tuple[SketchedPose, ...] = ()
    fps: float = 30.0
    pixels_per_metre: float = 200.0
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    path_seconds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    seconds_per_key: float = 1.0

    def __post_init__(self) -> None:
        poses = tuple(self.poses)
        if not all(isinstance(p, SketchedPose) for p in poses):
            raise InputError("expected poses as SketchedPose objects", argument="poses")
        frames = [p.frame for p in poses]
        if frames != sorted(set(frames)):
            raise InputError(f"expected key poses in frame order, one a frame, got frames "
                             f"{frames}", argument="poses")
        path = np.asarray(self.path, np.float64).reshape(-1, 2)
        seconds = np.asarray(self.path_seconds, np.float64).reshape(-1)
        if len(seconds) != len(path) or not (np.all(np.isfinite(path))
                                             and np.all(np.isfinite(seconds))) \
                or np.any(np.diff(seconds) < 0):
            raise InputError(f"expected a finite (n, 2) path with n non-decreasing times, got "
                             f"{path.shape} and {seconds.shape}", argument="path")
        for name in ("fps", "pixels_per_metre", "seconds_per_key"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
                    or not (np.isfinite(value) and value > 0):
                raise InputError(f"expected a positive {name}, got {value!r}", argument=name)
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "poses", poses)
        object.__setattr__(self, "path", frozen_array(path))
        object.__setattr__(self, "path_seconds", frozen_array(seconds))

    def pose_at(self, frame: int) -> SketchedPose | None:
        """The key pose of ``frame``, or None."""
        return next((p for p in self.poses if p.frame == frame), None)


@dataclass(frozen=True, eq=False)
class ProjectLayers:
    """What the animator added to a project: drawings, paint, corrections and choices.

    Parameters
    ----------
    strokes : mapping of str to tuple of Stroke
        Style strokes drawn over each view, keyed by view, source-image pixels.
    details : mapping of str to tuple of Stroke
        Detail strokes (glasses, pockets) drawn over each view, keyed by view.
    paint : mapping of str to (H, W, 4) uint8
        RGBA paint over each source image, keyed by the first view drawn on that image, the
        image's size; read-only.
    frame_drawings : FrameDrawings
        Strokes redrawn and details drawn over generated frames, bound to the mesh.
    edits : tuple of SkeletonEdit
        Pose corrections, in the order they were made.
    style : str or None
        The stroke style chosen to draw frames with (``'drawn'`` or a bundled style's name);
        None when none was chosen.
    motion : MotionReference or None
        The motion loaded to animate with.
    key_poses : SketchedMotion or None
        Key poses sketched as stick figures; when it holds poses they make the motion
        (instead of ``motion``'s BVH).

    Views without strokes are left out of ``strokes`` and ``details``.
    """

    strokes: Mapping[str, tuple[Stroke, ...]] = field(default_factory=dict)
    details: Mapping[str, tuple[Stroke, ...]] = field(default_factory=dict)
    paint: Mapping[str, np.ndarray] = field(default_factory=dict)
    frame_drawings: FrameDrawings = field(default_factory=FrameDrawings)
    edits: tuple[SkeletonEdit, ...] = ()
    style: str | None = None
    motion: MotionReference | None = None
    key_poses: SketchedMotion | None = None

    def __post_init__(self) -> None:
        for layer in STROKE_LAYERS:
            object.__setattr__(self, layer, MappingProxyType(
                _strokes_by_view(getattr(self, layer), layer)))
        object.__setattr__(self, "paint", MappingProxyType(_paint_layers(self.paint)))
        if not isinstance(self.frame_drawings, FrameDrawings):
            raise InputError(f"expected FrameDrawings, got {type(self.frame_drawings).__name__}",
                             argument="frame_drawings")
        edits = tuple(self.edits)
        if not all(isinstance(e, SkeletonEdit) for e in edits):
            raise InputError("expected edits as SkeletonEdit objects", argument="edits")
        object.__setattr__(self, "edits", edits)
        if self.style is not None and not isinstance(self.style, str):
            raise InputError(f"expected a style name or None, got {self.style!r}",
                             argument="style")
        if self.motion is not None and not isinstance(self.motion, MotionReference):
            raise InputError(f"expected a MotionReference or None, got "
                             f"{type(self.motion).__name__}", argument="motion")
        if self.key_poses is not None and not isinstance(self.key_poses, SketchedMotion):
            raise InputError(f"expected SketchedMotion or None, got "
                             f"{type(self.key_poses).__name__}", argument="key_poses")

    def views(self) -> set[str]:
        """The views any layer is drawn or painted on."""
        return {*self.strokes, *self.details, *self.paint}


def _strokes_by_view(layer: Any, name: str) -> dict[str, tuple[Stroke, ...]]:
    if not isinstance(layer, Mapping):
        raise InputError(f"expected {name} as {{view: [Stroke, ...]}}", argument=name)
    out = {}
    for view, strokes in layer.items():
        strokes = tuple(strokes)
        if view not in VIEW_NAMES or not all(isinstance(s, Stroke) for s in strokes):
            raise InputError(f"expected {name} as Stroke objects keyed by a view in "
                             f"{VIEW_NAMES}, got {view!r}", argument=name)
        if strokes:
            out[view] = strokes
    return out


def _paint_layers(paint: Any) -> dict[str, np.ndarray]:
    if not isinstance(paint, Mapping):
        raise InputError("expected paint as {view: (H, W, 4) uint8}", argument="paint")
    out = {}
    for key, layer in paint.items():
        if key not in VIEW_NAMES or not isinstance(layer, np.ndarray) or \
                layer.dtype != np.uint8 or layer.ndim != 3 or layer.shape[2] != 4:
            raise InputError(f"expected paint as (H, W, 4) uint8 keyed by a view in "
                             f"{VIEW_NAMES}, got {key!r}: {getattr(layer, 'dtype', None)} "
                             f"{getattr(layer, 'shape', None)}", argument="paint")
        out[key] = frozen_array(layer, np.uint8)
    return out


@dataclass(frozen=True, eq=False)
class Project:
    """Everything a project holds.

    Parameters
    ----------
    name : str
        The project's name (the folder is ``NAME.sheetanim``).
    views : dict of str to SheetView
        Traced views keyed by their name (``'front'``, optionally ``'side'``).
    joints : dict of str to ViewJoints
        Joints per view, keyed by view name; a subset of ``views``.
    source_images : dict of str to str
        Image file each view was traced from, keyed by view name. A loaded project points at
        the copies inside its folder (``sources/...``); saving copies them there.
    registration : dict or None
        Result of registering the template to the sheet (JSON-serialisable); None until then.
    layers : ProjectLayers
        What the animator drew, painted, corrected and chose; every view they name is one of
        ``views``.
    registered_mesh : RiggedMesh, optional
        The template registered to the sheet, in its rest pose; set together with
        ``registration``.
    """

    name: str
    views: dict[str, SheetView]
    joints: dict[str, ViewJoints] = field(default_factory=dict)
    source_images: dict[str, str] = field(default_factory=dict)
    registration: dict[str, Any] | None = None
    layers: ProjectLayers = field(default_factory=ProjectLayers)
    registered_mesh: RiggedMesh | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or any(
                c in self.name for c in "/\\\0"):
            raise InputError(f"expected a non-empty name without slashes, got {self.name!r}",
                             argument="name")
        if not self.views or "front" not in self.views:
            raise InputError(f"expected at least a front view, got {sorted(self.views)}",
                             argument="views")
        for key, view in self.views.items():
            if key not in VIEW_NAMES or not isinstance(view, SheetView) or view.name != key:
                raise InputError(f"expected views keyed by their own name in {VIEW_NAMES}, "
                                 f"got {key!r}", argument="views")
        for key, joints in self.joints.items():
            if key not in self.views or not isinstance(joints, ViewJoints) or (
                    joints.view != key):
                raise InputError(f"expected joints for the views {sorted(self.views)}, keyed "
                                 f"by view, got {key!r}", argument="joints")
        for key, path in self.source_images.items():
            if key not in self.views or not isinstance(path, str):
                raise InputError(f"expected source image paths for the views "
                                 f"{sorted(self.views)}, got {key!r}: {path!r}",
                                 argument="source_images")
        if self.registration is not None and not isinstance(self.registration, dict):
            raise InputError("expected a dict or None", argument="registration")
        if self.registered_mesh is not None and not isinstance(self.registered_mesh, RiggedMesh):
            raise InputError("expected a RiggedMesh or None", argument="registered_mesh")
        if not isinstance(self.layers, ProjectLayers):
            raise InputError(f"expected ProjectLayers, got {type(self.layers).__name__}",
                             argument="layers")
        if not self.layers.views() <= set(self.views):
            raise InputError(f"expected layers drawn on the views {sorted(self.views)}, got "
                             f"{sorted(self.layers.views())}", argument="layers")
        # Frozen in spirit: the mappings are read-only views of copies.
        for attr in ("views", "joints", "source_images"):
            object.__setattr__(self, attr, MappingProxyType(dict(getattr(self, attr))))

    def with_joints(self, joints: dict[str, ViewJoints]) -> Project:
        """A copy with the joints of the given views replaced."""
        return replace(self, joints={**self.joints, **joints})

    def with_registration(self, registration: dict[str, Any] | None,
                          mesh: RiggedMesh | None = None) -> Project:
        """A copy with ``registration`` (and the registered mesh) replaced."""
        return replace(self, registration=registration, registered_mesh=mesh)

    def with_layers(self, **changes: Any) -> Project:
        """A copy with the given fields of :class:`ProjectLayers` replaced."""
        return replace(self, layers=replace(self.layers, **changes))
