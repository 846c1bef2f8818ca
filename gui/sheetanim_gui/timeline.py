"""The timeline: play/pause, a frame scrubber, key pose marks, frame number, fps and loop."""

from __future__ import annotations

from PySide6.QtCore import QPointF, Qt, QTimer
from PySide6.QtGui import QColor, QPainter, QPen, QPolygonF
from PySide6.QtWidgets import (
    QCheckBox,
    QHBoxLayout,
    QLabel,
    QSlider,
    QStyle,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from sheetanim_gui.document import Document

#: Pixels the slider's groove is inset at each end (half its handle).
GROOVE_INSET = 8


class KeyMarks(QWidget):
    """The key poses as marks under the scrubber: click one to go there, drag it to move it."""

    def __init__(self, doc: Document, parent=None) -> None:
        super().__init__(parent)
        self.doc = doc
        self.setFixedHeight(14)
        self.setToolTip("Key poses: click to go to one, drag to move it")
        self._dragging: int | None = None
        doc.keyPosesChanged.connect(self.update)
        doc.motionChanged.connect(self.update)
        doc.frameChanged.connect(lambda _: self.update())

    def frames(self) -> list[int]:
        """The frames of the key poses."""
        keys = self.doc.key_poses
        return [] if keys is None else [p.frame for p in keys.poses]

    def x_of(self, frame: int) -> float:
        """Widget x of ``frame``, in line with the scrubber's groove."""
        count = max(self.doc.frame_count() - 1, 1)
        return GROOVE_INSET + frame / count * (self.width() - 2 * GROOVE_INSET)

    def frame_at(self, x: float) -> int:
        """The frame under widget x (clamped to the motion, or beyond it by one key)."""
        count = max(self.doc.frame_count() - 1, 1)
        share = (x - GROOVE_INSET) / max(self.width() - 2 * GROOVE_INSET, 1)
        return max(int(round(share * count)), 0)

    def mousePressEvent(self, event) -> None:
        """Pick the nearest mark (within 6 px) to drag, else go to the frame under it."""
        x = event.position().x()
        near = [f for f in self.frames() if abs(self.x_of(f) - x) <= 6]
        self._dragging = near[0] if near else None
        self.doc.set_frame(self._dragging if near else self.frame_at(x))

    def mouseReleaseEvent(self, event) -> None:
        """Drop a dragged mark: its key pose moves to the frame under it."""
        if self._dragging is None:
            return
        frame, to = self._dragging, self.frame_at(event.position().x())
        self._dragging = None
        keys = self.doc.key_poses
        if to != frame and keys.pose_at(to) is None:
            from sheetanim_gui.key_pose_track import moved_pose

            self.doc.set_key_poses(moved_pose(keys, frame, to),
                                   f"Move key pose to frame {to + 1}")
            self.doc.set_frame(to)

    def paintEvent(self, event) -> None:
        """A diamond per key pose, the current frame's filled."""
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.setPen(QPen(QColor(200, 110, 20), 1.2))
        for frame in self.frames():
            x = self.x_of(frame)
            p.setBrush(QColor(240, 150, 20) if frame == self.doc.frame else QColor(255, 230, 190))
            p.drawPolygon(QPolygonF([QPointF(x, 1), QPointF(x + 5, 7), QPointF(x, 13),
                                     QPointF(x - 5, 7)]))
        p.end()


class Timeline(QWidget):
    """Observes the document's motion and frame; playing steps at the motion's fps.

    Playing wraps to the first frame when :attr:`loop` is checked, else stops on the last.
    """

    def __init__(self, doc: Document, parent=None) -> None:
        super().__init__(parent)
        self.doc = doc
        self.play = QToolButton()
        self.play.setCheckable(True)
        self.play.setToolTip("Play / pause (Space)")
        self.play.setIcon(self.style().standardIcon(QStyle.StandardPixmap.SP_MediaPlay))
        self.play.toggled.connect(self._toggled)
        self.first = QToolButton()
        self.first.setIcon(self.style().standardIcon(QStyle.StandardPixmap.SP_MediaSkipBackward))
        self.first.setToolTip("First frame (Home)")
        self.first.clicked.connect(self.go_first)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setToolTip("Scrub through the motion")
        self.slider.valueChanged.connect(doc.set_frame)
        self.label = QLabel()
        self.label.setMinimumWidth(110)
        self.label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        self.fps_label = QLabel()
        self.fps_label.setToolTip("The motion's frames per second (playback rate)")
        self.loop = QCheckBox("Loop")
        self.loop.setChecked(True)
        self.loop.setToolTip("Play from the first frame again after the last")
        self.marks = KeyMarks(doc)
        scrubber = QVBoxLayout()
        scrubber.setSpacing(0)
        scrubber.addWidget(self.slider)
        scrubber.addWidget(self.marks)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(8, 2, 8, 2)
        for w in (self.first, self.play):
            layout.addWidget(w)
        layout.addLayout(scrubber, 1)
        for w in (self.label, self.fps_label, self.loop):
            layout.addWidget(w)
        self.timer = QTimer(self)
        self.timer.timeout.connect(self._step)
        doc.motionChanged.connect(self.refresh)
        doc.keyPosesChanged.connect(self.refresh)
        doc.projectChanged.connect(self.refresh)
        doc.registrationChanged.connect(self.refresh)
        doc.frameChanged.connect(self._frame)
        self.refresh()

    def refresh(self) -> None:
        """Show the document's frame range."""
        count = self.doc.frame_count()
        self.setEnabled(count > 0)
        self.slider.blockSignals(True)
        self.slider.setRange(0, max(count - 1, 0))
        self.slider.setValue(self.doc.frame)
        self.slider.blockSignals(False)
        if count == 0:
            self.play.setChecked(False)
        motion = self.doc.motion()
        self.fps_label.setText("" if motion is None else f"{motion.fps:g} fps")
        self._frame(self.doc.frame)

    # ------------------------------------------------------------------ keyboard commands

    def toggle_play(self) -> None:
        """Play, or pause when playing (Space)."""
        if self.doc.frame_count():
            self.play.toggle()

    def step(self, delta: int) -> None:
        """Go ``delta`` frames on, pausing playback (arrow keys, ``,`` and ``.``)."""
        self.play.setChecked(False)
        self.doc.set_frame(self.doc.frame + delta)

    def go_first(self) -> None:
        """The first frame (Home)."""
        self.doc.set_frame(0)

    def go_last(self) -> None:
        """The last frame (End)."""
        self.doc.set_frame(self.doc.frame_count() - 1)

    def _frame(self, frame: int) -> None:
        count = self.doc.frame_count()
        self.slider.blockSignals(True)
        self.slider.setValue(frame)
        self.slider.blockSignals(False)
        self.label.setText(f"frame {frame + 1} / {count}" if count else "no motion")

    def _toggled(self, playing: bool) -> None:
        sp = QStyle.StandardPixmap
        icon = sp.SP_MediaPause if playing else sp.SP_MediaPlay
        self.play.setIcon(self.style().standardIcon(icon))
        motion = self.doc.motion()
        last = self.doc.frame + 1 >= self.doc.frame_count()
        if playing and last and not self.loop.isChecked():
            self.doc.set_frame(0)  # played once to the end: play it again from the start
        if playing and motion is not None:
            self.timer.start(int(round(1000.0 / motion.fps)))
        else:
            self.timer.stop()

    def _step(self) -> None:
        count = self.doc.frame_count()
        if not count:
            return
        if self.doc.frame + 1 >= count and not self.loop.isChecked():
            self.play.setChecked(False)  # the end of a shot played once
            return
        self.doc.set_frame((self.doc.frame + 1) % count)
