"""The sheet canvas: the model sheet's views with their layers, the skeleton and the tools.

A QGraphicsView observing a :class:`~sheetanim_gui.document.Document`. Scene coordinates are
source-image pixels shifted by each sheet image's offset (images sit side by side). The
canvas changes the document only through its action methods, one undoable command per
mouse gesture.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import (
    QBrush,
    QColor,
    QPainter,
    QPainterPath,
    QPen,
    QPixmap,
)
from PySide6.QtWidgets import (
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsLineItem,
    QGraphicsPathItem,
    QGraphicsPixmapItem,
    QGraphicsScene,
    QGraphicsView,
)

from sheetanim.sheet import unsure_joints
from sheetanim.skeleton import canonical_skeleton
from sheetanim.strokes import Stroke, stroke_outline
from sheetanim_gui.colour_layer import brush_patch, fill_patch
from sheetanim_gui.document import Document
from sheetanim_gui.document_state import SheetImage
from sheetanim_gui.qt_images import qimage

#: Layers from bottom to top, as the Layers panel lists them.
LAYERS = ("sheet", "colours", "strokes", "details", "mesh", "skeleton")
#: Tools of the toolbox.
TOOLS = ("skeleton", "pen", "detail", "eraser", "brush", "fill", "picker", "pan")

LEFT, RIGHT, CENTRE = QColor(40, 110, 235), QColor(225, 50, 50), QColor(30, 170, 80)
MESH_OUTLINE = QColor(255, 120, 0)
UNSURE = QColor(255, 200, 0)


def side_colour(name: str) -> QColor:
    """The colour of a joint's handle: left, right or centre."""
    return LEFT if name.startswith("left_") else RIGHT if name.startswith("right_") else CENTRE


class LayerItem(QGraphicsItem):
    """An empty parent: hiding it hides one layer; its children get their own events."""

    def boundingRect(self) -> QRectF:
        """Empty: the layer only groups its children."""
        return QRectF()

    def paint(self, painter, option, widget=None) -> None:
        """Draw nothing: the children draw themselves."""
        pass


class ColourLayerItem(QGraphicsPixmapItem):
    """A colour layer laid over the sheet with normal alpha blending.

    (as :func:`~sheetanim_gui.colour_layer.painted_sheet` composes it for the colour transfer), so
    painted areas show the colour picked.
    """


class JointItem(QGraphicsEllipseItem):
    """A joint handle: a dot of constant screen size, dragged with the left button."""

    RADIUS = 5.5

    def __init__(self, canvas: SheetCanvas, view: str, name: str, parent: QGraphicsItem):
        r = self.RADIUS
        super().__init__(-r, -r, 2 * r, 2 * r, parent)
        self.canvas, self.view, self.name = canvas, view, name
        self.setBrush(QBrush(side_colour(name)))
        self.setPen(QPen(Qt.GlobalColor.white, 1.5))
        self.setFlags(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations
                      | QGraphicsItem.GraphicsItemFlag.ItemIsMovable
                      | QGraphicsItem.GraphicsItemFlag.ItemSendsGeometryChanges)
        self.setCursor(Qt.CursorShape.OpenHandCursor)
        self.setToolTip(name.replace("_", " "))
        self.setZValue(2)
        self._press: QPointF | None = None
        # A ring around a joint placed unsure of: the ones to check first.
        ring_r = 2.0 * r
        self.ring = QGraphicsEllipseItem(-ring_r, -ring_r, 2 * ring_r, 2 * ring_r, self)
        self.ring.setPen(QPen(UNSURE, 2.0))
        self.ring.setVisible(False)

    def set_unsure(self, unsure: bool) -> None:
        """Show the ring (and say so in the tooltip) when the joint was placed unsure of."""
        self.ring.setVisible(unsure)
        label = self.name.replace("_", " ")
        self.setToolTip(f"{label} (placed automatically, unsure: check it)" if unsure
                        else label)

    def mousePressEvent(self, event) -> None:
        """Remember where a drag of the joint starts."""
        self._press = self.pos()
        super().mousePressEvent(event)

    def itemChange(self, change, value):
        """Redraw the bones when the joint moves."""
        if change == QGraphicsItem.GraphicsItemChange.ItemPositionHasChanged:
            self.canvas._update_bones(self.view)
        return super().itemChange(change, value)

    def mouseReleaseEvent(self, event) -> None:
        """Report the joint's move, if it moved, as one undoable edit."""
        super().mouseReleaseEvent(event)
        start, self._press = self._press, None
        if start is not None and self.pos() != start:
            self.canvas._joint_dropped(self, start)


