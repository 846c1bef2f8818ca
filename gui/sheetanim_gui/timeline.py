"""The timeline: play/pause, a frame scrubber and the frame number."""

from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QHBoxLayout, QLabel, QSlider, QStyle, QToolButton, QWidget

from sheetanim_gui.document import Document


class Timeline(QWidget):
    """Observes the document's motion and frame; playing steps at the motion's fps."""

    def __init__(self, doc: Document, parent=None) -> None:
        super().__init__(parent)
        self.doc = doc
        self.play = QToolButton()
        self.play.setCheckable(True)
        self.play.setToolTip("Play / pause (Space in the preview)")
        self.play.setIcon(self.style().standardIcon(QStyle.StandardPixmap.SP_MediaPlay))
        self.play.toggled.connect(self._toggled)
        self.first = QToolButton()
        self.first.setIcon(self.style().standardIcon(QStyle.StandardPixmap.SP_MediaSkipBackward))
        self.first.setToolTip("First frame")
        self.first.clicked.connect(lambda: doc.set_frame(0))
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setToolTip("Scrub through the motion")
        self.slider.valueChanged.connect(doc.set_frame)
        self.label = QLabel()
        self.label.setMinimumWidth(110)
        self.label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(8, 2, 8, 2)
        for w in (self.first, self.play):
            layout.addWidget(w)
        layout.addWidget(self.slider, 1)
        layout.addWidget(self.label)
        self.timer = QTimer(self)
        self.timer.timeout.connect(self._step)
        doc.motionChanged.connect(self.refresh)
        doc.projectChanged.connect(self.refresh)
        doc.registrationChanged.connect(self.refresh)
        doc.frameChanged.connect(self._frame)
        self.refresh()

    def refresh(self) -> None:
        """Show the document's frame range."""
        count = self.doc.frame_count() if self.doc.is_open else 0
        self.setEnabled(count > 0)
        self.slider.blockSignals(True)
        self.slider.setRange(0, max(count - 1, 0))
        self.slider.setValue(self.doc.frame)
        self.slider.blockSignals(False)
        if count == 0:
            self.play.setChecked(False)
        self._frame(self.doc.frame)

    def _frame(self, frame: int) -> None:
        count = self.doc.frame_count() if self.doc.is_open else 0
        self.slider.blockSignals(True)
        self.slider.setValue(frame)
        self.slider.blockSignals(False)
        self.label.setText(f"frame {frame + 1} / {count}" if count else "no motion")

    def _toggled(self, playing: bool) -> None:
        sp = QStyle.StandardPixmap
        icon = sp.SP_MediaPause if playing else sp.SP_MediaPlay
        self.play.setIcon(self.style().standardIcon(icon))
        motion = self.doc.motion() if self.doc.is_open else None
        if playing and motion is not None:
            self.timer.start(int(round(1000.0 / motion.fps)))
        else:
            self.timer.stop()

    def _step(self) -> None:
        count = self.doc.frame_count()
        if count:
            self.doc.set_frame((self.doc.frame + 1) % count)
