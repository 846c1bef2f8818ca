"""The open project as plain data: what the application edits, without Qt.

:class:`DocumentState` holds a project's views, joints, strokes, details, colour layers,
stroke style, registration, motion, current frame, what was drawn over generated frames
(:class:`~sheetanim.appearance.FrameDrawings`: redrawn strokes and details, bound to the
registered mesh) and the key poses sketched as stick figures
(:class:`~sheetanim.project.SketchedMotion`), which make the motion when there are any. It
opens a :class:`~sheetanim.project.Project`, gives it back (:meth:`DocumentState.snapshot`),
saves it, derives the corrected motion, checks each user
action before it is recorded and applies its changes. It emits nothing and records nothing:
:class:`sheetanim_gui.document.Document` wraps it with Qt signals and an undo stack.
Coordinates are source-image pixels.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from sheetanim.appearance import FrameDetail, FrameDrawings, FrameRedraw
from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData
from sheetanim.motion import Motion, SkeletonEdit, apply_skeleton_edits
from sheetanim.project import (
    STROKE_LAYERS,
    MotionReference,
    Project,
    ProjectLayers,
    SketchedMotion,
)
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import ViewJoints
from sheetanim.strokes import Stroke
from sheetanim_gui.colour_layer import Patch, apply_patch, blank_layer

#: Style names the preview can redraw curves with: the drawn strokes or a bundled style.
DRAWN_STYLE = "drawn"


@dataclass(frozen=True, eq=False)
class SheetImage:
    """One source image of the project, placed in the canvas.

    Parameters
    ----------
    key : str
        Name of its colour layer: the first view drawn on it (``'front'`` or ``'side'``).
    path : str
    pixels : (H, W, 4) uint8
    offset : float
        x of its left edge in the canvas (images sit side by side).
    views : tuple of str
    """

    key: str
    path: str
    pixels: np.ndarray
    offset: float
    views: tuple[str, ...]

    @property
    def width(self) -> int:
        """Width of the sheet image, pixels."""
        return int(self.pixels.shape[1])

    @property
    def height(self) -> int:
        """Height of the sheet image, pixels."""
        return int(self.pixels.shape[0])


@dataclass(frozen=True, eq=False)
class RegistrationState:
    """A registration: its project record, mesh, and the mesh outline per view.

    ``outlines`` maps view name to a list of (n, 2) float64 closed polylines in source-image
    pixels; None until computed (it needs a renderer).
    """

    record: dict[str, Any]
    mesh: RiggedMesh
    outlines: dict[str, list[np.ndarray]] | None = None

    def iou(self) -> dict[str, float]:
        """Silhouette IoU of the registered mesh per view."""
        return {k: float(v) for k, v in self.record.get("iou", {}).items()}


@dataclass(frozen=True, eq=False)
class MotionState:
    """A loaded BVH and the user's fixes to its joint mapping.

    Parameters
    ----------
    path : str
    bvh : BvhData
    overrides : dict of str to str or None
        Canonical joint -> source joint (None: absent), on top of the automatic mapping.
    """

    path: str
    bvh: BvhData
    overrides: dict[str, str | None] = field(default_factory=dict)

    @cached_property
    def mapping(self):
        """The BVH joints mapped onto the canonical skeleton, the overrides applied."""
        from sheetanim.motion import map_joint_names

        return map_joint_names(self.bvh.names, self.bvh.parents, self.overrides or None,
                               offsets=self.bvh.offsets)

    def retargeted(self, mesh: RiggedMesh) -> Motion:
        """The motion on ``mesh``'s skeleton (cached per mesh)."""
        cache = self.__dict__.setdefault("_motions", {})
        if id(mesh) not in cache:
            from sheetanim.motion import retarget

            cache.clear()
            cache[id(mesh)] = retarget(self.bvh, mesh.skeleton, self.mapping).motion
        return cache[id(mesh)]