class SheetCanvas(QGraphicsView):
    """The sheet with its layers.

    Zoom with the wheel, pan with the middle button or space + drag; the current tool acts on
    left-button drags.
    """

    colourPicked = Signal(QColor)
    status = Signal(str)

    def __init__(self, doc: Document, parent=None) -> None:
        super().__init__(parent)
        self.doc = doc
        self.setScene(QGraphicsScene(self))
        self.setRenderHints(QPainter.RenderHint.Antialiasing
                            | QPainter.RenderHint.SmoothPixmapTransform)
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.setBackgroundBrush(QColor(74, 77, 82))
        self.setFrameShape(QGraphicsView.Shape.NoFrame)
        self.setMouseTracking(True)
        self.tool = "skeleton"
        self.paint_colour = QColor(235, 170, 60)
        self.pen_width = 3.0
        self.brush_radius = 12.0
        self.eraser_radius = 10.0
        self.layers = {name: LayerItem() for name in LAYERS}
        self._skeleton = canonical_skeleton()
        self._joint_items: dict[str, dict[str, JointItem]] = {}
        self._bone_items: dict[str, list[tuple[QGraphicsLineItem, str, str]]] = {}
        self._stroke_items: dict[tuple[str, str], list[QGraphicsPathItem]] = {}
        self._colour_items: dict[str, ColourLayerItem] = {}
        self._gesture: dict | None = None
        self._pan: QPointF | None = None
        self._space = False
        doc.projectChanged.connect(self._rebuild)
        doc.jointsChanged.connect(self._place_joints)
        doc.strokesChanged.connect(self._draw_strokes)
        doc.coloursChanged.connect(lambda key, box: self._draw_colours(key))
        doc.registrationChanged.connect(self._draw_mesh_outline)
        self._rebuild()

    # ------------------------------------------------------------------ building the scene

    def _rebuild(self) -> None:
        scene = self.scene()
        scene.clear()
        self.layers = {name: LayerItem() for name in LAYERS}
        self._joint_items, self._bone_items, self._stroke_items = {}, {}, {}
        self._colour_items = {}
        for z, name in enumerate(LAYERS):
            self.layers[name].setZValue(z)
            scene.addItem(self.layers[name])
        if not self.doc.is_open:
            scene.setSceneRect(QRectF(0, 0, 800, 600))
            return
        for sheet in self.doc.sheets:
            item = QGraphicsPixmapItem(QPixmap.fromImage(qimage(sheet.pixels)),
                                       self.layers["sheet"])
            item.setPos(sheet.offset, 0)
            item.setTransformationMode(Qt.TransformationMode.SmoothTransformation)
            colours = ColourLayerItem(self.layers["colours"])
            colours.setPos(sheet.offset, 0)
            self._colour_items[sheet.key] = colours
            self._draw_colours(sheet.key)
        for view in self.doc.joints:
            self._build_skeleton(view)
            for layer in ("strokes", "details"):
                self._draw_strokes(layer, view)
        self._draw_mesh_outline()
        last = self.doc.sheets[-1]
        rect = QRectF(0, 0, last.offset + last.width,
                      max(s.height for s in self.doc.sheets))
        scene.setSceneRect(rect.adjusted(-200, -200, 200, 200))
        self.fit_sheet()

    def fit_sheet(self) -> None:
        """Zoom so the whole sheet fits the window."""
        if self.doc.is_open:
            self.fitInView(self.scene().sceneRect().adjusted(150, 150, -150, -150),
                           Qt.AspectRatioMode.KeepAspectRatio)

    def set_layer_visible(self, name: str, visible: bool) -> None:
        """Show or hide the layer ``name``."""
        self.layers[name].setVisible(visible)

    def _offset(self, view: str) -> float:
        return self.doc.sheet_of(view).offset

    def _build_skeleton(self, view: str) -> None:
        joints = self.doc.joints[view]
        items = {name: JointItem(self, view, name, self.layers["skeleton"])
                 for name in joints.names if joints.get(name) is not None}
        bones = []
        names = self._skeleton.names
        for j, parent in enumerate(self._skeleton.parents):
            if parent >= 0 and names[j] in items and names[parent] in items:
                line = QGraphicsLineItem(self.layers["skeleton"])
                pen = QPen(side_colour(names[j]), 2.5)
                pen.setCosmetic(True)
                pen.setCapStyle(Qt.PenCapStyle.RoundCap)
                line.setPen(pen)
                line.setOpacity(0.8)
                bones.append((line, names[parent], names[j]))
        self._joint_items[view], self._bone_items[view] = items, bones
        self._place_joints(view)

    def _place_joints(self, view: str) -> None:
        joints, offset = self.doc.joints[view], self._offset(view)
        unsure = set(unsure_joints(joints))
        for name, item in self._joint_items.get(view, {}).items():
            p = joints.get(name)
            if p is not None:
                item.setPos(offset + p[0], p[1])
            item.set_unsure(name in unsure)
        self._update_bones(view)

    def _update_bones(self, view: str) -> None:
        items = self._joint_items.get(view, {})
        for line, a, b in self._bone_items.get(view, []):
            line.setLine(items[a].pos().x(), items[a].pos().y(),
                         items[b].pos().x(), items[b].pos().y())

    def _joint_dropped(self, item: JointItem, start: QPointF) -> None:
        offset = self._offset(item.view)
        self.doc.move_joint(item.view, item.name, (item.pos().x() - offset, item.pos().y()))
        self.status.emit(f"Moved {item.name.replace('_', ' ')} ({item.view} view)")

    def _draw_strokes(self, layer: str, view: str) -> None:
        for item in self._stroke_items.pop((layer, view), []):
            self.scene().removeItem(item)
        offset = self._offset(view)
        items = []
        for stroke in self.doc.view_strokes(layer, view):
            items.append(self._stroke_item(stroke, offset, self.layers[layer]))
        self._stroke_items[(layer, view)] = items

    @staticmethod
    def _stroke_item(stroke: Stroke, offset: float, parent: QGraphicsItem) -> QGraphicsPathItem:
        outline = stroke_outline(stroke)
        path = QPainterPath()
        path.addPolygon([QPointF(offset + x, y) for x, y in outline])
        path.closeSubpath()
        item = QGraphicsPathItem(path, parent)
        r, g, b, a = (int(round(c * 255)) for c in stroke.colour)
        item.setBrush(QColor(r, g, b, a))
        item.setPen(QPen(Qt.PenStyle.NoPen))
        return item

    def _draw_colours(self, key: str) -> None:
        item = self._colour_items.get(key)
        if item is not None:
            item.setPixmap(QPixmap.fromImage(qimage(self.doc.colours[key])))

    def _draw_mesh_outline(self) -> None:
        for item in self.layers["mesh"].childItems():
            self.scene().removeItem(item)
        reg = self.doc.registration
        if reg is None or reg.outlines is None:
            return
        pen = QPen(MESH_OUTLINE, 2.0, Qt.PenStyle.DashLine)
        pen.setCosmetic(True)
        for view, loops in reg.outlines.items():
            if view not in self.doc.joints:
                continue
            offset = self._offset(view)
            path = QPainterPath()
            for loop in loops:
                path.addPolygon([QPointF(offset + x, y) for x, y in loop])
                path.closeSubpath()
            QGraphicsPathItem(path, self.layers["mesh"]).setPen(pen)

    # ------------------------------------------------------------------ where things are

    def sheet_at(self, scene_point: QPointF) -> SheetImage | None:
        """The sheet image under ``scene_point``, or None."""
        for sheet in self.doc.sheets:
            if sheet.offset <= scene_point.x() < sheet.offset + sheet.width \
                    and 0 <= scene_point.y() < sheet.height:
                return sheet
        return None

    def view_for(self, sheet: SheetImage, points: np.ndarray) -> str:
        """The view of ``sheet`` whose box holds (or lies nearest) the points' centre."""
        centre = points.mean(axis=0)

        def distance(view: str) -> float:
            x0, y0, x1, y1 = self.doc.project.views[view].box
            return float(np.hypot(max(x0 - centre[0], 0, centre[0] - x1),
                                  max(y0 - centre[1], 0, centre[1] - y1)))

        return min(sheet.views, key=distance)

    # ------------------------------------------------------------------ mouse and tablet

    def wheelEvent(self, event) -> None:
        """Zoom about the cursor."""
        factor = 1.0015 ** event.angleDelta().y()
        scale = self.transform().m11() * factor
        if 0.02 < scale < 40:
            self.scale(factor, factor)

    def keyPressEvent(self, event) -> None:
        """Space held: pan with the left button."""
        if event.key() == Qt.Key.Key_Space and not event.isAutoRepeat():
            self._space = True
            self.viewport().setCursor(Qt.CursorShape.OpenHandCursor)
        super().keyPressEvent(event)

    def keyReleaseEvent(self, event) -> None:
        """Space released: the current tool again."""
        if event.key() == Qt.Key.Key_Space and not event.isAutoRepeat():
            self._space = False
            self.viewport().unsetCursor()
        super().keyReleaseEvent(event)

    def mousePressEvent(self, event) -> None:
        """Start panning (middle button, space or the pan tool) or the current tool's drag."""
        pan = event.button() == Qt.MouseButton.MiddleButton or (
            event.button() == Qt.MouseButton.LeftButton and (self._space or self.tool == "pan"))
        if pan:
            self._pan = event.position()
            self.viewport().setCursor(Qt.CursorShape.ClosedHandCursor)
            return
        if event.button() == Qt.MouseButton.LeftButton and self.tool != "skeleton":
            self._begin(self.mapToScene(event.position().toPoint()), 1.0)
            return
        super().mousePressEvent(event)

    def mouseMoveEvent(self, event) -> None:
        """Pan, extend the drag, or show the pixel under the cursor."""
        if self._pan is not None:
            delta = event.position() - self._pan
            self._pan = event.position()
            self.horizontalScrollBar().setValue(self.horizontalScrollBar().value() - delta.x())
            self.verticalScrollBar().setValue(self.verticalScrollBar().value() - delta.y())
            return
        scene = self.mapToScene(event.position().toPoint())
        if self._gesture is not None:
            self._extend(scene, 1.0)
            return
        sheet = self.sheet_at(scene)
        if sheet is not None:
            self.status.emit(f"{scene.x() - sheet.offset:.0f}, {scene.y():.0f} px")
        super().mouseMoveEvent(event)

    def mouseReleaseEvent(self, event) -> None:
        """Finish panning or the current tool's drag."""
        if self._pan is not None and event.button() in (Qt.MouseButton.MiddleButton,
                                                        Qt.MouseButton.LeftButton):
            self._pan = None
            self.viewport().unsetCursor()
            return
        if self._gesture is not None and event.button() == Qt.MouseButton.LeftButton:
            self._finish()
            return
        super().mouseReleaseEvent(event)

    def tabletEvent(self, event) -> None:
        """Pen input with pressure; accepted, so Qt synthesises no mouse events for it."""
        if self.tool in ("skeleton", "pan"):
            event.ignore()
            return
        scene = self.mapToScene(event.position().toPoint())
        pressure = float(np.clip(event.pressure(), 0.0, 1.0))
        kind = event.type()
        if kind == event.Type.TabletPress:
            self._begin(scene, pressure)
        elif kind == event.Type.TabletMove and self._gesture is not None:
            self._extend(scene, pressure)
        elif kind == event.Type.TabletRelease and self._gesture is not None:
            self._finish()
        event.accept()

    # ------------------------------------------------------------------ gestures

    def _begin(self, scene: QPointF, pressure: float) -> None:
        sheet = self.sheet_at(scene)
        if sheet is None or not self.doc.is_open:
            return
        local = np.array([scene.x() - sheet.offset, scene.y()])
        if self.tool == "fill":
            rgba = self.paint_colour.getRgb()
            self.doc.paint(sheet.key, fill_patch(sheet.pixels, self.doc.colours[sheet.key],
                                                 local, rgba), "Fill")
            return
        if self.tool == "picker":
            self.colourPicked.emit(self._colour_at(sheet, local))
            return
        preview = QGraphicsPathItem()
        preview.setZValue(100)
        self.scene().addItem(preview)
        self._gesture = {"sheet": sheet, "points": [local], "pressure": [pressure],
                         "preview": preview}
        self._show_gesture()

    def _extend(self, scene: QPointF, pressure: float) -> None:
        g = self._gesture
        local = np.array([scene.x() - g["sheet"].offset, scene.y()])
        if np.hypot(*(local - g["points"][-1])) >= 0.75:
            g["points"].append(local)
            g["pressure"].append(pressure)
            self._show_gesture()

    def _show_gesture(self) -> None:
        g = self._gesture
        offset = g["sheet"].offset
        path = QPainterPath(QPointF(offset + g["points"][0][0], g["points"][0][1]))
        for x, y in g["points"][1:]:
            path.lineTo(offset + x, y)
        if self.tool in ("pen", "detail"):
            pen = QPen(QColor(30, 30, 36) if self.tool == "pen" else QColor(90, 60, 150),
                       self.pen_width)
        elif self.tool == "brush":
            colour = QColor(self.paint_colour)
            colour.setAlpha(150)
            pen = QPen(colour, 2 * self.brush_radius)
        else:
            pen = QPen(QColor(255, 255, 255, 140), 2 * self.eraser_radius)
        pen.setCapStyle(Qt.PenCapStyle.RoundCap)
        pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        g["preview"].setPen(pen)
        g["preview"].setPath(path)

    def _finish(self) -> None:
        g, self._gesture = self._gesture, None
        self.scene().removeItem(g["preview"])
        sheet, points = g["sheet"], np.array(g["points"])
        if self.tool in ("pen", "detail"):
            if len(points) < 2:
                return
            colour = (0.1, 0.1, 0.12, 1.0) if self.tool == "pen" else (0.2, 0.15, 0.35, 1.0)
            stroke = Stroke(points, np.array(g["pressure"]), self.pen_width, colour)
            layer = "strokes" if self.tool == "pen" else "details"
            self.doc.add_stroke(layer, self.view_for(sheet, points), stroke)
        elif self.tool == "brush":
            self.doc.paint(sheet.key, brush_patch(self.doc.colours[sheet.key], points,
                                                  self.brush_radius,
                                                  self.paint_colour.getRgb()))
        elif self.tool == "eraser":
            self._erase(sheet, points)

    def _erase(self, sheet: SheetImage, points: np.ndarray) -> None:
        removed = []
        for layer in ("strokes", "details"):
            for view in sheet.views:
                for index, stroke in enumerate(self.doc.view_strokes(layer, view)):
                    gap = np.linalg.norm(stroke.points[:, None] - points[None], axis=2).min()
                    if gap <= self.eraser_radius + stroke.width / 2:
                        removed.append((layer, view, index, stroke))
        patch = brush_patch(self.doc.colours[sheet.key], points, self.eraser_radius,
                            (0, 0, 0, 0))
        self.doc.erase(removed, [] if patch is None else [(sheet.key, patch)])

    def _colour_at(self, sheet: SheetImage, local: np.ndarray) -> QColor:
        x, y = int(local[0]), int(local[1])
        paint = self.doc.colours[sheet.key][y, x]
        r, g, b = (paint if paint[3] > 0 else sheet.pixels[y, x])[:3]
        return QColor(int(r), int(g), int(b))
