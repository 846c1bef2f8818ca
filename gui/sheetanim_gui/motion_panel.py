"""The Motion panel: the loaded BVH and how its joints map onto the skeleton.

The Motion panel: the loaded BVH, how its joints map onto the sheet's skeleton, and a combo box per
canonical joint to fix the mapping.
"""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from sheetanim.errors import SheetanimError
from sheetanim.skeleton import CANONICAL_JOINTS, END_JOINTS
from sheetanim_gui.document import Document

NONE = "(none)"


class MotionPanel(QWidget):
    """Observes the document's motion; a changed combo box is one undoable mapping fix."""

    loadRequested = Signal()
    error = Signal(str, str)  # title, message

    def __init__(self, doc: Document, parent=None) -> None:
        super().__init__(parent)
        self.doc = doc
        self.file = QLabel("No motion loaded")
        self.file.setWordWrap(True)
        load = QPushButton("Load BVH…")
        load.clicked.connect(self.loadRequested)
        top = QHBoxLayout()
        top.addWidget(self.file, 1)
        top.addWidget(load)
        self.table = QTableWidget(len(CANONICAL_JOINTS), 2)
        self.table.setHorizontalHeaderLabels(["Sheet joint", "Motion joint"])
        self.table.verticalHeader().hide()
        self.table.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.
                                                           ResizeToContents)
        self.table.horizontalHeader().setStretchLastSection(True)
        self.table.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.table.setSelectionMode(QTableWidget.SelectionMode.NoSelection)
        self.combos: dict[str, QComboBox] = {}
        for row, name in enumerate(CANONICAL_JOINTS):
            self.table.setItem(row, 0, QTableWidgetItem(name.replace("_", " ")))
            combo = QComboBox()
            combo.activated.connect(lambda _, n=name: self._chosen(n))
            self.combos[name] = combo
            self.table.setCellWidget(row, 1, combo)
        self.unmapped = QLabel()
        self.unmapped.setWordWrap(True)
        self.unmapped.setObjectName("hint")
        layout = QVBoxLayout(self)
        layout.setContentsMargins(6, 6, 6, 6)
        layout.addLayout(top)
        layout.addWidget(self.table, 1)
        layout.addWidget(self.unmapped)
        doc.motionChanged.connect(self.refresh)
        doc.projectChanged.connect(self.refresh)
        self.refresh()

    def refresh(self) -> None:
        """Show the document's motion and joint mapping."""
        state = self.doc.motion_state
        self.table.setEnabled(state is not None and not self.doc.keyed)
        if self.doc.keyed:
            motion = self.doc.motion()
            self.file.setText(f"<b>Sketched key poses</b> ({len(self.doc.key_poses.poses)}) · "
                              f"{motion.frames} frames at {motion.fps:g} fps")
            self.unmapped.setText("The key poses make the motion; delete them (Key Poses) to "
                                  "animate with the loaded BVH again.")
            return
        if state is None:
            self.file.setText("No motion loaded")
            self.unmapped.setText("Load a BVH motion, or drop one on the window.")
            for combo in self.combos.values():
                combo.clear()
            return
        mapping = state.mapping
        motion = self.doc.motion()
        self.file.setText(f"<b>{state.path.rsplit('/', 1)[-1]}</b> · {motion.frames} frames "
                          f"at {motion.fps:g} fps")
        choices = [NONE, *state.bvh.names]
        for row, name in enumerate(CANONICAL_JOINTS):
            combo = self.combos[name]
            combo.blockSignals(True)
            combo.clear()
            combo.addItems(choices)
            combo.setCurrentText(mapping.mapping.get(name, NONE))
            combo.blockSignals(False)
            missing = name in mapping.missing and name not in END_JOINTS
            self.table.item(row, 0).setForeground(QColor(200, 60, 40) if missing
                                                  else self.palette().text().color())
            tip = "No motion joint plays this joint" if missing else ""
            if name in mapping.missing and name in END_JOINTS:
                # A chain end has no skin of its own: it needs no motion joint.
                tip = "A chain end: it follows its parent when no motion joint plays it"
            self.table.item(row, 0).setToolTip(tip)
        missing = ", ".join(n.replace("_", " ") for n in mapping.missing
                            if n not in END_JOINTS) or "none"
        unused = ", ".join(mapping.unmapped) or "none"
        self.unmapped.setText(f"<b>Unmapped sheet joints:</b> {missing}<br>"
                              f"<b>Unused motion joints:</b> {unused}")

    def _chosen(self, canonical: str) -> None:
        text = self.combos[canonical].currentText()
        try:
            self.doc.set_joint_mapping(canonical, None if text == NONE else text)
        except SheetanimError as exc:
            self.error.emit("Cannot use this joint mapping", str(exc))
            self.refresh()

    def select(self, canonical: str, source: str | None) -> None:
        """Choose ``source`` for ``canonical`` as the user would."""
        self.combos[canonical].setCurrentText(NONE if source is None else source)
        self._chosen(canonical)
