"""Undoable user actions on a :class:`~sheetanim_gui.document.Document` (QUndoCommand).

Each command holds the values before and after, and applies them through the document's
``_apply_*`` methods, which change the state and emit its signals.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from PySide6.QtGui import QUndoCommand

from sheetanim_gui.colour_layer import Patch

if TYPE_CHECKING:
    from sheetanim.strokes import Stroke
    from sheetanim_gui.document import Document
    from sheetanim_gui.document_state import MotionState, RegistrationState


class MoveJoint(QUndoCommand):
    """A joint dragged on a view, from ``old`` to ``new`` (source-image pixels)."""

    def __init__(self, doc: Document, view: str, name: str, old: np.ndarray, new: np.ndarray):
        super().__init__(f"Move {name.replace('_', ' ')}")
        self.doc, self.view, self.name = doc, view, name
        self.old, self.new = np.array(old, float), np.array(new, float)

    def redo(self) -> None:
        """Move the joint to ``new``."""
        self.doc._apply_joint(self.view, self.name, self.new)

    def undo(self) -> None:
        """Move the joint back to ``old``."""
        self.doc._apply_joint(self.view, self.name, self.old)


class AddStroke(QUndoCommand):
    """A stroke drawn on a view's ``layer`` (``'strokes'`` or ``'details'``)."""

    def __init__(self, doc: Document, layer: str, view: str, stroke: Stroke):
        super().__init__("Draw detail" if layer == "details" else "Draw stroke")
        self.doc, self.layer, self.view, self.stroke = doc, layer, view, stroke

    def redo(self) -> None:
        """Add the stroke."""
        self.doc._apply_insert_stroke(self.layer, self.view, None, self.stroke)

    def undo(self) -> None:
        """Remove the stroke."""
        self.doc._apply_remove_stroke(self.layer, self.view, self.stroke)


class Erase(QUndoCommand):
    """An eraser drag: strokes it touched removed, colour under it cleared."""

    def __init__(self, doc: Document, removed: list[tuple[str, str, int, Stroke]],
                 patches: list[tuple[str, Patch]]):
        super().__init__("Erase")
        self.doc, self.removed, self.patches = doc, removed, patches

    def redo(self) -> None:
        """Remove the strokes and clear the colour."""
        for layer, view, _, stroke in self.removed:
            self.doc._apply_remove_stroke(layer, view, stroke)
        for key, patch in self.patches:
            self.doc._apply_patch(key, patch, undo=False)

    def undo(self) -> None:
        """Put the colour and the strokes back."""
        for key, patch in reversed(self.patches):
            self.doc._apply_patch(key, patch, undo=True)
        for layer, view, index, stroke in sorted(self.removed, key=lambda r: r[2]):
            self.doc._apply_insert_stroke(layer, view, index, stroke)


class Paint(QUndoCommand):
    """A brush stroke or a fill on the colour layer of sheet ``key``."""

    def __init__(self, doc: Document, key: str, patch: Patch, text: str = "Paint"):
        super().__init__(text)
        self.doc, self.key, self.patch = doc, key, patch

    def redo(self) -> None:
        """Apply the paint."""
        self.doc._apply_patch(self.key, self.patch, undo=False)

    def undo(self) -> None:
        """Restore the colour under the paint."""
        self.doc._apply_patch(self.key, self.patch, undo=True)


class SetValue(QUndoCommand):
    """Replace one whole piece of state (registration, motion, style) by ``new``."""

    def __init__(self, text: str, apply, old: Any, new: Any):
        super().__init__(text)
        self.apply, self.old, self.new = apply, old, new

    def redo(self) -> None:
        """Set the new value."""
        self.apply(self.new)

    def undo(self) -> None:
        """Set the old value back."""
        self.apply(self.old)


def set_registration(doc: Document, old: RegistrationState | None,
                     new: RegistrationState | None) -> SetValue:
    """The undoable change of the registration from ``old`` to ``new``."""
    return SetValue("Register", doc._apply_registration, old, new)


def set_motion(doc: Document, text: str, old: MotionState | None,
               new: MotionState | None) -> SetValue:
    """The undoable change of the motion from ``old`` to ``new``, named ``text``."""
    return SetValue(text, doc._apply_motion, old, new)
