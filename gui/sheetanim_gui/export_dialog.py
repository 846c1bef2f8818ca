"""The export dialog: frame range, size, camera, frame rate, background, formats and folder.

Runs in the background with a progress bar and a cancel button.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QCheckBox,
    QColorDialog,
    QComboBox,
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

from sheetanim.motion import common_rate
from sheetanim_gui.export import (
    FORMAT_LABELS,
    FORMATS,
    ExportSettings,
    ExportSource,
    available_formats,
    export_frames,
)
from sheetanim_gui.icons import colour_swatch
from sheetanim_gui.jobs import Job

#: The camera choices: label -> ``sheetanim render --camera`` (empty: the preview's angle).
CAMERAS = {"Front": "front", "Side": "side", "Orbit (a turn round the character)": "orbit"}
#: The frame rates animators work at (the motion is resampled to the one chosen).
RATES = (24.0, 25.0, 30.0)
#: Background choices: label -> RGB (None: transparent; "Colour" takes the colour button's).
BACKGROUNDS = {"Transparent": None, "White": (255, 255, 255), "Colour": None}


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
        self._build_look(fps)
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
        form.addRow("Camera", self.camera)
        form.addRow("Frame rate", self._rate_row)
        form.addRow("Background", self._background_row)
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

    def _build_look(self, fps: float) -> None:
        """The camera, frame rate and background controls."""
        self.camera = QComboBox()
        self.camera.addItem(f"The preview's angle ({self.azimuth:.0f}°)", "")
        for label, spec in CAMERAS.items():
            self.camera.addItem(label, spec)
        self.rate = QComboBox()
        default = common_rate(fps)
        for rate in sorted({*RATES, default}):
            self.rate.addItem(f"{rate:g} fps", rate)
        self.rate.setCurrentIndex(self.rate.findData(default))
        self.rate.setToolTip(f"The motion ({fps:g} fps) is resampled to this rate; the frame "
                             "range above is in the motion's frames")
        self.on_twos = QCheckBox("On twos (a drawing every other frame)")
        self._rate_row = QHBoxLayout()
        self._rate_row.addWidget(self.rate)
        self._rate_row.addWidget(self.on_twos, 1)
        self.background = QComboBox()
        self.background.addItems(list(BACKGROUNDS))
        self.background.setToolTip("What the PNG frames and the sprite sheet are laid over "
                                   "(MP4 and GIF keep no transparency: white)")
        self.background_colour = QColor(250, 245, 230)  # paper
        self.colour_button = QPushButton("Choose…")
        self.colour_button.setIcon(colour_swatch(self.background_colour))
        self.colour_button.clicked.connect(self._choose_background)
        self.background.currentIndexChanged.connect(self._background_changed)
        self._background_row = QHBoxLayout()
        self._background_row.addWidget(self.background)
        self._background_row.addWidget(self.colour_button)
        self._background_row.addStretch(1)
        self._background_changed()

    def _background_changed(self) -> None:
        self.colour_button.setEnabled(self.background.currentText() == "Colour")

    def _choose_background(self) -> None:
        colour = QColorDialog.getColor(self.background_colour, self, "Background colour")
        if colour.isValid():
            self.set_background_colour(colour)

    def set_background_colour(self, colour: QColor) -> None:
        """Lay the frames over ``colour`` (the "Colour" background)."""
        self.background_colour = QColor(colour)
        self.colour_button.setIcon(colour_swatch(colour))
        self.background.setCurrentIndex(self.background.findText("Colour"))

    def _background_rgb(self) -> tuple[int, int, int] | None:
        if self.background.currentText() == "Colour":
            c = self.background_colour
            return (c.red(), c.green(), c.blue())
        return BACKGROUNDS[self.background.currentText()]

    def settings(self) -> ExportSettings:
        """The export settings the dialog shows."""
        return ExportSettings(
            folder=Path(self.folder.text()).expanduser(), first=self.first.value() - 1,
            last=self.last.value() - 1, size=self.size.value(),
            formats=tuple(n for n, b in self.formats.items() if b.isChecked()),
            azimuth_deg=self.azimuth, styled=self.styled.isChecked(),
            layers=self.layers.isChecked(), fps=float(self.rate.currentData()),
            camera=self.camera.currentData(), on_twos=self.on_twos.isChecked(),
            background=self._background_rgb())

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
        self.progress.setMaximum(total)  # output frames: the range at the chosen rate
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
