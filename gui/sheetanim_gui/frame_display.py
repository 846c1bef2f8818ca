"""The preview's frame widget.

The latest frame fitted and centred, drags to orbit, joint handles for pose corrections and strokes
drawn over the frame.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QColor, QFont, QImage, QPainter, QPainterPath, QPen
from PySide6.QtWidgets import QWidget

#: Ink of strokes drawn over a frame with the pen and the detail pen (RGBA, 0..1).
PEN_INK = (0.1, 0.1, 0.12, 1.0)
DETAIL_INK = (0.2, 0.15, 0.35, 1.0)


class FrameDisplay(QWidget):
    """Shows the latest frame, fitted and centred.

    Horizontal drags orbit the camera; in correction mode (``correcting``) the frame's joints
    are drawn as handles and dragging one emits ``jointMoved(joint, x, y)`` on release, in the
    frame image's pixels. With a drawing tool (``draw_tool`` ``'pen'`` or ``'detail'``) a drag
    (mouse, or tablet with pressure) draws a stroke: ``strokeDrawn(tool, points (n, 2) frame
    pixels, pressure (n,))`` on release; it stays shown (``pending``) until the frame is
    redrawn with it.
    """

    orbit = Signal(float)  # degrees of azimuth to add
    jointMoved = Signal(str, float, float)
    strokeDrawn = Signal(str, object, object)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.image: QImage | None = None
        self.message = "Load a motion (File > Load Motion or drop a .bvh here) to preview it"
        self.caption = ""
        self.setMinimumSize(260, 260)
        self._drag: QPointF | None = None
        self.correcting = False
        self.image_size = 512
        #: joint name -> (x, y) frame-image pixels of the frame shown
        self.handles: dict[str, tuple[float, float]] = {}
        self.dragging: tuple[str, QPointF] | None = None  # joint and its widget position
        self.draw_tool: str | None = None
        self.pen_width = 3.0
        self._gesture: tuple[str, list, list] | None = None  # tool, frame points, pressure
        #: strokes drawn, (tool, (n, 2) frame pixels, width), shown until the frame has them
        self.pending: list[tuple[str, np.ndarray, float]] = []
        self.setCursor(Qt.CursorShape.SizeHorCursor)

    def _update_cursor(self) -> None:
        drawing = self.correcting or self.draw_tool is not None
        self.setCursor(Qt.CursorShape.CrossCursor if drawing else Qt.CursorShape.SizeHorCursor)

    def set_correcting(self, on: bool) -> None:
        """Show the joint handles for pose corrections (or hide them)."""
        self.correcting = bool(on)
        self.dragging = None
        self._update_cursor()
        self.update()

    def set_draw_tool(self, tool: str | None) -> None:
        """``'pen'`` (redraw the frame's strokes), ``'detail'`` or None (drags orbit)."""
        self.draw_tool = tool if tool in ("pen", "detail") else None
        self._gesture = None
        self._update_cursor()

    def target(self) -> QRectF:
        """The square the frame is drawn into, widget pixels."""
        side = min(self.width(), self.height()) - 16
        return QRectF((self.width() - side) / 2, (self.height() - side) / 2, side, side)

    def to_widget(self, x: float, y: float) -> QPointF:
        """Widget point of a frame-image pixel position."""
        t = self.target()
        scale = t.width() / self.image_size
        return QPointF(t.left() + x * scale, t.top() + y * scale)

    def to_image(self, point: QPointF) -> tuple[float, float]:
        """A widget point in frame pixels."""
        t = self.target()
        scale = self.image_size / t.width()
        return ((point.x() - t.left()) * scale, (point.y() - t.top()) * scale)

    def paintEvent(self, event) -> None:
        """Draw the frame, the joint handles and the stroke being drawn."""
        painter = QPainter(self)
        painter.fillRect(self.rect(), QColor(74, 77, 82))
        target = self.target()
        painter.fillRect(target, QColor(255, 255, 255))
        painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
        if self.image is not None:
            painter.drawImage(target, self.image)
        else:
            painter.setPen(QColor(120, 120, 128))
            painter.drawText(target.adjusted(20, 20, -20, -20),
                             Qt.AlignmentFlag.AlignCenter | Qt.TextFlag.TextWordWrap,
                             self.message)
        if self.correcting and self.image is not None:
            self._paint_handles(painter)
        self._paint_strokes(painter)
        if self.caption:
            painter.setPen(QColor(90, 90, 100))
            painter.setFont(QFont(self.font().family(), 9))
            painter.drawText(target.adjusted(8, 6, -8, -6),
                             Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignTop,
                             self.caption)

    def _paint_strokes(self, painter: QPainter) -> None:
        strokes = list(self.pending)
        if self._gesture is not None and len(self._gesture[1]) > 1:
            strokes.append((self._gesture[0], np.array(self._gesture[1]), self.pen_width))
        if not strokes:
            return
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        scale = self.target().width() / self.image_size
        for tool, points, width in strokes:
            ink = PEN_INK if tool == "pen" else DETAIL_INK
            pen = QPen(QColor.fromRgbF(*ink), max(width * scale, 1.0))
            pen.setCapStyle(Qt.PenCapStyle.RoundCap)
            pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
            path = QPainterPath(self.to_widget(*points[0]))
            for x, y in points[1:]:
                path.lineTo(self.to_widget(x, y))
            painter.setPen(pen)
            painter.setBrush(Qt.BrushStyle.NoBrush)
            painter.drawPath(path)

    def _begin_stroke(self, point: QPointF, pressure: float) -> None:
        self._gesture = (self.draw_tool, [self.to_image(point)], [pressure])

    def _extend_stroke(self, point: QPointF, pressure: float) -> None:
        _tool, points, pressures = self._gesture
        p = self.to_image(point)
        if np.hypot(p[0] - points[-1][0], p[1] - points[-1][1]) >= 0.75:
            points.append(p)
            pressures.append(pressure)
            self.update()

    def _finish_stroke(self) -> None:
        (tool, points, pressure), self._gesture = self._gesture, None
        self.update()
        if len(points) >= 2:
            self.pending.append((tool, np.array(points), self.pen_width))
            self.strokeDrawn.emit(tool, np.array(points), np.array(pressure))

    def tabletEvent(self, event) -> None:
        """Pen input with pressure while a drawing tool is on (else mouse events follow)."""
        if self.draw_tool is None or self.correcting or self.image is None:
            event.ignore()
            return
        pressure = float(np.clip(event.pressure(), 0.0, 1.0))
        kind = event.type()
        if kind == event.Type.TabletPress:
            self._begin_stroke(event.position(), pressure)
        elif kind == event.Type.TabletMove and self._gesture is not None:
            self._extend_stroke(event.position(), pressure)
        elif kind == event.Type.TabletRelease and self._gesture is not None:
            self._finish_stroke()
        event.accept()

    def _paint_handles(self, painter: QPainter) -> None:
        from sheetanim_gui.sheet_canvas import side_colour

        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        for name, (x, y) in self.handles.items():
            p = self.to_widget(x, y)
            painter.setPen(QColor(255, 255, 255))
            painter.setBrush(side_colour(name))
            painter.drawEllipse(p, 5.0, 5.0)
        if self.dragging is not None:
            name, p = self.dragging
            start = self.to_widget(*self.handles[name])
            pen = painter.pen()
            pen.setColor(side_colour(name))
            pen.setWidthF(2.0)
            pen.setStyle(Qt.PenStyle.DashLine)
            painter.setPen(pen)
            painter.drawLine(start, p)
            painter.setPen(QColor(255, 255, 255))
            painter.setBrush(side_colour(name))
            painter.drawEllipse(p, 7.0, 7.0)
            painter.setPen(QColor(40, 40, 48))
            painter.drawText(p + QPointF(10, -8), name.replace("_", " "))

    def joint_at(self, point: QPointF, radius: float = 10.0) -> str | None:
        """The handle nearest ``point`` within ``radius`` widget pixels."""
        best, best_d = None, radius
        for name, (x, y) in self.handles.items():
            q = self.to_widget(x, y)
            d = ((q.x() - point.x()) ** 2 + (q.y() - point.y()) ** 2) ** 0.5
            if d <= best_d:
                best, best_d = name, d
        return best

    def mousePressEvent(self, event) -> None:
        """Start a joint drag, a stroke or an orbit."""
        if self.correcting:
            name = self.joint_at(event.position())
            self.dragging = None if name is None else (name, event.position())
            self.update()
            return
        if self.draw_tool is not None and self.image is not None \
                and event.button() == Qt.MouseButton.LeftButton:
            self._begin_stroke(event.position(), 1.0)
            return
        self._drag = event.position()

    def mouseMoveEvent(self, event) -> None:
        """Extend the stroke, move the joint or orbit."""
        if self._gesture is not None:
            self._extend_stroke(event.position(), 1.0)
        elif self.dragging is not None:
            self.dragging = (self.dragging[0], event.position())
            self.update()
        elif self._drag is not None:
            dx = event.position().x() - self._drag.x()
            self._drag = event.position()
            self.orbit.emit(dx * 0.5)

    def mouseReleaseEvent(self, event) -> None:
        """Finish the stroke, the joint correction or the orbit."""
        self._drag = None
        if self._gesture is not None:
            self._finish_stroke()
            return
        if self.dragging is not None:
            name, start = self.dragging[0], self.to_widget(*self.handles[self.dragging[0]])
            self.dragging = None
            end = event.position()
            self.update()
            if abs(end.x() - start.x()) + abs(end.y() - start.y()) > 1.0:
                self.jointMoved.emit(name, *self.to_image(end))
