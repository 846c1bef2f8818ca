"""The open project as a document model, without widgets.

:class:`Document` wraps a :class:`~sheetanim_gui.document_state.DocumentState` (the project's
data, without Qt), emits a signal on every change and records every user action on its
:class:`QUndoStack`. Views observe the signals, read the state through the document and
change it only through the document's public action methods (each one undoable command).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from sheetanim.appearance import FrameDetail, FrameDrawings, FrameRedraw
from sheetanim.io.bvh import BvhData
from sheetanim.motion import SkeletonEdit
from sheetanim.project import Project, SketchedMotion
from sheetanim.strokes import Stroke
from sheetanim_gui import commands
from sheetanim_gui.colour_layer import Patch
from sheetanim_gui.document_state import (
    DocumentState,
    MotionState,
    RegistrationState,
    SheetImage,
)


def _state_value(name: str) -> property:
    """A read-only property showing the state's attribute ``name``."""
    return property(lambda self: getattr(self.state, name),
                    doc=f"The state's ``{name}`` (see :class:`DocumentState`).")


def _state_method(name: str):
    """A method calling the state's method ``name`` (same arguments, result and docstring)."""
    def call(self, *args, **kwargs):
        return getattr(self.state, name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = name
    call.__doc__ = getattr(DocumentState, name).__doc__
    return call


class Document(QObject):
    """The open project (see the module notes): a :class:`DocumentState` with signals and undo."""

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
    keyPosesChanged = Signal()          # a sketched key pose, the path or the timing changed
    pathChanged = Signal(object)

    project = _state_value("project")
    path = _state_value("path")
    sheets = _state_value("sheets")
    joints = _state_value("joints")
    layers = _state_value("layers")
    colours = _state_value("colours")
    style = _state_value("style")
    registration = _state_value("registration")
    motion_state = _state_value("motion_state")
    frame = _state_value("frame")
    edits = _state_value("edits")
    frame_drawings = _state_value("frame_drawings")
    key_poses = _state_value("key_poses")
    has_motion = _state_value("has_motion")
    keyed = _state_value("keyed")

    def __init__(self, parent: QObject | None = None,
                 state: DocumentState | None = None) -> None:
        super().__init__(parent)
        self.undo_stack = QUndoStack(self)
        self.state = DocumentState() if state is None else state

    # ------------------------------------------------------------------ opening, saving

    def set_project(self, project: Project, path: str | Path | None = None,
                    sheets: list[SheetImage] | None = None) -> None:
        """Open ``project`` (clears the undo history). ``sheets`` are read when omitted."""
        self.state.open(project, path, sheets)
        self.undo_stack.clear()
        self.undo_stack.setClean()
        self.projectChanged.emit()
        self.pathChanged.emit(self.path)

    def save(self, path: str | Path) -> Path:
        """Save as the project folder ``path`` (``NAME.sheetanim``) and make it the document's."""
        path = self.state.save(path)
        self.undo_stack.setClean()
        self.pathChanged.emit(self.path)
        return path

    is_open = _state_value("is_open")

    @property
    def modified(self) -> bool:
        """Whether the project changed since it was saved."""
        return not self.undo_stack.isClean()

    # ------------------------------------------------------------------ derived values

    snapshot = _state_method("snapshot")
    sheet_of = _state_method("sheet_of")
    sheet_by_key = _state_method("sheet_by_key")
    mesh = _state_method("mesh")
    base_motion = _state_method("base_motion")
    motion = _state_method("motion")
    frame_count = _state_method("frame_count")
    view_strokes = _state_method("view_strokes")

    # ------------------------------------------------------------------ user actions

    def move_joint(self, view: str, name: str, position) -> None:
        """Move a joint of ``view`` to ``position`` (x, y)."""
        old = self.state.joint_position(view, name)
        self.undo_stack.push(commands.MoveJoint(self, view, name, old, position))

    def add_stroke(self, layer: str, view: str, stroke: Stroke) -> None:
        """A stroke drawn over ``view``: a style stroke (``'strokes'``) or a detail."""
        self.state.check_stroke_target(layer, view)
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
        if self.state.set_outlines(outlines):
            self.registrationChanged.emit()

    def load_motion(self, path: str | Path, bvh: BvhData) -> None:
        """Use a BVH motion; raises InputError when it cannot be retargeted."""
        state = self.state.motion_with(path, bvh)  # fails before the action is recorded
        self.undo_stack.push(commands.set_motion(self, f"Load {Path(path).name}",
                                                 self.motion_state, state))

    def set_joint_mapping(self, canonical: str, source: str | None) -> None:
        """Fix which source joint plays ``canonical`` (None: none does)."""
        state = self.state.motion_with_mapping(canonical, source)
        self.undo_stack.push(commands.set_motion(self, f"Map {canonical}", self.motion_state,
                                                 state))

    def add_edit(self, edit: SkeletonEdit) -> None:
        """Correct the pose: ``edit`` holds from its frame to the end (one undoable action)."""
        edits = self.state.edits_with(edit)
        self.undo_stack.push(commands.SetValue(
            f"Correct {edit.joint.replace('_', ' ')} at frame {edit.frame + 1}",
            self._apply_edits, self.edits, edits))

    def add_frame_drawing(self, item: FrameRedraw | FrameDetail) -> None:
        """Record strokes redrawn or a detail drawn over a generated frame (undoable).

        ``item`` is a :class:`FrameRedraw` (strokes redrawn) or a :class:`FrameDetail`.
        """
        new, text = self.state.frame_drawings_with(item)
        self.undo_stack.push(commands.SetValue(text, self._apply_frame_drawings,
                                               self.frame_drawings, new))

    def clear_frame_redraws(self, frame: int) -> None:
        """Give frame ``frame`` its synthesized strokes back (undoable)."""
        kept = self.state.frame_drawings_without_redraws(frame)
        if kept is not None:
            self.undo_stack.push(commands.SetValue(
                f"Clear redrawn strokes at frame {frame + 1}", self._apply_frame_drawings,
                self.frame_drawings, kept))

    def set_key_poses(self, keys: SketchedMotion | None, text: str) -> None:
        """Replace the sketched key poses by ``keys`` (one undoable action named ``text``)."""
        if keys is not self.key_poses:
            self.undo_stack.push(commands.SetValue(text, self._apply_key_poses,
                                                   self.key_poses, keys))

    def set_frame(self, frame: int) -> None:
        """Go to ``frame`` (clamped); navigation, not an undoable action."""
        frame = self.state.clamped_frame(frame)
        if frame != self.frame:
            self.state.frame = frame
            self.frameChanged.emit(frame)

    # ------------------------------------------------------------------ applying changes

    def _apply_joint(self, view: str, name: str, position: np.ndarray) -> None:
        self.state.set_joint(view, name, position)
        self.jointsChanged.emit(view)

    def _apply_insert_stroke(self, layer: str, view: str, index: int | None,
                             stroke: Stroke) -> None:
        self.state.insert_stroke(layer, view, index, stroke)
        self.strokesChanged.emit(layer, view)

    def _apply_remove_stroke(self, layer: str, view: str, stroke: Stroke) -> None:
        self.state.remove_stroke(layer, view, stroke)
        self.strokesChanged.emit(layer, view)

    def _apply_patch(self, key: str, patch: Patch, undo: bool) -> None:
        self.state.apply_patch(key, patch, undo)
        self.coloursChanged.emit(key, patch.box)

    def _apply_style(self, name: str) -> None:
        self.state.style = name
        self.styleChanged.emit(name)

    def _apply_edits(self, edits: tuple[SkeletonEdit, ...]) -> None:
        self.state.edits = edits
        self.editsChanged.emit()

    def _apply_frame_drawings(self, drawings: FrameDrawings) -> None:
        self.state.frame_drawings = drawings
        self.frameDrawingsChanged.emit()

    def _apply_registration(self, state: RegistrationState | None) -> None:
        self.state.registration = state
        self.registrationChanged.emit()
        if self.has_motion:
            self.motionChanged.emit()  # retargeted onto the new skeleton

    def _apply_key_poses(self, keys: SketchedMotion | None) -> None:
        self.state.set_key_poses(keys)
        self.keyPosesChanged.emit()
        self.motionChanged.emit()
        self.frameChanged.emit(self.frame)

    def _apply_motion(self, state: MotionState | None) -> None:
        self.state.set_motion(state)
        self.motionChanged.emit()
        self.frameChanged.emit(self.frame)
