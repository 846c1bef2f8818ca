"""The export dialog: frame range, size, formats and folder.

Runs in the background with a progress bar and a cancel button.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QDialog,
    QFileDialog,
    QFormLayout,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from sheetanim_gui.export import (
    FORMAT_LABELS,
    FORMATS,
    ExportSettings,
    ExportSource,
    available_formats,
    export_frames,
)
from sheetanim_gui.jobs import Job


class ExportDialog(QDialog):
    """Export the animation; ``exported(list of Path)`` when done.

    ``source()`` gives the document's state (:class:`ExportSource`) when an export starts,
    so corrections and paint made while the dialog is open are exported too.
    """

    exported = Signal(object)
    error = Signal(str, str)

    def __init__(self, source: Callable[[], ExportSource], frames: int, fps: float,
                 folder: Path, azimuth: float, styled: bool, parent=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Export Animation")
        self.source, self.fps, self.azimuth = source, fps, azimuth
        self.job: Job | None = None
        self.first = QSpinBox()
        self.first.setRange(1, frames)
        self.last = QSpinBox()
        self.last.setRange(1, frames)
        self.last.setValue(frames)
        span = QHBoxLayout()
        span.addWidget(self.first)
        span.addWidget(QLabel("to"))
        span.addWidget(self.last)
        span.addWidget(QLabel(f"of {frames}"))
        span.addStretch(1)
        self.size = QSpinBox()
        self.size.setRange(16, 4096)
        self.size.setSingleStep(64)
        self.size.setValue(512)
        self.size.setSuffix(" px")
        self.formats: dict[str, QCheckBox] = {}
        grid = QGridLayout()
        can = available_formats()
        for n, name in enumerate(FORMATS):
            box = QCheckBox(FORMAT_LABELS[name])
            box.setChecked(name in ("png", "svg"))
            if name == "png":  # the pipeline always writes them: videos are made from them
                box.setEnabled(False)
                box.setToolTip("Always written (frames/): the videos are made from them")
            if name not in can:
                box.setEnabled(False)
                box.setToolTip("Needs the imageio-ffmpeg package")
            self.formats[name] = box
            grid.addWidget(box, n // 3, n % 3)
        formats = QWidget()
        formats.setLayout(grid)
        grid.setContentsMargins(0, 0, 0, 0)
        self.styled = QCheckBox("Draw with the stroke style (slower)")
        self.styled.setChecked(styled)
        self.layers = QCheckBox("Also write each layer (lines, colour, details)")
        self.folder = QLineEdit(str(folder))
        browse = QPushButton("Browse…")
        browse.clicked.connect(self._browse)
        where = QHBoxLayout()
        where.addWidget(self.folder, 1)
        where.addWidget(browse)
        form = QFormLayout()
        form.addRow("Frames", span)
        form.addRow("Size", self.size)
        form.addRow("Formats", formats)
        form.addRow("", self.styled)
        form.addRow("", self.layers)
        form.addRow("Folder", where)
        self.progress = QProgressBar()
        self.progress.setRange(0, frames)
        self.progress.setValue(0)
        self.message = QLabel("Ready to export.")
        self.export_button = QPushButton("Export")
        self.export_button.setDefault(True)
        self.export_button.clicked.connect(self.start)
        self.cancel_button = QPushButton("Close")
        self.cancel_button.clicked.connect(self._cancel)
        buttons = QHBoxLayout()
        buttons.addWidget(self.message, 1)
        buttons.addWidget(self.cancel_button)
        buttons.addWidget(self.export_button)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.progress)
        layout.addLayout(buttons)
        self.resize(520, self.sizeHint().height())

    def settings(self) -> ExportSettings:
        """The export settings the dialog shows."""
        return ExportSettings(
            folder=Path(self.folder.text()).expanduser(), first=self.first.value() - 1,
            last=self.last.value() - 1, size=self.size.value(),
            formats=tuple(n for n, b in self.formats.items() if b.isChecked()),
            azimuth_deg=self.azimuth, styled=self.styled.isChecked(),
            layers=self.layers.isChecked(), fps=self.fps)

    def _browse(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Export to folder", self.folder.text())
        if folder:
            self.folder.setText(folder)

    @property
    def running(self) -> bool:
        """Whether an export is under way."""
        return self.job is not None

    def start(self) -> None:
        """Start exporting with the dialog's settings, in the background."""
        settings = self.settings()
        try:
            source = self.source()
        except Exception as error:
            from sheetanim_gui.jobs import error_message

            self.error.emit("Cannot export", error_message(error))
            return
        job = Job(lambda control: export_frames(source, settings, control.progress,
                                                control.check))
        job.signals.progress.connect(self._progress)
        job.signals.finished.connect(self._done)
        job.signals.failed.connect(self._failed)
        job.signals.cancelled.connect(self._cancelled)
        self.progress.setRange(0, settings.last - settings.first + 1)
        self.progress.setValue(0)
        self.message.setText("Exporting…")
        self.export_button.setEnabled(False)
        self.cancel_button.setText("Cancel")
        self.job = job.start()

    def _progress(self, done: int, total: int) -> None:
        self.progress.setValue(done)
        self.message.setText(f"Frame {done} of {total}")

    def _finish(self, text: str) -> None:
        self.job = None
        self.message.setText(text)
        self.export_button.setEnabled(True)
        self.cancel_button.setText("Close")

    def _done(self, written: list[Path]) -> None:
        self._finish(f"Wrote {len(written)} files.")
        self.exported.emit(written)

    def _failed(self, message: str) -> None:
        self._finish("Export failed.")
        self.error.emit("Export failed", message)

    def _cancelled(self) -> None:
        self._finish("Export cancelled.")

    def _cancel(self) -> None:
        if self.job is not None:
            self.job.control.cancel()
        else:
            self.reject()
