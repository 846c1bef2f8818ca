"""The main window's layout.

Its actions, menus, toolbars, docks and status bar, and the tool and paint controls:
:class:`WindowLayout`, composed into :class:`~sheetanim_gui.main_window.MainWindow`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtGui import QAction, QActionGroup, QColor, QKeySequence
from PySide6.QtWidgets import (
    QColorDialog,
    QComboBox,
    QDockWidget,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QProgressBar,
    QSpinBox,
    QStyle,
    QToolBar,
    QToolButton,
)

from sheetanim.strokes import STYLE_NAMES
from sheetanim_gui.document_state import DRAWN_STYLE
from sheetanim_gui.icons import colour_swatch, icon
from sheetanim_gui.sheet_canvas import LAYERS

if TYPE_CHECKING:
    from sheetanim_gui.main_window import MainWindow
    from sheetanim_gui.window_files import FileActions

TOOL_LABELS = {"skeleton": ("Skeleton", "V", "Drag joints to fit the drawing"),
               "pen": ("Pen", "P", "Draw style strokes along the outline, or redraw a "
                                   "frame's strokes in the preview (tablet pressure)"),
               "detail": ("Detail", "D", "Draw details (pockets, glasses) on the sheet, or on "
                                         "a frame in the preview"),
               "eraser": ("Eraser", "E", "Erase strokes and colour"),
               "brush": ("Brush", "B", "Paint colour"),
               "fill": ("Fill", "F", "Fill an area enclosed by lines with colour"),
               "picker": ("Picker", "I", "Pick a colour from the sheet"),
               "pan": ("Hand", "H", "Pan the sheet (or hold Space, or drag with the middle "
                                    "button)")}
STYLE_LABELS = {DRAWN_STYLE: "My strokes", "long": "Long strokes", "short": "Short strokes",
                "sketchy": "Sketchy", "line_art": "Sheet line art"}
#: The timeline's keyboard commands: action name -> (menu text, keys).
TRANSPORT = {"play": ("&Play / Pause", ("Space", "Ctrl+Space")),
             "previous_frame": ("P&revious Frame", ("Left", ",")),
             "next_frame": ("&Next Frame", ("Right", ".")),
             "first_frame": ("&First Frame", ("Home",)),
             "last_frame": ("&Last Frame", ("End",))}
LAYER_LABELS = {"sheet": "Sheet", "colours": "Colours", "strokes": "Strokes",
                "details": "Details", "mesh": "Mesh outline", "skeleton": "Skeleton"}


class WindowLayout:
    """The window's controls: built into the window, then kept in step with its document.

    Parameters
    ----------
    window : MainWindow
        The window to build into (its canvas, preview, timeline and motion panel made).
    files : FileActions
        The window's file actions, which the File menu and toolbar trigger.
    """

    def __init__(self, window: MainWindow, files: FileActions) -> None:
        self.window = window
        self.doc, self.canvas, self.preview = window.doc, window.canvas, window.preview
        self.actions: dict[str, QAction] = {}
        self._build_actions(files)
        self._build_menus(files)
        self._build_toolbars()
        self._build_docks()
        self._build_status()

    # ------------------------------------------------------------------ building

    def _action(self, name: str, text: str, slot, shortcut=None, tip: str = "",
                icon_=None) -> QAction:
        action = QAction(text, self.window)
        if shortcut is not None:
            action.setShortcut(QKeySequence(shortcut))
        if tip:
            action.setStatusTip(tip)
            action.setToolTip(tip)
        if icon_ is not None:
            action.setIcon(icon_)
        action.triggered.connect(lambda checked=False: slot())
        self.actions[name] = action
        return action

    def _build_actions(self, files: FileActions) -> None:
        window = self.window
        std = window.style().standardIcon
        sp = QStyle.StandardPixmap
        self._action("new", "&New from Sheet Image(s)…", files.choose_new, QKeySequence.New,
                     "Start a project from a model sheet", std(sp.SP_FileIcon))
        self._action("open", "&Open Project…", files.choose_open, QKeySequence.Open,
                     "Open a NAME.sheetanim project folder", std(sp.SP_DialogOpenButton))
        self._action("save", "&Save", files.save, QKeySequence.Save, "Save the project",
                     std(sp.SP_DialogSaveButton))
        self._action("save_as", "Save &As…", files.choose_save_as, QKeySequence.SaveAs)
        self._action("motion", "Load &Motion (BVH)…", files.choose_motion, "Ctrl+M",
                     "Load a BVH motion to animate the character", icon("motion"))
        self._action("export", "&Export…", window.open_export, "Ctrl+E",
                     "Export frames as PNG, SVG, MP4, GIF or a sprite sheet", icon("export"))
        self._action("quit", "&Quit", window.close, QKeySequence.Quit)
        undo = self.doc.undo_stack.createUndoAction(window, "&Undo")
        undo.setShortcut(QKeySequence.Undo)
        undo.setIcon(icon("undo"))
        redo = self.doc.undo_stack.createRedoAction(window, "&Redo")
        redo.setShortcuts([QKeySequence.Redo, QKeySequence("Ctrl+Y")])
        redo.setIcon(icon("redo"))
        self.actions["undo"], self.actions["redo"] = undo, redo
        self._action("register", "&Register Mesh", window.register, "Ctrl+R",
                     "Fit the 3D template to the drawing (runs in the background)",
                     icon("register"))
        self._action("fit", "&Fit Sheet", self.canvas.fit_sheet, "Ctrl+0")
        self._action("zoom_in", "Zoom &In", lambda: self.canvas.scale(1.25, 1.25),
                     QKeySequence.ZoomIn)
        self._action("zoom_out", "Zoom &Out", lambda: self.canvas.scale(0.8, 0.8),
                     QKeySequence.ZoomOut)
        self._build_transport()
        self._action("sketch", "&Sketch Key Pose", self.preview.sketching.toggle, "Ctrl+K",
                     "Sketch a key pose as a stick figure over the preview")
        self._action("export_bvh", "Export Key Poses as &BVH…", window.key_poses.choose_bvh,
                     tip="Write the sketched key poses' motion as a BVH file")
        self._action("about", "&About sheetanim", window.show_about)
        self.tool_group = QActionGroup(window)
        for name, (label, key, tip) in TOOL_LABELS.items():
            action = self._action(f"tool_{name}", label, lambda n=name: self.set_tool(n),
                                  key, f"{tip} ({key})", icon(name))
            action.setCheckable(True)
            self.tool_group.addAction(action)
        self.actions["tool_skeleton"].setChecked(True)

    def _build_transport(self) -> None:
        timeline = self.window.timeline
        slots = {"play": timeline.toggle_play, "previous_frame": lambda: timeline.step(-1),
                 "next_frame": lambda: timeline.step(1), "first_frame": timeline.go_first,
                 "last_frame": timeline.go_last}
        for name, (text, keys) in TRANSPORT.items():
            action = self._action(name, text, slots[name])
            action.setShortcuts([QKeySequence(k) for k in keys])
            self.window.addAction(action)  # active wherever the window has focus
        # Held Space pans the sheet, so the sheet keeps it while it has focus.
        self._space_filter = _KeepSpace(self.canvas)
        self.canvas.installEventFilter(self._space_filter)

    def _build_menus(self, files: FileActions) -> None:
        bar = self.window.menuBar()
        file = bar.addMenu("&File")
        for name in ("new", "open"):
            file.addAction(self.actions[name])
        self.recent_menu = file.addMenu("Open &Recent")
        self.recent_menu.aboutToShow.connect(lambda: files.fill_recent(self.recent_menu))
        file.addSeparator()
        for name in ("save", "save_as"):
            file.addAction(self.actions[name])
        file.addSeparator()
        file.addAction(self.actions["motion"])
        file.addAction(self.actions["export"])
        file.addSeparator()
        file.addAction(self.actions["quit"])
        edit = bar.addMenu("&Edit")
        edit.addAction(self.actions["undo"])
        edit.addAction(self.actions["redo"])
        view = bar.addMenu("&View")
        for name in ("fit", "zoom_in", "zoom_out"):
            view.addAction(self.actions[name])
        self.view_menu = view
        character = bar.addMenu("&Character")
        character.addAction(self.actions["register"])
        tools = bar.addMenu("&Tools")
        for name in TOOL_LABELS:
            tools.addAction(self.actions[f"tool_{name}"])
        animation = bar.addMenu("&Animation")
        for name in TRANSPORT:
            animation.addAction(self.actions[name])
        animation.addSeparator()
        animation.addAction(self.actions["sketch"])
        animation.addAction(self.actions["export_bvh"])
        animation.addAction(self.actions["export"])
        bar.addMenu("&Help").addAction(self.actions["about"])

    def _build_toolbars(self) -> None:
        main = QToolBar("Main")
        main.setObjectName("mainToolbar")
        main.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextBesideIcon)
        main.setMovable(False)
        for name in ("new", "open", "save", None, "undo", "redo", None, "register", "motion",
                     "export"):
            if name is None:
                main.addSeparator()
            else:
                main.addAction(self.actions[name])
        for name in ("new", "open", "save", "undo", "redo"):
            main.widgetForAction(self.actions[name]).setToolButtonStyle(
                Qt.ToolButtonStyle.ToolButtonIconOnly)
        main.addSeparator()
        main.addWidget(QLabel(" Style "))
        self.style_box = QComboBox()
        for name in (DRAWN_STYLE, *STYLE_NAMES):
            self.style_box.addItem(STYLE_LABELS.get(name, name), name)
        self.style_box.setToolTip("Stroke style the preview and export draw frames with. "
                                  "My strokes: the strokes you drew over the sheet, or "
                                  "until you draw some the sheet's own lines (where they "
                                  "outline the figure), else long strokes")
        self.style_box.activated.connect(
            lambda i: self.doc.set_style(self.style_box.itemData(i)) if self.doc.is_open
            else None)
        main.addWidget(self.style_box)
        main.addSeparator()
        self.colour_button = QToolButton()
        self.colour_button.setToolTip("Paint colour (click to choose)")
        self.colour_button.clicked.connect(self._choose_colour)
        self.colour_button.setIcon(colour_swatch(self.canvas.paint_colour))
        main.addWidget(self.colour_button)
        main.addWidget(QLabel(" Pen "))
        self.pen_width = QSpinBox()
        self.pen_width.setRange(1, 40)
        self.pen_width.setValue(int(self.canvas.pen_width))
        self.pen_width.setSuffix(" px")
        self.pen_width.valueChanged.connect(self._pen_width)
        main.addWidget(self.pen_width)
        main.addWidget(QLabel(" Brush "))
        self.brush_size = QSpinBox()
        self.brush_size.setRange(1, 200)
        self.brush_size.setValue(int(2 * self.canvas.brush_radius))
        self.brush_size.setSuffix(" px")
        self.brush_size.valueChanged.connect(self._brush_size)
        main.addWidget(self.brush_size)
        self.window.addToolBar(Qt.ToolBarArea.TopToolBarArea, main)
        tools = QToolBar("Tools")
        tools.setObjectName("toolsToolbar")
        tools.setMovable(False)
        tools.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextUnderIcon)
        for name in TOOL_LABELS:
            tools.addAction(self.actions[f"tool_{name}"])
        self.window.addToolBar(Qt.ToolBarArea.LeftToolBarArea, tools)

    def _build_docks(self) -> None:
        self.layer_list = QListWidget()
        for name in reversed(LAYERS):  # top layer first, as drawing programs list them
            item = QListWidgetItem(LAYER_LABELS[name])
            item.setData(Qt.ItemDataRole.UserRole, name)
            item.setFlags(item.flags() | Qt.ItemFlag.ItemIsUserCheckable)
            item.setCheckState(Qt.CheckState.Checked)
            self.layer_list.addItem(item)
        self.layer_list.itemChanged.connect(
            lambda item: self.canvas.set_layer_visible(
                item.data(Qt.ItemDataRole.UserRole),
                item.checkState() == Qt.CheckState.Checked))
        # As tall as its rows: the Motion dock below takes the rest of the column.
        rows = self.layer_list.sizeHintForRow(0) * self.layer_list.count()
        self.layer_list.setFixedHeight(rows + 2 * self.layer_list.frameWidth() + 4)
        right, bottom = (Qt.DockWidgetArea.RightDockWidgetArea,
                         Qt.DockWidgetArea.BottomDockWidgetArea)
        for title, widget, area in (("Layers", self.layer_list, right),
                                    ("Motion", self.window.motion_panel, right),
                                    ("Key Poses", self.window.key_poses, right),
                                    ("Timeline", self.window.timeline, bottom)):
            dock = QDockWidget(title, self.window)
            dock.setObjectName(f"{title.lower().replace(' ', '_')}Dock")
            dock.setWidget(widget)
            dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable
                             | QDockWidget.DockWidgetFeature.DockWidgetClosable)
            self.window.addDockWidget(area, dock)
            self.view_menu.addAction(dock.toggleViewAction())

    def _build_status(self) -> None:
        self.busy = QProgressBar()
        self.busy.setRange(0, 0)
        self.busy.setMaximumWidth(120)
        self.busy.hide()
        self.busy_label = QLabel()
        self.iou_label = QLabel("Not registered")
        status = self.window.statusBar()
        status.addPermanentWidget(self.busy_label)
        status.addPermanentWidget(self.busy)
        status.addPermanentWidget(self.iou_label)
        status.showMessage("Open a model sheet to begin (File > New from Sheet Image)")

    # ------------------------------------------------------------------ showing state

    def show_busy(self, what: str) -> None:
        """Show that ``what`` runs in the background."""
        self.busy_label.setText(what + "…")
        self.busy.show()

    def show_idle(self) -> None:
        """Show that nothing runs in the background."""
        self.busy.hide()
        self.busy_label.setText("")

    def show_iou(self, registration) -> None:
        """Show the registration's IoU per view (or that there is none)."""
        if registration is None:
            self.iou_label.setText("Not registered")
        else:
            self.iou_label.setText("IoU " + "  ".join(
                f"{v} {i:.3f}" for v, i in registration.iou().items()))

    def show_style(self, name: str) -> None:
        """Show ``name`` as the current stroke style."""
        index = self.style_box.findData(name)
        if index >= 0:
            self.style_box.setCurrentIndex(index)

    def set_tool(self, name: str) -> None:
        """Make ``name`` the current tool on the sheet and the preview."""
        self.canvas.tool = name
        self.preview.set_tool(name)
        self.actions[f"tool_{name}"].setChecked(True)
        self.window.statusBar().showMessage(TOOL_LABELS[name][2], 4000)

    def set_paint_colour(self, colour: QColor) -> None:
        """Paint with ``colour`` from now on."""
        self.canvas.paint_colour = QColor(colour)
        self.colour_button.setIcon(colour_swatch(colour))

    def _choose_colour(self) -> None:
        colour = QColorDialog.getColor(self.canvas.paint_colour, self.window, "Paint colour")
        if colour.isValid():
            self.set_paint_colour(colour)

    def _pen_width(self, value: int) -> None:
        self.canvas.pen_width = float(value)
        self.preview.display.pen_width = float(value)

    def _brush_size(self, value: int) -> None:
        self.canvas.brush_radius = value / 2.0
        self.canvas.eraser_radius = max(value / 2.0, 4.0)



class _KeepSpace(QObject):
    """Lets its widget take the Space key before the window's Play shortcut does."""

    def eventFilter(self, watched, event) -> bool:
        """Accept the shortcut check of a Space press: the key then goes to the widget."""
        if event.type() == QEvent.Type.ShortcutOverride and event.key() == Qt.Key.Key_Space:
            event.accept()
            return True
        return False