class DocumentState:
    """The open project (see the module notes); nothing is open after construction."""

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        """Close the project: nothing open."""
        self.project: Project | None = None
        self.path: Path | None = None
        self.sheets: list[SheetImage] = []
        self.joints: dict[str, ViewJoints] = {}
        self.layers: dict[str, dict[str, list[Stroke]]] = {k: {} for k in STROKE_LAYERS}
        self.colours: dict[str, np.ndarray] = {}
        self.style = DRAWN_STYLE
        self.registration: RegistrationState | None = None
        self.motion_state: MotionState | None = None
        self.frame = 0
        self.edits: tuple[SkeletonEdit, ...] = ()
        self.frame_drawings = FrameDrawings()
        self.key_poses: SketchedMotion | None = None
        self._keyed: tuple[SketchedMotion, RiggedMesh, Motion] | None = None
        self._template: RiggedMesh | None = None
        self._edited: tuple[Motion, tuple[SkeletonEdit, ...], Motion] | None = None

    # ------------------------------------------------------------------ opening, saving

    def open(self, project: Project, path: str | Path | None = None,
             sheets: list[SheetImage] | None = None) -> None:
        """Open ``project`` (saved as the folder ``path``); ``sheets`` are read when omitted.

        Joints the project lacks are placed from the masks; a motion whose BVH file moved is
        left out (the project still opens).
        """
        from sheetanim.sheet import place_joints

        self.clear()
        self.project = project
        self.path = None if path is None else Path(path)
        self.sheets = read_sheets(project) if sheets is None else sheets
        self.joints = {name: place_joints(view, known=project.joints.get(name))
                       for name, view in project.views.items()}
        layers = project.layers
        for layer in STROKE_LAYERS:
            self.layers[layer] = {view: list(strokes)
                                  for view, strokes in getattr(layers, layer).items()}
        for sheet in self.sheets:
            paint = layers.paint.get(sheet.key)
            ok = paint is not None and paint.shape == (sheet.height, sheet.width, 4)
            self.colours[sheet.key] = paint.copy() if ok else blank_layer(sheet.width,
                                                                          sheet.height)
        self.style = layers.style or DRAWN_STYLE
        self.edits = layers.edits
        self.frame_drawings = layers.frame_drawings
        self.key_poses = layers.key_poses
        if project.registration is not None and project.registered_mesh is not None:
            self.registration = RegistrationState(dict(project.registration),
                                                  project.registered_mesh)
        if layers.motion is not None:
            self._open_motion(layers.motion)

    def _open_motion(self, motion: MotionReference) -> None:
        from sheetanim.io.bvh import read_bvh

        try:
            self.motion_state = MotionState(motion.path, read_bvh(motion.path),
                                            dict(motion.mapping))
            self.frame = self.clamped_frame(motion.frame)
        except InputError:
            self.motion_state = None  # the motion file moved: the project still opens

    def snapshot(self) -> Project:
        """The document as a :class:`Project` (what Save writes)."""
        if self.project is None:
            raise InputError("no project is open", argument="document")
        motion = None if self.motion_state is None else MotionReference(
            self.motion_state.path, self.motion_state.overrides, self.frame)
        layers = ProjectLayers(
            **{layer: self.layers[layer] for layer in STROKE_LAYERS},
            paint={key: layer for key, layer in self.colours.items() if layer[..., 3].any()},
            frame_drawings=self.frame_drawings, edits=self.edits, style=self.style,
            motion=motion, key_poses=self.key_poses)
        reg = self.registration
        project = Project(name=self.project.name, views=dict(self.project.views),
                          joints=dict(self.joints),
                          source_images=dict(self.project.source_images), layers=layers)
        return project.with_registration(None if reg is None else reg.record,
                                          None if reg is None else reg.mesh)

    def save(self, path: str | Path) -> Path:
        """Save as the project folder ``path`` (``NAME.sheetanim``) and make it the document's."""
        from sheetanim.io.project_file import PROJECT_SUFFIX, load_project, save_project

        path = Path(path)
        if path.suffix != PROJECT_SUFFIX:
            path = path.with_name(path.name + PROJECT_SUFFIX)
        save_project(replace(self.snapshot(), name=path.stem), path)
        # The saved project points at its own copies of the source images.
        saved = load_project(path)
        self.project = saved
        self.sheets = [SheetImage(s.key, saved.source_images[s.views[0]], s.pixels, s.offset,
                                  s.views) for s in self.sheets]
        self.path = path
        return path

    @property
    def is_open(self) -> bool:
        """Whether a project is open."""
        return self.project is not None

    # ------------------------------------------------------------------ derived values

    def sheet_of(self, view: str) -> SheetImage:
        """The sheet image ``view`` was traced from."""
        return next(s for s in self.sheets if view in s.views)

    def sheet_by_key(self, key: str) -> SheetImage:
        """The sheet image stored under ``key``."""
        return next(s for s in self.sheets if s.key == key)

    def mesh(self) -> RiggedMesh:
        """The registered mesh, or the template until the sheet is registered."""
        if self.registration is not None:
            return self.registration.mesh
        if self._template is None:
            from sheetanim.template import load_template

            self._template = load_template()
        return self._template

    @property
    def keyed(self) -> bool:
        """Whether sketched key poses make the motion (instead of a loaded BVH)."""
        return self.key_poses is not None and bool(self.key_poses.poses)

    @property
    def has_motion(self) -> bool:
        """Whether there is a motion: key poses or a loaded BVH."""
        return self.keyed or self.motion_state is not None

    def base_motion(self) -> Motion | None:
        """The motion on :meth:`mesh`'s skeleton, without corrections.

        The key poses' motion when there are key poses, else the loaded BVH retargeted.
        """
        if self.keyed:
            from sheetanim_gui.key_pose_track import keys_motion

            mesh, cached = self.mesh(), self._keyed
            if cached is None or cached[0] is not self.key_poses or cached[1] is not mesh:
                cached = self._keyed = (self.key_poses, mesh,
                                        keys_motion(self.key_poses, mesh.skeleton))
            return cached[2]
        return None if self.motion_state is None else self.motion_state.retargeted(self.mesh())

    def motion(self) -> Motion | None:
        """The base motion with the pose corrections applied.

        :meth:`base_motion` with the pose corrections applied (what preview and export draw);
        cached until the motion or the corrections change.
        """
        base = self.base_motion()
        if base is None or not self.edits:
            return base
        cached = self._edited
        if cached is None or cached[0] is not base or cached[1] is not self.edits:
            usable = tuple(e for e in self.edits if e.frame < base.frames)
            cached = self._edited = (base, self.edits, apply_skeleton_edits(base, usable))
        return cached[2]

    def frame_count(self) -> int:
        """Frames of the corrected motion, 0 without one."""
        motion = self.motion()
        return 0 if motion is None else motion.frames

    def clamped_frame(self, frame: int) -> int:
        """``frame`` within the motion's frames (0 without a motion)."""
        return int(np.clip(frame, 0, max(self.frame_count() - 1, 0)))

    def view_strokes(self, layer: str, view: str) -> list[Stroke]:
        """The strokes of ``layer`` drawn on ``view``."""
        return list(self.layers[layer].get(view, ()))

    # ------------------------------------------------------------------ checking actions

    def joint_position(self, view: str, name: str) -> np.ndarray:
        """(2,) float64: where joint ``name`` of ``view`` is; InputError when it has none."""
        joints = self.joints.get(view)
        old = None if joints is None else joints.get(name)
        if old is None or name not in joints.names:
            raise InputError(f"the {view} view has no joint {name!r}", argument="name")
        return old

    def check_stroke_target(self, layer: str, view: str) -> None:
        """InputError unless strokes can be drawn on ``layer`` over ``view``."""
        if layer not in STROKE_LAYERS or view not in self.joints:
            raise InputError(f"expected a layer in {STROKE_LAYERS} and a view of the project",
                             argument="layer")

    def motion_with(self, path: str | Path, bvh: BvhData) -> MotionState:
        """The motion ``bvh`` (read from ``path``); InputError when it cannot be retargeted."""
        state = MotionState(str(path), bvh)
        state.retargeted(self.mesh())
        return state

    def motion_with_mapping(self, canonical: str, source: str | None) -> MotionState:
        """The motion with ``canonical`` played by ``source`` (None: by no joint)."""
        if self.motion_state is None:
            raise InputError("no motion is loaded", argument="document")
        old = self.motion_state
        state = MotionState(old.path, old.bvh, {**old.overrides, canonical: source})
        state.retargeted(self.mesh())
        return state

    def edits_with(self, edit: SkeletonEdit) -> tuple[SkeletonEdit, ...]:
        """The corrections with ``edit`` added; InputError without a motion and frame for it."""
        if not isinstance(edit, SkeletonEdit):
            raise InputError(f"expected a SkeletonEdit, got {type(edit).__name__}",
                             argument="edit")
        if not self.has_motion or edit.frame >= self.frame_count():
            raise InputError("a pose correction needs a loaded motion and a frame within it",
                             argument="edit")
        return self.edits + (edit,)

    def frame_drawings_with(self, item: FrameRedraw | FrameDetail) -> tuple[FrameDrawings, str]:
        """The frame drawings with ``item`` added, and the action's name."""
        d = self.frame_drawings
        if isinstance(item, FrameRedraw):
            new, text = FrameDrawings(d.redraws + (item,), d.details), "Redraw strokes"
        elif isinstance(item, FrameDetail):
            new, text = FrameDrawings(d.redraws, d.details + (item,)), "Draw detail"
        else:
            raise InputError(f"expected a FrameRedraw or FrameDetail, got "
                             f"{type(item).__name__}", argument="item")
        if self.registration is None or item.frame >= self.frame_count():
            raise InputError("drawing on a frame needs a registered character and a frame of "
                             "the motion", argument="item")
        return new, f"{text} at frame {item.frame + 1}"

    def frame_drawings_without_redraws(self, frame: int) -> FrameDrawings | None:
        """The frame drawings without frame ``frame``'s redraws; None when it has none."""
        d = self.frame_drawings
        kept = tuple(r for r in d.redraws if r.frame != frame)
        return None if len(kept) == len(d.redraws) else FrameDrawings(kept, d.details)

    # ------------------------------------------------------------------ applying changes

    def set_joint(self, view: str, name: str, position: np.ndarray) -> None:
        """Put joint ``name`` of ``view`` at ``position`` (x, y)."""
        joints = self.joints[view]
        positions = joints.positions.copy()
        positions[joints.names.index(name)] = position
        confidence = None if joints.confidence is None else joints.confidence.copy()
        if confidence is not None:
            # A joint the user put is as sure as it gets.
            confidence[joints.names.index(name)] = 1.0
        self.joints[view] = ViewJoints(view, joints.names, positions, confidence=confidence)

    def insert_stroke(self, layer: str, view: str, index: int | None, stroke: Stroke) -> None:
        """Insert ``stroke`` into ``layer`` of ``view`` at ``index`` (None: at the end)."""
        strokes = self.layers[layer].setdefault(view, [])
        strokes.insert(len(strokes) if index is None else index, stroke)

    def remove_stroke(self, layer: str, view: str, stroke: Stroke) -> None:
        """Remove ``stroke`` (this very object) from ``layer`` of ``view``."""
        strokes = self.layers[layer][view]
        del strokes[next(i for i, s in enumerate(strokes) if s is stroke)]

    def apply_patch(self, key: str, patch: Patch, undo: bool) -> None:
        """Apply (or with ``undo`` take back) ``patch`` on the colour layer of sheet ``key``."""
        apply_patch(self.colours[key], patch, undo)

    def set_outlines(self, outlines: dict[str, list[np.ndarray]]) -> bool:
        """Attach the mesh outlines of the current registration; False without one."""
        if self.registration is None:
            return False
        self.registration = RegistrationState(self.registration.record,
                                              self.registration.mesh, outlines)
        return True

    def set_key_poses(self, keys: SketchedMotion | None) -> None:
        """Use the key poses ``keys``, the current frame kept within their motion."""
        self.key_poses = keys
        self.frame = self.clamped_frame(self.frame)

    def set_motion(self, state: MotionState | None) -> None:
        """Use the motion ``state``, the current frame kept within it."""
        self.motion_state = state
        self.frame = self.clamped_frame(self.frame)


def read_sheets(project: Project) -> list[SheetImage]:
    """The project's source images, side by side in view order."""
    from sheetanim.sheet import read_source_images

    sheets: list[SheetImage] = []
    offset = 0.0
    for image in read_source_images(project.views, project.source_images):
        sheets.append(SheetImage(image.views[0], image.path, image.pixels, offset, image.views))
        offset += image.pixels.shape[1] + 40.0
    return sheets


def new_project(front: str | Path, side: str | Path | None = None,
                joints: str | Path | None = None,
                boxes: Mapping[str, tuple[int, int, int, int]] | None = None) -> Project:
    """A project traced from a model sheet (as ``sheetanim init`` does, without saving)."""
    from sheetanim.sheet import trace_sheet_images

    sheet = trace_sheet_images(front, side, joints=joints, boxes=boxes)
    return Project(name=Path(front).stem, views=dict(sheet.views), joints=dict(sheet.joints),
                   source_images=dict(sheet.source_images))
