"""The open project as a document model, without widgets.

:class:`Document` holds a project's views, joints, strokes, details, colour layers, stroke
style, registration, motion, current frame and what was drawn over generated frames
(:class:`~sheetanim.animation.FrameDrawings`: redrawn strokes and details, bound to the
registered mesh), emits a signal on every change and records
every user action on its :class:`QUndoStack`. Views observe the signals and change the
document only through its public action methods (each one undoable command).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from sheetanim.appearance import FrameDetail, FrameDrawings, FrameRedraw
from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData
from sheetanim.motion import Motion, SkeletonEdit, apply_skeleton_edits
from sheetanim.project import STROKE_LAYERS, MotionReference, Project, ProjectLayers
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import ViewJoints
from sheetanim.strokes import Stroke
from sheetanim_gui import commands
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


class Document(QObject):
    """The open project (see the module notes). Coordinates are source-image pixels."""

    projectChanged = Signal()           # a project was opened or created: everything changed
    jointsChanged = Signal(str)         # view
    strokesChanged = Signal(str, str)   # layer, view
    coloursChanged = Signal(str, object)  # sheet key, box (x0, y0, x1, y1)
    styleChanged = Signal(str)
    registrationChanged = Signal()
    motionChanged = Signal()
    frameChanged = Signal(int)
    editsChanged = Signal()             # a pose correction was added or undone
    frameDrawingsChanged = Signal()     # strokes or details drawn over a generated frame
    pathChanged = Signal(object)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.undo_stack = QUndoStack(self)
        self._clear()

    def _clear(self) -> None:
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
        self._template: RiggedMesh | None = None
        self._edited: tuple[Motion, tuple[SkeletonEdit, ...], Motion] | None = None

    # ------------------------------------------------------------------ opening, saving

    def set_project(self, project: Project, path: str | Path | None = None,
                    sheets: list[SheetImage] | None = None) -> None:
        """Open ``project`` (clears the undo history). ``sheets`` are read when omitted."""
        from sheetanim.sheet import place_joints

        self._clear()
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
        if project.registration is not None and project.registered_mesh is not None:
            self.registration = RegistrationState(dict(project.registration),
                                                  project.registered_mesh)
        motion = layers.motion
        if motion is not None:
            from sheetanim.io.bvh import read_bvh

            try:
                self.motion_state = MotionState(motion.path, read_bvh(motion.path),
                                                dict(motion.mapping))
                self.frame = int(np.clip(motion.frame, 0, self.frame_count() - 1))
            except InputError:
                self.motion_state = None  # the motion file moved: the project still opens
        self.undo_stack.clear()
        self.undo_stack.setClean()
        self.projectChanged.emit()
        self.pathChanged.emit(self.path)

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
            motion=motion)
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
        project = self.snapshot()
        from dataclasses import replace

        project = replace(project, name=path.stem)
        save_project(project, path)
        # The saved project points at its own copies of the source images.
        saved = load_project(path)
        self.project = saved
        self.sheets = [SheetImage(s.key, saved.source_images[s.views[0]], s.pixels, s.offset,
                                  s.views) for s in self.sheets]
        self.path = path
        self.undo_stack.setClean()
        self.pathChanged.emit(self.path)
        return path

    @property
    def is_open(self) -> bool:
        """Whether a project is open."""
        return self.project is not None

    @property
    def modified(self) -> bool:
        """Whether the project changed since it was saved."""
        return not self.undo_stack.isClean()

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

    def base_motion(self) -> Motion | None:
        """The loaded motion retargeted onto :meth:`mesh`'s skeleton, without corrections."""
        return None if self.motion_state is None else self.motion_state.retargeted(self.mesh())

    def motion(self) -> Motion | None:
        """The base motion with the pose corrections applied.

        :meth:`base_motion` with the pose corrections applied (what preview and export draw); cached
        until the motion or the corrections change.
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

    def view_strokes(self, layer: str, view: str) -> list[Stroke]:
        """The strokes of ``layer`` drawn on ``view``."""
        return list(self.layers[layer].get(view, ()))

    # ------------------------------------------------------------------ user actions

    def move_joint(self, view: str, name: str, position) -> None:
        """Move a joint of ``view`` to ``position`` (x, y)."""
        old = self.joints[view].get(name)
        if old is None or name not in self.joints[view].names:
            raise InputError(f"the {view} view has no joint {name!r}", argument="name")
        self.undo_stack.push(commands.MoveJoint(self, view, name, old, position))

    def add_stroke(self, layer: str, view: str, stroke: Stroke) -> None:
        """A stroke drawn over ``view``: a style stroke (``'strokes'``) or a detail."""
        if layer not in STROKE_LAYERS or view not in self.joints:
            raise InputError(f"expected a layer in {STROKE_LAYERS} and a view of the project",
                             argument="layer")
        self.undo_stack.push(commands.AddStroke(self, layer, view, stroke))

    def erase(self, removed: list[tuple[str, str, int, Stroke]],
              patches: list[tuple[str, Patch]]) -> None:
        """Remove strokes (layer, view, index, stroke) and apply colour patches, as one action."""
        if removed or patches:
            self.undo_stack.push(commands.Erase(self, removed, patches))

    def paint(self, key: str, patch: Patch | None, text: str = "Paint") -> None:
        """Apply a brush or fill patch to the colour layer of sheet ``key``."""
        if patch is not None:
            self.undo_stack.push(commands.Paint(self, key, patch, text))

    def set_style(self, name: str) -> None:
        """Choose the stroke style the preview and export redraw curves with."""
        if name != self.style:
            self.undo_stack.push(commands.SetValue(f"Style {name}", self._apply_style,
                                                   self.style, name))

    def set_registration(self, state: RegistrationState) -> None:
        """Store a registration, undoably."""
        self.undo_stack.push(commands.set_registration(self, self.registration, state))

    def set_outlines(self, outlines: dict[str, list[np.ndarray]]) -> None:
        """Attach the mesh outlines computed for the current registration (not an action)."""
        if self.registration is not None:
            self.registration = RegistrationState(self.registration.record,
                                                  self.registration.mesh, outlines)
            self.registrationChanged.emit()

    def load_motion(self, path: str | Path, bvh: BvhData) -> None:
        """Use a BVH motion; raises InputError when it cannot be retargeted."""
        state = MotionState(str(path), bvh)
        state.retargeted(self.mesh())  # fail before the action is recorded
        self.undo_stack.push(commands.set_motion(self, f"Load {Path(path).name}",
                                                 self.motion_state, state))

    def set_joint_mapping(self, canonical: str, source: str | None) -> None:
        """Fix which source joint plays ``canonical`` (None: none does)."""
        if self.motion_state is None:
            raise InputError("no motion is loaded", argument="document")
        old = self.motion_state
        state = MotionState(old.path, old.bvh, {**old.overrides, canonical: source})
        state.retargeted(self.mesh())
        self.undo_stack.push(commands.set_motion(self, f"Map {canonical}", old, state))

    def add_edit(self, edit: SkeletonEdit) -> None:
        """Correct the pose: ``edit`` holds from its frame to the end (one undoable action)."""
        if not isinstance(edit, SkeletonEdit):
            raise InputError(f"expected a SkeletonEdit, got {type(edit).__name__}",
                             argument="edit")
        if self.motion_state is None or edit.frame >= self.frame_count():
            raise InputError("a pose correction needs a loaded motion and a frame within it",
                             argument="edit")
        self.undo_stack.push(commands.SetValue(
            f"Correct {edit.joint.replace('_', ' ')} at frame {edit.frame + 1}",
            self._apply_edits, self.edits, self.edits + (edit,)))

    def add_frame_drawing(self, item: FrameRedraw | FrameDetail) -> None:
        """Strokes or a detail drawn over a generated frame: one undoable action.

        Strokes redrawn (a :class:`FrameRedraw`) or a detail drawn (a :class:`FrameDetail`) over a
        generated frame: one undoable action.
        """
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
        self.undo_stack.push(commands.SetValue(f"{text} at frame {item.frame + 1}",
                                               self._apply_frame_drawings, d, new))

    def clear_frame_redraws(self, frame: int) -> None:
        """Give frame ``frame`` its synthesized strokes back (undoable)."""
        d = self.frame_drawings
        kept = tuple(r for r in d.redraws if r.frame != frame)
        if len(kept) != len(d.redraws):
            self.undo_stack.push(commands.SetValue(
                f"Clear redrawn strokes at frame {frame + 1}", self._apply_frame_drawings, d,
                FrameDrawings(kept, d.details)))

    def set_frame(self, frame: int) -> None:
        """Go to ``frame`` (clamped); navigation, not an undoable action."""
        frame = int(np.clip(frame, 0, max(self.frame_count() - 1, 0)))
        if frame != self.frame:
            self.frame = frame
            self.frameChanged.emit(frame)

    # ------------------------------------------------------------------ applying changes

    def _apply_joint(self, view: str, name: str, position: np.ndarray) -> None:
        joints = self.joints[view]
        positions = joints.positions.copy()
        positions[joints.names.index(name)] = position
        self.joints[view] = ViewJoints(view, joints.names, positions)
        self.jointsChanged.emit(view)

    def _apply_insert_stroke(self, layer: str, view: str, index: int | None,
                             stroke: Stroke) -> None:
        strokes = self.layers[layer].setdefault(view, [])
        strokes.insert(len(strokes) if index is None else index, stroke)
        self.strokesChanged.emit(layer, view)

    def _apply_remove_stroke(self, layer: str, view: str, stroke: Stroke) -> None:
        strokes = self.layers[layer][view]
        del strokes[next(i for i, s in enumerate(strokes) if s is stroke)]
        self.strokesChanged.emit(layer, view)

    def _apply_patch(self, key: str, patch: Patch, undo: bool) -> None:
        apply_patch(self.colours[key], patch, undo)
        self.coloursChanged.emit(key, patch.box)

    def _apply_style(self, name: str) -> None:
        self.style = name
        self.styleChanged.emit(name)

    def _apply_edits(self, edits: tuple[SkeletonEdit, ...]) -> None:
        self.edits = edits
        self.editsChanged.emit()

    def _apply_frame_drawings(self, drawings: FrameDrawings) -> None:
        self.frame_drawings = drawings
        self.frameDrawingsChanged.emit()

    def _apply_registration(self, state: RegistrationState | None) -> None:
        self.registration = state
        self.registrationChanged.emit()
        if self.motion_state is not None:
            self.motionChanged.emit()  # retargeted onto the new skeleton

    def _apply_motion(self, state: MotionState | None) -> None:
        self.motion_state = state
        self.frame = int(np.clip(self.frame, 0, max(self.frame_count() - 1, 0)))
        self.motionChanged.emit()
        self.frameChanged.emit(self.frame)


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
