"""The stick-figure stage: a thin Qt view of a :class:`~sheetanim_gui.stick_sketch.StickSketch`.

Drawn over the preview's frame (faint) or an empty stage. In ``'figure'`` mode a press-drag-
release is one straight stroke: while it is dragged the part it would be is named and
highlighted on the reference skeleton in the corner, and coloured by its length (green at its
true length, dark when foreshortened, red when clamped or refused); on release the sketch takes
it. In ``'path'`` mode the drag is the motion path, its points timed as drawn. The lifted pose
shows from the side in an inset; bones the lifting left ambiguous are ringed in orange, bones a
pending correction would change in magenta.
"""

from __future__ import annotations

import time

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QColor, QFont, QImage, QPainter, QPen
from PySide6.QtWidgets import QWidget

from sheetanim_gui.stick_sketch import FULL_LENGTH, Recognition, StickSketch

FULL_INK = QColor(40, 160, 70)
SHORT_INK = QColor(30, 30, 36)
REFUSED_INK = QColor(200, 40, 40)
AMBIGUOUS_INK = QColor(240, 150, 20, 150)
CORRECTION_INK = QColor(200, 40, 200, 170)
PATH_INK = QColor(40, 90, 200)


class StickStage(QWidget):
    """The stage (see the module notes); stage coordinates are ``size`` x ``size`` pixels.

    Signals: ``strokeAdded(Recognition)`` after each figure stroke, ``pathDrawn(points (n, 2)
    stage pixels, seconds (n,))`` after a path is drawn.
    """

    strokeAdded = Signal(object)
    pathDrawn = Signal(object, object)

    def __init__(self, sketch: StickSketch, parent=None) -> None:
        super().__init__(parent)
        self.sketch = sketch
        self.size = 512
        self.mode = "figure"
        self.background: QImage | None = None
        self.path = np.zeros((0, 2))
        self.path_keys = np.zeros((0, 2))  # where the keys sit on the path, stage pixels
        #: the lifted pose: joint name -> (x, y, z) metres, x right, y up, z toward the viewer
        self.lifted: dict[str, np.ndarray] = {}
        self.ambiguous: set[str] = set()
        self.corrected: set[str] = set()
        #: the key pose before this one as drawn, joint -> (x, y) stage pixels (onion skin)
        self.onion: dict[str, np.ndarray] = {}
        self.caption = ""
        self.live: Recognition | None = None
        self._press: np.ndarray | None = None
        self._drag: list[np.ndarray] = []
        self._times: list[float] = []
        self.clock = time.perf_counter
        self.setMinimumSize(260, 260)
        self.setMouseTracking(False)
        self.setCursor(Qt.CursorShape.CrossCursor)

    # ------------------------------------------------------------------ geometry

    def target(self) -> QRectF:
        """The square the stage is drawn into, widget pixels."""
        side = min(self.width(), self.height()) - 16
        return QRectF((self.width() - side) / 2, (self.height() - side) / 2, side, side)

    def to_widget(self, x: float, y: float) -> QPointF:
        """Widget point of a stage point."""
        t = self.target()
        scale = t.width() / self.size
        return QPointF(t.left() + x * scale, t.top() + y * scale)

    def to_stage(self, point: QPointF) -> np.ndarray:
        """(2,) float64: stage point of a widget point."""
        t = self.target()
        scale = self.size / max(t.width(), 1.0)
        return np.array([(point.x() - t.left()) * scale, (point.y() - t.top()) * scale])

    # ------------------------------------------------------------------ input

    def mousePressEvent(self, event) -> None:
        """Start a stroke (figure mode) or the path."""
        if event.button() != Qt.MouseButton.LeftButton:
            return
        self._press = self.to_stage(event.position())
        self._drag, self._times = [self._press], [self.clock()]
        self.live = None

    def mouseMoveEvent(self, event) -> None:
        """Follow the drag: name the part being drawn, or extend the path."""
        if self._press is None:
            return
        point = self.to_stage(event.position())
        self._drag.append(point)
        self._times.append(self.clock())
        if self.mode == "figure":
            self.live = self.sketch.recognise(self._press, point)
        self.update()

    def mouseReleaseEvent(self, event) -> None:
        """End the stroke: the sketch takes it (or the path is drawn)."""
        if self._press is None or event.button() != Qt.MouseButton.LeftButton:
            return
        end = self.to_stage(event.position())
        points = np.array([*self._drag, end])
        times = np.array([*self._times, self.clock()])
        self._press, self.live = None, None
        if self.mode == "path":
            if len(points) >= 2:
                self.pathDrawn.emit(points, times - times[0])
        else:
            self.strokeAdded.emit(self.sketch.add_stroke(points[[0, -1]]))
        self.update()

    # ------------------------------------------------------------------ painting

    def paintEvent(self, event) -> None:
        """Background, reference, path, bones, the live stroke and the side view."""
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.fillRect(self.rect(), QColor(236, 236, 238))
        t = self.target()
        p.fillRect(t, QColor(255, 255, 255))
        p.setClipRect(t)
        if self.background is not None:
            p.setOpacity(0.35)
            p.drawImage(t, self.background)
            p.setOpacity(1.0)
        self._paint_reference(p, t)
        self._paint_legend(p, t)
        self._paint_onion(p)
        self._paint_path(p)
        self._paint_bones(p)
        self._paint_live(p)
        self._paint_side_view(p, t)
        if self.caption:
            p.setPen(QColor(60, 60, 70))
            p.setFont(QFont(p.font().family(), 9))
            p.drawText(t.adjusted(6, 4, -6, -4), Qt.AlignmentFlag.AlignBottom
                       | Qt.AlignmentFlag.AlignLeft, self.caption)
        p.end()

    def _paint_legend(self, p: QPainter, t: QRectF) -> None:
        p.setFont(QFont(p.font().family(), 8))
        y = t.top() + 14
        for text, ink in (("full length", FULL_INK), ("foreshortened", SHORT_INK),
                          ("ambiguous", AMBIGUOUS_INK), ("corrected", CORRECTION_INK)):
            p.setPen(QPen(ink, 4, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
            p.drawLine(QPointF(t.right() - 100, y), QPointF(t.right() - 86, y))
            p.setPen(QColor(70, 70, 80))
            p.drawText(QPointF(t.right() - 80, y + 4), text)
            y += 14

    def _paint_onion(self, p: QPainter) -> None:
        p.setPen(QPen(QColor(120, 150, 200, 110), 2, Qt.PenStyle.SolidLine,
                      Qt.PenCapStyle.RoundCap))
        for parent, child in self.sketch.reference.bones:
            if parent in self.onion and child in self.onion:
                p.drawLine(self.to_widget(*self.onion[parent]),
                           self.to_widget(*self.onion[child]))

    def _paint_bones(self, p: QPainter) -> None:
        joints = self.sketch.joints
        for bone in self.sketch.bones:
            a, b = (self.to_widget(*joints[n]) for n in (bone.parent, bone.child))
            for names, ink in ((self.ambiguous, AMBIGUOUS_INK),
                               (self.corrected, CORRECTION_INK)):
                if bone.child in names:
                    p.setPen(QPen(ink, 11, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
                    p.drawLine(a, b)
            width = 3.0 + 2.0 * self.sketch.thickness.get(bone.child, 0)
            ink = FULL_INK if bone.full else SHORT_INK
            p.setPen(QPen(ink, width, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
            p.drawLine(a, b)
        p.setPen(QPen(QColor(30, 30, 36), 1.5))
        p.setBrush(QColor(255, 255, 255))
        for name, xy in joints.items():
            r = 4.0 + 1.5 * self.sketch.thickness.get(name, 0)
            p.drawEllipse(self.to_widget(*xy), r, r)
        p.setBrush(Qt.BrushStyle.NoBrush)

    def _paint_live(self, p: QPainter) -> None:
        if self._press is None or len(self._drag) < 2:
            return
        if self.mode == "path":
            return  # the path being drawn is painted with the path
        live = self.live
        start = self.to_widget(*self._press)
        end = self.to_widget(*self._drag[-1])
        if live is not None and live.kind == "bone":
            a, b = self.to_widget(*live.parent_at), self.to_widget(*live.child_at)
            ink = REFUSED_INK if live.clamped else (
                FULL_INK if live.drawn >= FULL_LENGTH * live.true else SHORT_INK)
            p.setPen(QPen(ink, 3, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
            p.drawLine(a, b)
            p.setPen(QPen(REFUSED_INK, 1, Qt.PenStyle.DotLine))
            p.drawLine(start, end)
        else:
            p.setPen(QPen(REFUSED_INK if live is not None and live.kind == "rejected"
                          else SHORT_INK, 2, Qt.PenStyle.DashLine))
            p.drawLine(start, end)
        target = self.sketch.snap(self._drag[-1])
        if target is not None:  # the stroke would end on this joint
            p.setPen(QPen(FULL_INK, 2))
            p.drawEllipse(self.to_widget(*self.sketch.joints[target]), 9, 9)
        if live is not None:
            p.setPen(QColor(30, 30, 36))
            p.drawText(end + QPointF(10, -8), live.message or live.kind)

    def _paint_path(self, p: QPainter) -> None:
        path = self.path if self._press is None or self.mode != "path" else \
            np.array(self._drag)
        if len(path) >= 2:
            p.setPen(QPen(PATH_INK, 2, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
            points = [self.to_widget(*xy) for xy in path]
            p.drawPolyline(points)
        p.setBrush(PATH_INK)
        for xy in self.path_keys:
            p.drawEllipse(self.to_widget(*xy), 4, 4)
        p.setBrush(Qt.BrushStyle.NoBrush)

    def _paint_reference(self, p: QPainter, t: QRectF) -> None:
        """The reference skeleton, small, in the corner; the part being drawn highlighted."""
        ref = self.sketch.reference
        rest = {ref.bones[0][0]: np.zeros(2)}
        for parent, child in ref.bones:
            rest[child] = rest[parent] + ref.directions[child] * ref.lengths[child]
        xy = np.array(list(rest.values()))
        span = max(float(np.ptp(xy[:, 1])), float(np.ptp(xy[:, 0])), 1e-6)
        scale = 0.3 * t.height() / span
        origin = np.array([t.left() + 14, t.top() + 12]) - xy.min(axis=0) * scale
        live = self.live.child if self.live is not None and self.live.kind == "bone" else None
        drawn = self.sketch.drawn
        for parent, child in ref.bones:
            a, b = (QPointF(*(origin + rest[n] * scale)) for n in (parent, child))
            ink = QColor(240, 120, 20) if child == live else (
                QColor(150, 150, 160) if child in drawn else QColor(200, 200, 210))
            p.setPen(QPen(ink, 4 if child == live else 2, Qt.PenStyle.SolidLine,
                          Qt.PenCapStyle.RoundCap))
            p.drawLine(a, b)

    def _paint_side_view(self, p: QPainter, t: QRectF) -> None:
        """The lifted pose seen from its right side (z across, y up), bottom right."""
        if not self.lifted:
            return
        box = QRectF(t.right() - 0.3 * t.width() - 8, t.bottom() - 0.36 * t.height() - 8,
                     0.3 * t.width(), 0.36 * t.height())
        p.fillRect(box, QColor(245, 245, 250, 230))
        p.setPen(QPen(QColor(180, 180, 190), 1))
        p.drawRect(box)
        p.drawText(box.adjusted(4, 2, 0, 0), Qt.AlignmentFlag.AlignTop, "3D, from the side")
        pts = np.array([(v[2], v[1]) for v in self.lifted.values()])
        centre = (pts.max(axis=0) + pts.min(axis=0)) / 2
        scale = 0.8 * box.height() / max(float(np.ptp(pts[:, 1])), 0.5)
        middle = np.array([box.center().x(), box.center().y() + 6])

        def point(name: str) -> QPointF:
            v = self.lifted[name]
            x, y = middle + (np.array([v[2], -v[1]]) - centre * (1, -1)) * scale
            return QPointF(x, y)

        for parent, child in self.sketch.reference.bones:
            if parent in self.lifted and child in self.lifted:
                ink = AMBIGUOUS_INK if child in self.ambiguous else QColor(60, 60, 80)
                p.setPen(QPen(ink, 2.5, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
                p.drawLine(point(parent), point(child))
