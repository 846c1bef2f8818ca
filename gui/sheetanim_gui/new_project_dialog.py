"""The New Project dialog: the model sheet image(s) and an optional joints file."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

IMAGES = "Model sheet images (*.png *.jpg *.jpeg)"


class NewProjectDialog(QDialog):
    """Asks for the model sheet image(s) and an optional joints file."""

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("New Project from Model Sheet")
        self.front = QLineEdit()
        self.side = QLineEdit()
        self.joints = QLineEdit()
        self.front.setPlaceholderText("Front view, or a sheet with front and side views")
        self.side.setPlaceholderText("Optional: the side view as a separate image")
        self.joints.setPlaceholderText("Optional: joints file (JSON or char_cfg.yaml)")
        form = QFormLayout()
        for label, edit, filt in (("Sheet image", self.front, IMAGES),
                                  ("Side image", self.side, IMAGES),
                                  ("Joints", self.joints,
                                   "Joints (*.json *.yaml *.yml)")):
            form.addRow(label, self._browsable(edit, filt))
        hint = QLabel("Joints the file leaves out are placed automatically; you can drag "
                      "them afterwards.")
        hint.setWordWrap(True)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self._accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(hint)
        layout.addWidget(buttons)
        self.resize(560, self.sizeHint().height())

    def _browsable(self, edit: QLineEdit, filt: str) -> QWidget:
        button = QPushButton("Browse…")
        button.clicked.connect(lambda: self._browse(edit, filt))
        row = QWidget()
        layout = QHBoxLayout(row)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(edit, 1)
        layout.addWidget(button)
        return row

    def _browse(self, edit: QLineEdit, filt: str) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Choose a file", edit.text(), filt)
        if path:
            edit.setText(path)

    def _accept(self) -> None:
        if self.front.text().strip():
            self.accept()

    def paths(self) -> tuple[Path, Path | None, Path | None]:
        """The front image, the side image and the joints file chosen (None: not given)."""
        def opt(edit: QLineEdit) -> Path | None:
            return Path(edit.text().strip()) if edit.text().strip() else None

        return Path(self.front.text().strip()), opt(self.side), opt(self.joints)
