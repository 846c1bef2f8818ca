"""The main window: menus, toolbars, the sheet canvas beside the preview, the Layers and
Motion panels, the timeline and the status bar. Every error ends in a dialog."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QSettings, Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QColor, QKeySequence
from PySide6.QtWidgets import (
    QColorDialog,
    QComboBox,
    QDockWidget,
    QFileDialog,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QMainWindow,
    QMessageBox,
    QProgressBar,
    QSpinBox,
    QSplitter,
    QStyle,
    QToolBar,
    QToolButton,
)

from sheetanim.errors import InputError, SheetanimError
from sheetanim.stroke_styles import STYLE_NAMES
from sheetanim_gui.document import DRAWN_STYLE, Document, new_project, read_sheets
from sheetanim_gui.export import ExportSource, sheet_views_only
from sheetanim_gui.export_dialog import ExportDialog
from sheetanim_gui.icons import colour_swatch, icon
from sheetanim_gui.jobs import Job, error_message
from sheetanim_gui.motion_panel import MotionPanel
from sheetanim_gui.new_project_dialog import NewProjectDialog
from sheetanim_gui.preview import PreviewPanel
from sheetanim_gui.recovery import AUTOSAVE_SECONDS, Recovery, RecoveryEntry
from sheetanim_gui.sheet_canvas import LAYERS, SheetCanvas
from sheetanim_gui.timeline import Timeline

TOOL_LABELS = {"skeleton": ("Skeleton", "V", "Drag joints to fit the drawing"),
               "pen": ("Pen", "P", "Draw style strokes along the outline (tablet pressure)"),
               "detail": ("Detail", "D", "Draw details inside the figure (pockets, glasses)"),
               "eraser": ("Eraser", "E", "Erase strokes and colour"),
               "brush": ("Brush", "B", "Paint colour"),
               "fill": ("Fill", "F", "Fill an area enclosed by lines with colour"),
               "picker": ("Picker", "I", "Pick a colour from the sheet"),
               "pan": ("Hand", "H", "Pan the sheet (or hold Space, or drag with the middle "
                                    "button)")}
STYLE_LABELS = {DRAWN_STYLE: "My strokes", "long": "Long strokes", "short": "Short strokes",
                "sketchy": "Sketchy", "line_art": "Sheet line art"}
LAYER_LABELS = {"sheet": "Sheet", "colours": "Colours", "strokes": "Strokes",
                "details": "Details", "mesh": "Mesh outline", "skeleton": "Skeleton"}
MAX_RECENT = 8


class MainWindow(QMainWindow):
    """The application window around one :class:`Document`."""

    def __init__(self, settings: QSettings | None = None, recovery: Recovery | None = None,
                 autosave_seconds: float = AUTOSAVE_SECONDS) -> None:
        super().__init__()
        self.settings = settings or QSettings("sheetanim", "sheetanim-gui")
        self.recovery = recovery or Recovery()
        self.doc = Document(self)
        self.jobs: set[Job] = set()
        self.last_error: tuple[str, str] | None = None
        self._dialogs: list = []
        self._revision = 0
        self._autosaved_revision = 0
        self._recovered = False
        self._recovered_entry: RecoveryEntry | None = None
        self.export_dialog: ExportDialog | None = None
        self.setWindowTitle("sheetanim")
        self.setAcceptDrops(True)
        self.resize(1440, 900)

        self.canvas = SheetCanvas(self.doc)
        self.preview = PreviewPanel(self.doc)
        split = QSplitter(Qt.Orientation.Horizontal)
        split.addWidget(self.canvas)
        split.addWidget(self.preview)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 2)
        split.setSizes([860, 460])
        self.setCentralWidget(split)
        self.motion_panel = MotionPanel(self.doc)
        self.motion_panel.loadRequested.connect(self.choose_motion)
        self.motion_panel.error.connect(self.show_error)
        self.timeline = Timeline(self.doc)
        self._build_actions()
        self._build_menus()
        self._build_toolbars()
        self._build_docks()
        self._build_status()

        self.canvas.status.connect(lambda text: self.statusBar().showMessage(text, 3000))
        self.canvas.colourPicked.connect(self.set_paint_colour)
        self.doc.undo_stack.cleanChanged.connect(self._update_title)
        self.doc.undo_stack.indexChanged.connect(self._changed)
        self.doc.pathChanged.connect(self._update_title)
        self.doc.projectChanged.connect(self._project_opened)
        self.doc.registrationChanged.connect(self._show_iou)
        self.doc.styleChanged.connect(self._show_style)
        self.autosave_timer = QTimer(self)
        self.autosave_timer.timeout.connect(self.autosave)
        self.autosave_timer.start(int(autosave_seconds * 1000))
        self._project_opened()

    # ------------------------------------------------------------------ building

    def _action(self, name: str, text: str, slot, shortcut=None, tip: str = "",
                icon_=None) -> QAction:
        action = QAction(text, self)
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

    def _build_actions(self) -> None:
        self.actions: dict[str, QAction] = {}
        std = self.style().standardIcon
        sp = QStyle.StandardPixmap
        self._action("new", "&New from Sheet Image(s)…", self.choose_new, QKeySequence.New,
                     "Start a project from a model sheet", std(sp.SP_FileIcon))
        self._action("open", "&Open Project…", self.choose_open, QKeySequence.Open,
                     "Open a NAME.sheetanim project folder", std(sp.SP_DialogOpenButton))
        self._action("save", "&Save", self.save, QKeySequence.Save, "Save the project",
                     std(sp.SP_DialogSaveButton))
        self._action("save_as", "Save &As…", self.choose_save_as, QKeySequence.SaveAs)
        self._action("motion", "Load &Motion (BVH)…", self.choose_motion, "Ctrl+M",
                     "Load a BVH motion to animate the character", icon("motion"))
        self._action("export", "&Export…", self.open_export, "Ctrl+E",
                     "Export frames as PNG, SVG, MP4, GIF or a sprite sheet", icon("export"))
        self._action("quit", "&Quit", self.close, QKeySequence.Quit)
        undo = self.doc.undo_stack.createUndoAction(self, "&Undo")
        undo.setShortcut(QKeySequence.Undo)
        undo.setIcon(std(sp.SP_ArrowBack))
        redo = self.doc.undo_stack.createRedoAction(self, "&Redo")
        redo.setShortcuts([QKeySequence.Redo, QKeySequence("Ctrl+Y")])
        redo.setIcon(std(sp.SP_ArrowForward))
        self.actions["undo"], self.actions["redo"] = undo, redo
        self._action("register", "&Register Mesh", self.register, "Ctrl+R",
                     "Fit the 3D template to the drawing (runs in the background)",
                     icon("register"))
        self._action("fit", "&Fit Sheet", self.canvas.fit_sheet, "Ctrl+0")
        self._action("zoom_in", "Zoom &In", lambda: self.canvas.scale(1.25, 1.25),
                     QKeySequence.ZoomIn)
        self._action("zoom_out", "Zoom &Out", lambda: self.canvas.scale(0.8, 0.8),
                     QKeySequence.ZoomOut)
        self._action("play", "&Play / Pause", self.timeline.play.toggle, "Ctrl+Space")
        self._action("about", "&About sheetanim", self._about)
        self.tool_group = QActionGroup(self)
        for name, (label, key, tip) in TOOL_LABELS.items():
            action = self._action(f"tool_{name}", label, lambda n=name: self.set_tool(n),
                                  key, f"{tip} ({key})", icon(name))
            action.setCheckable(True)
            self.tool_group.addAction(action)
        self.actions["tool_skeleton"].setChecked(True)

    def _build_menus(self) -> None:
        bar = self.menuBar()
        file = bar.addMenu("&File")
        for name in ("new", "open"):
            file.addAction(self.actions[name])
        self.recent_menu = file.addMenu("Open &Recent")
        self.recent_menu.aboutToShow.connect(self._fill_recent)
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
        animation.addAction(self.actions["play"])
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
        self.style_box.setToolTip("Stroke style the preview and export draw frames with")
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
        self.pen_width.valueChanged.connect(lambda v: setattr(self.canvas, "pen_width", float(v)))
        main.addWidget(self.pen_width)
        main.addWidget(QLabel(" Brush "))
        self.brush_size = QSpinBox()
        self.brush_size.setRange(1, 200)
        self.brush_size.setValue(int(2 * self.canvas.brush_radius))
        self.brush_size.setSuffix(" px")
        self.brush_size.valueChanged.connect(self._brush_size)
        main.addWidget(self.brush_size)
        self.addToolBar(Qt.ToolBarArea.TopToolBarArea, main)
        tools = QToolBar("Tools")
        tools.setObjectName("toolsToolbar")
        tools.setMovable(False)
        tools.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextUnderIcon)
        for name in TOOL_LABELS:
            tools.addAction(self.actions[f"tool_{name}"])
        self.addToolBar(Qt.ToolBarArea.LeftToolBarArea, tools)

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
        self.layer_list.setMaximumHeight(170)
        right, bottom = (Qt.DockWidgetArea.RightDockWidgetArea,
                         Qt.DockWidgetArea.BottomDockWidgetArea)
        for title, widget, area in (("Layers", self.layer_list, right),
                                    ("Motion", self.motion_panel, right),
                                    ("Timeline", self.timeline, bottom)):
            dock = QDockWidget(title, self)
            dock.setObjectName(f"{title.lower()}Dock")
            dock.setWidget(widget)
            dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable
                             | QDockWidget.DockWidgetFeature.DockWidgetClosable)
            self.addDockWidget(area, dock)
            self.view_menu.addAction(dock.toggleViewAction())

    def _build_status(self) -> None:
        self.busy = QProgressBar()
        self.busy.setRange(0, 0)
        self.busy.setMaximumWidth(120)
        self.busy.hide()
        self.busy_label = QLabel()
        self.iou_label = QLabel("Not registered")
        self.statusBar().addPermanentWidget(self.busy_label)
        self.statusBar().addPermanentWidget(self.busy)
        self.statusBar().addPermanentWidget(self.iou_label)
        self.statusBar().showMessage("Open a model sheet to begin (File > New from Sheet Image)")

    # ------------------------------------------------------------------ state display

    def _changed(self, _index: int) -> None:
        self._revision += 1

    def _update_title(self, *_) -> None:
        name = "untitled" if not self.doc.is_open else (
            self.doc.path.name if self.doc.path else f"{self.doc.project.name} (unsaved)")
        self.setWindowTitle(f"{name}[*] — sheetanim")
        self.setWindowModified(self.is_modified)

    @property
    def is_modified(self) -> bool:
        return self.doc.is_open and (self.doc.modified or self._recovered)

    def _project_opened(self) -> None:
        has = self.doc.is_open
        for name in ("save", "save_as", "register", "motion", "export"):
            self.actions[name].setEnabled(has)
        self._show_style(self.doc.style)
        self._show_iou()
        self._update_title()
        reg = self.doc.registration
        if reg is not None and reg.outlines is None:
            views = dict(self.doc.project.views)
            from sheetanim_gui.mesh_outline import outline_registration

            self.run_job("Outlining the mesh", lambda c: outline_registration(reg, views),
                         self._outlines_ready(reg))

    def _outlines_ready(self, reg):
        def done(outlines) -> None:
            if self.doc.registration is reg:
                self.doc.set_outlines(outlines)
        return done

    def _show_iou(self) -> None:
        reg = self.doc.registration
        if reg is None:
            self.iou_label.setText("Not registered")
        else:
            self.iou_label.setText("IoU " + "  ".join(f"{v} {i:.3f}"
                                                      for v, i in reg.iou().items()))

    def _show_style(self, name: str) -> None:
        index = self.style_box.findData(name)
        if index >= 0:
            self.style_box.setCurrentIndex(index)

    def set_tool(self, name: str) -> None:
        self.canvas.tool = name
        self.actions[f"tool_{name}"].setChecked(True)
        self.statusBar().showMessage(TOOL_LABELS[name][2], 4000)

    def set_paint_colour(self, colour: QColor) -> None:
        self.canvas.paint_colour = QColor(colour)
        self.colour_button.setIcon(colour_swatch(colour))

    def _choose_colour(self) -> None:
        colour = QColorDialog.getColor(self.canvas.paint_colour, self, "Paint colour")
        if colour.isValid():
            self.set_paint_colour(colour)

    def _brush_size(self, value: int) -> None:
        self.canvas.brush_radius = value / 2.0
        self.canvas.eraser_radius = max(value / 2.0, 4.0)

    # ------------------------------------------------------------------ errors and jobs

    def show_error(self, title: str, message: str) -> None:
        """A window-modal error dialog (never blocks the event loop)."""
        self.last_error = (title, message)
        box = QMessageBox(QMessageBox.Icon.Warning, title, message,
                          QMessageBox.StandardButton.Ok, self)
        box.setWindowModality(Qt.WindowModality.WindowModal)
        box.finished.connect(lambda _: self._dialogs.remove(box))
        self._dialogs.append(box)
        box.open()

    def guarded(self, title: str, action) -> bool:
        """Run ``action()``; a failure becomes an error dialog. True when it succeeded."""
        try:
            action()
        except Exception as error:  # every error is a dialog, never a closed window
            self.show_error(title, error_message(error))
            return False
        return True

    def run_job(self, what: str, function, done, failed_title: str | None = None) -> Job:
        """Run ``function(control)`` in the background; ``done(result)`` on this thread."""
        job = Job(function)
        self.jobs.add(job)
        self._busy(what)

        def finish(result) -> None:
            self._end(job)
            self.guarded(failed_title or f"{what} failed", lambda: done(result))

        def fail(message: str) -> None:
            self._end(job)
            self.show_error(failed_title or f"{what} failed", message)

        job.signals.finished.connect(finish)
        job.signals.failed.connect(fail)
        job.signals.cancelled.connect(lambda: self._end(job))
        return job.start()

    def _busy(self, what: str) -> None:
        self.busy_label.setText(what + "…")
        self.busy.show()

    def _end(self, job: Job) -> None:
        self.jobs.discard(job)
        if not self.jobs:
            self.busy.hide()
            self.busy_label.setText("")

    # ------------------------------------------------------------------ files

    def choose_new(self) -> None:
        if not self._may_discard():
            return
        dialog = NewProjectDialog(self)
        if dialog.exec():
            front, side, joints = dialog.paths()
            self.new_from_sheet(front, side, joints)

    def new_from_sheet(self, front, side=None, joints=None) -> Job:
        """Trace a model sheet into a new, unsaved project (in the background)."""
        def work(control):
            project = new_project(front, side, joints)
            return project, read_sheets(project)

        def done(result) -> None:
            project, sheets = result
            self._open_document(project, None, sheets)
            self.statusBar().showMessage(
                f"Traced {len(project.views)} view(s) from {Path(front).name}; drag the joints "
                "to fit the drawing, then Register", 8000)

        return self.run_job("Tracing the sheet", work, done, "Cannot open the sheet")

    def choose_open(self) -> None:
        if not self._may_discard():
            return
        folder = QFileDialog.getExistingDirectory(self, "Open project (NAME.sheetanim)")
        if folder:
            self.open_project(folder)

    def open_project(self, folder) -> Job:
        """Open a project folder (read in the background)."""
        from sheetanim.io.project_file import load_project

        def work(control):
            project = load_project(folder)
            return project, read_sheets(project)

        def done(result) -> None:
            self._open_document(result[0], Path(folder), result[1])
            self._add_recent(Path(folder))

        return self.run_job("Opening the project", work, done, "Cannot open the project")

    def _forget_recovered(self) -> None:
        self._recovered = False
        if self._recovered_entry is not None:
            self.recovery.forget(self._recovered_entry)
            self._recovered_entry = None

    def _open_document(self, project, path, sheets) -> None:
        self.recovery.discard()
        self._forget_recovered()
        self.doc.set_project(project, path, sheets)
        self._revision = self._autosaved_revision = 0

    def save(self) -> bool:
        if not self.doc.is_open:
            return False
        if self.doc.path is None:
            return self.choose_save_as()
        return self.save_as(self.doc.path)

    def choose_save_as(self) -> bool:
        if not self.doc.is_open:
            return False
        start = str(self.doc.path or Path.cwd() / f"{self.doc.project.name}.sheetanim")
        path, _ = QFileDialog.getSaveFileName(self, "Save project as", start,
                                              "sheetanim project (*.sheetanim)")
        return bool(path) and self.save_as(path)

    def save_as(self, path) -> bool:
        """Save into the project folder ``path``; errors are dialogs. True when saved."""
        saved = []
        if self.guarded("Cannot save the project", lambda: saved.append(self.doc.save(path))):
            self._forget_recovered()
            self.recovery.discard()
            self._autosaved_revision = self._revision
            self._add_recent(saved[0])
            self._update_title()
            self.statusBar().showMessage(f"Saved {saved[0]}", 5000)
            return True
        return False

    def _add_recent(self, path: Path) -> None:
        recent = [str(path)] + [p for p in self.recent() if p != str(path)]
        self.settings.setValue("recent", recent[:MAX_RECENT])

    def recent(self) -> list[str]:
        value = self.settings.value("recent", [])
        return [value] if isinstance(value, str) else list(value or [])

    def _fill_recent(self) -> None:
        self.recent_menu.clear()
        for path in self.recent():
            self.recent_menu.addAction(Path(path).name,
                                       lambda p=path: self._may_discard() and
                                       self.open_project(p)).setToolTip(path)
        if not self.recent():
            self.recent_menu.addAction("No recent projects").setEnabled(False)

    def choose_motion(self) -> None:
        if not self.doc.is_open:
            return
        path, _ = QFileDialog.getOpenFileName(self, "Load motion", str(Path.cwd()),
                                              "BVH motion (*.bvh)")
        if path:
            self.load_motion(path)

    def load_motion(self, path) -> bool:
        """Load a BVH motion (undoable); errors are dialogs."""
        from sheetanim.io.bvh import read_bvh

        if not self.doc.is_open:
            self.show_error("No project", "Open a model sheet before loading a motion.")
            return False
        ok = self.guarded("Cannot use this motion",
                          lambda: self.doc.load_motion(path, read_bvh(path)))
        if ok:
            self.statusBar().showMessage(f"Loaded {Path(path).name}: "
                                         f"{self.doc.frame_count()} frames", 5000)
        return ok

    # ------------------------------------------------------------------ character, export

    def register(self) -> Job | None:
        """Register the template to the sheet in the background; shows the outline and IoU."""
        if not self.doc.is_open:
            return None
        from sheetanim_gui.mesh_outline import register_views

        views, joints = dict(self.doc.project.views), dict(self.doc.joints)
        self.actions["register"].setEnabled(False)

        def done(state) -> None:
            self.actions["register"].setEnabled(True)
            self.doc.set_registration(state)
            self.statusBar().showMessage(
                f"Registered in {state.record.get('seconds', 0):.1f} s", 6000)

        job = self.run_job("Registering", lambda c: register_views(views, joints), done,
                           "Registration failed")
        job.signals.failed.connect(lambda _: self.actions["register"].setEnabled(True))
        return job

    def export_source(self) -> ExportSource:
        """The document's state for an export: a snapshot, the corrected motion and the sheet
        with its painted colours."""
        from sheetanim_gui.colour_layer import painted_sheet

        doc = self.doc
        project, motion = doc.snapshot(), doc.motion()
        if motion is None:
            raise InputError("no motion is loaded: File > Load Motion", argument="motion")
        sheet = doc.sheet_of("front")
        if len(doc.sheets) > 1:
            project = sheet_views_only(project, sheet.views)
        return ExportSource(project, motion, painted_sheet(sheet.pixels, doc.colours[sheet.key]),
                            doc.style)

    def open_export(self) -> ExportDialog | None:
        scene = self.preview.scene()
        if scene is None:
            self.show_error("Nothing to export", "Load a motion first (File > Load Motion).")
            return None
        if self.doc.registration is None:
            self.show_error("Register the character first",
                            "Exported frames draw the registered mesh with the sheet's colours "
                            "and details: choose Character > Register Mesh (Ctrl+R), then "
                            "export.")
            return None
        folder = (self.doc.path.parent if self.doc.path else Path.cwd()) / \
            f"{self.doc.project.name}_frames"
        dialog = ExportDialog(self.export_source, scene.motion.frames, scene.motion.fps,
                              folder, float(self.preview.azimuth.value()),
                              self.preview.styled.isChecked(), self)
        dialog.error.connect(self.show_error)
        dialog.exported.connect(lambda files: self.statusBar().showMessage(
            f"Exported {len(files)} files to {dialog.settings().folder}", 8000))
        self.export_dialog = dialog
        dialog.open()
        return dialog

    # ------------------------------------------------------------------ autosave, recovery

    def autosave(self) -> Job | None:
        """Write the recovery copy in the background if anything changed since the last."""
        if not self.doc.is_open or self._revision == self._autosaved_revision \
                or not self.is_modified:
            return None
        try:
            project = self.doc.snapshot()
        except SheetanimError as error:
            self.statusBar().showMessage(f"Autosave skipped: {error}", 5000)
            return None
        revision, path, recovery = self._revision, self.doc.path, self.recovery

        def done(_) -> None:
            self._autosaved_revision = revision
            self.statusBar().showMessage("Autosaved", 2000)

        return self.run_job("Autosaving", lambda c: recovery.save(project, path), done,
                            "Autosave failed")

    def offer_recovery(self, ask=None) -> bool:
        """Offer autosaves left by a crash; ``ask(entry) -> bool`` (default a dialog)."""
        for entry in self.recovery.pending():
            answer = (ask or self._ask_recover)(entry)
            if answer:
                return self.recover(entry)
            self.recovery.forget(entry)
        return False

    def _ask_recover(self, entry: RecoveryEntry) -> bool:
        reply = QMessageBox.question(
            self, "Recover unsaved work?",
            f"sheetanim did not close properly last time. Recover {entry.describe()}?",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No)
        return reply == QMessageBox.StandardButton.Yes

    def recover(self, entry: RecoveryEntry) -> bool:
        """Open an autosave as the document (unsaved, pointing at its original folder)."""
        result = []
        if not self.guarded("Cannot recover the autosave",
                            lambda: result.append(self.recovery.load(entry))):
            return False
        project = result[0]
        self.guarded("Cannot recover the autosave",
                     lambda: self.doc.set_project(project, entry.project))
        # The recovered project's images live in the autosave: it goes once this is saved.
        self._recovered_entry = entry
        self._recovered = True
        self._revision, self._autosaved_revision = 1, 0
        self._update_title()
        self.statusBar().showMessage(f"Recovered {entry.describe()}: save it to keep it", 8000)
        return True

    # ------------------------------------------------------------------ closing, dropping

    def ask_unsaved(self) -> str:
        """'save', 'discard' or 'cancel' for unsaved changes (a dialog)."""
        reply = QMessageBox.question(
            self, "Unsaved changes", f"Save the changes to {self.doc.project.name}?",
            QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel)
        return {QMessageBox.StandardButton.Save: "save",
                QMessageBox.StandardButton.Discard: "discard"}.get(reply, "cancel")

    def _may_discard(self) -> bool:
        if not self.is_modified:
            return True
        choice = self.ask_unsaved()
        return choice == "discard" or (choice == "save" and self.save())

    def closeEvent(self, event) -> None:
        if not self._may_discard():
            event.ignore()
            return
        self.autosave_timer.stop()
        self.preview.shutdown()
        self.recovery.discard()
        self._forget_recovered()
        event.accept()

    def dragEnterEvent(self, event) -> None:
        if any(_dropped_kind(u.toLocalFile()) for u in event.mimeData().urls()):
            event.acceptProposedAction()

    def dropEvent(self, event) -> None:
        for url in event.mimeData().urls():
            path = url.toLocalFile()
            kind = _dropped_kind(path)
            if kind == "bvh":
                self.load_motion(path)
            elif kind == "project" and self._may_discard():
                self.open_project(path)
            elif kind == "image" and self._may_discard():
                self.new_from_sheet(path)
            else:
                continue
            event.acceptProposedAction()
            return

    def _about(self) -> None:
        QMessageBox.about(self, "About sheetanim",
                          "<b>sheetanim</b><br>Turn a character model sheet and a motion into "
                          "hand-drawn 2D animation.")


def _dropped_kind(path: str) -> str | None:
    suffix = Path(path).suffix.lower()
    if suffix == ".bvh":
        return "bvh"
    if suffix == ".sheetanim":
        return "project"
    if suffix in (".png", ".jpg", ".jpeg"):
        return "image"
    return None
