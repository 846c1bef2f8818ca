"""Toolbar icons drawn with QPainter (no image files to ship)."""

from __future__ import annotations

from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QIcon, QPainter, QPainterPath, QPen, QPixmap

INK = QColor(45, 48, 56)
ACCENT = QColor(40, 110, 235)


def _canvas(draw) -> QIcon:
    pixmap = QPixmap(48, 48)
    pixmap.fill(Qt.GlobalColor.transparent)
    p = QPainter(pixmap)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.scale(1.5, 1.5)
    pen = QPen(INK, 2.2, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap,
               Qt.PenJoinStyle.RoundJoin)
    p.setPen(pen)
    draw(p)
    p.end()
    return QIcon(pixmap)


def _skeleton(p: QPainter) -> None:
    pts = [QPointF(16, 5), QPointF(16, 15), QPointF(8, 12), QPointF(24, 12),
           QPointF(11, 27), QPointF(21, 27)]
    for a, b in ((0, 1), (1, 2), (1, 3), (1, 4), (1, 5)):
        p.drawLine(pts[a], pts[b])
    p.setBrush(QBrush(ACCENT))
    p.setPen(QPen(Qt.GlobalColor.white, 1))
    for pt in pts:
        p.drawEllipse(pt, 3, 3)


def _pen(p: QPainter, colour: QColor = INK) -> None:
    path = QPainterPath(QPointF(6, 26))
    path.lineTo(9, 19)
    path.lineTo(23, 5)
    path.lineTo(27, 9)
    path.lineTo(13, 23)
    path.closeSubpath()
    p.setBrush(QBrush(colour.lighter(170)))
    p.drawPath(path)
    p.drawLine(QPointF(9, 19), QPointF(13, 23))


def _detail(p: QPainter) -> None:
    _pen(p, QColor(110, 70, 170))
    p.setBrush(QBrush(QColor(110, 70, 170)))
    p.drawEllipse(QPointF(25, 25), 2.5, 2.5)


def _eraser(p: QPainter) -> None:
    p.translate(16, 16)
    p.rotate(-40)
    p.setBrush(QBrush(QColor(240, 150, 160)))
    p.drawRoundedRect(QRectF(-11, -6, 22, 12), 2, 2)
    p.setBrush(QBrush(QColor(250, 250, 250)))
    p.drawRoundedRect(QRectF(-11, -6, 8, 12), 2, 2)


def _brush(p: QPainter) -> None:
    p.drawLine(QPointF(26, 4), QPointF(15, 16))
    p.setBrush(QBrush(QColor(235, 170, 60)))
    path = QPainterPath(QPointF(13, 14))
    path.cubicTo(QPointF(6, 16), QPointF(9, 24), QPointF(4, 28))
    path.cubicTo(QPointF(12, 28), QPointF(19, 25), QPointF(18, 19))
    path.closeSubpath()
    p.drawPath(path)


def _fill(p: QPainter) -> None:
    p.translate(14, 17)
    p.rotate(-30)
    p.setBrush(QBrush(QColor(250, 250, 250)))
    p.drawRect(QRectF(-8, -8, 16, 16))
    p.resetTransform()
    p.scale(1.5, 1.5)
    p.setBrush(QBrush(QColor(60, 150, 230)))
    drop = QPainterPath(QPointF(26, 18))
    drop.cubicTo(QPointF(23, 24), QPointF(24, 28), QPointF(26, 28))
    drop.cubicTo(QPointF(28, 28), QPointF(29, 24), QPointF(26, 18))
    p.drawPath(drop)


def _picker(p: QPainter) -> None:
    p.drawLine(QPointF(6, 26), QPointF(19, 13))
    p.setBrush(QBrush(INK))
    p.drawEllipse(QPointF(23, 9), 4.5, 4.5)
    p.drawLine(QPointF(16, 10), QPointF(22, 16))


def _pan(p: QPainter) -> None:
    for a, b in ((QPointF(16, 4), QPointF(16, 28)), (QPointF(4, 16), QPointF(28, 16))):
        p.drawLine(a, b)
    for tip, d1, d2 in ((QPointF(16, 4), (-3, 3), (3, 3)), (QPointF(16, 28), (-3, -3), (3, -3)),
                        (QPointF(4, 16), (3, -3), (3, 3)), (QPointF(28, 16), (-3, -3), (-3, 3))):
        p.drawLine(tip, tip + QPointF(*d1))
        p.drawLine(tip, tip + QPointF(*d2))


def _register(p: QPainter) -> None:
    p.setPen(QPen(QColor(255, 120, 0), 2.0, Qt.PenStyle.DashLine))
    p.drawEllipse(QPointF(16, 7), 4, 4)
    body = QPainterPath(QPointF(10, 13))
    body.lineTo(22, 13)
    body.lineTo(21, 29)
    body.lineTo(11, 29)
    body.closeSubpath()
    p.drawPath(body)
    p.setPen(QPen(ACCENT, 2.2))
    p.drawLine(QPointF(16, 11), QPointF(16, 22))


def _motion(p: QPainter) -> None:
    path = QPainterPath(QPointF(3, 20))
    path.cubicTo(QPointF(9, 6), QPointF(13, 30), QPointF(19, 14))
    path.cubicTo(QPointF(22, 7), QPointF(26, 10), QPointF(29, 14))
    p.drawPath(path)
    p.setBrush(QBrush(ACCENT))
    p.drawEllipse(QPointF(29, 14), 2.5, 2.5)


def _export(p: QPainter) -> None:
    p.drawRoundedRect(QRectF(5, 12, 18, 16), 2, 2)
    p.setPen(QPen(ACCENT, 2.4, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
    p.drawLine(QPointF(14, 20), QPointF(27, 6))
    p.drawLine(QPointF(27, 6), QPointF(20, 6))
    p.drawLine(QPointF(27, 6), QPointF(27, 13))


def _undo(p: QPainter) -> None:
    # A hooked arrow turning back to the left: the shape editors use for undo (not "back").
    path = QPainterPath(QPointF(8, 13))
    path.cubicTo(QPointF(14, 7), QPointF(28, 8), QPointF(25, 24))
    p.drawPath(path)
    p.drawLine(QPointF(8, 13), QPointF(8, 5))
    p.drawLine(QPointF(8, 13), QPointF(16, 13))


def _redo(p: QPainter) -> None:
    p.translate(32, 0)
    p.scale(-1, 1)  # undo's arrow, mirrored
    _undo(p)


_DRAWERS = {"skeleton": _skeleton, "pen": _pen, "detail": _detail, "eraser": _eraser,
            "brush": _brush, "fill": _fill, "picker": _picker, "pan": _pan,
            "register": _register, "motion": _motion, "export": _export, "undo": _undo,
            "redo": _redo}


def icon(name: str) -> QIcon:
    """The icon called ``name``: a tool, register, motion, export, undo or redo."""
    return _canvas(_DRAWERS[name])


def colour_swatch(colour: QColor) -> QIcon:
    """A round swatch of ``colour`` for the paint colour button."""
    pixmap = QPixmap(32, 32)
    pixmap.fill(Qt.GlobalColor.transparent)
    p = QPainter(pixmap)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.setPen(QPen(INK, 1.5))
    p.setBrush(QBrush(colour))
    p.drawRoundedRect(QRectF(4, 4, 24, 24), 5, 5)
    p.end()
    return QIcon(pixmap)
