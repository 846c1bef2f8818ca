"""The animation preview panel: the frame, its camera controls and the stroke toggle.

Frames are drawn off the GUI thread (:mod:`sheetanim_gui.preview_rendering`): a quick draft of
the requested frame first (caption "drafting strokes…"), its styled frame after ("strokes");
scrubbing fast never queues stale frames.

With the pen or the detail tool, strokes drawn over the preview are drawn over the generated
frame: the pen redraws the lines of the bones it runs along at that frame, the detail pen adds
a detail that from then on shows in every frame (:mod:`sheetanim.animation._redraws`). They are
bound to the frame's posed mesh, the same for its draft and styled frames.
"""

from __future__ import annotations

import time

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

from sheetanim.strokes import Stroke
from sheetanim_gui.document import Document
from sheetanim_gui.frame_display import DETAIL_INK, PEN_INK, FrameDisplay
from sheetanim_gui.frame_preview import (
    FrameView,
    PreviewScene,
    StyleSpec,
    frame_camera,
    frame_vertices,
)
from sheetanim_gui.jobs import error_message
from sheetanim_gui.preview_rendering import PreviewRenderer, PreviewRequest, PreviewResult
from sheetanim_gui.qt_images import qimage


class PreviewPanel(QWidget):
    """The preview with its camera controls (front, side, orbit) and the stroke toggle."""

    shown = Signal(object)  # PreviewResult, once displayed
    status = Signal(str)
    error = Signal(str, str)  # title, message

    def __init__(self, doc: Document, parent=None) -> None:
        super().__init__(parent)
        self.doc = doc
        self.size_px = 512
        self.latencies: list[float] = []
        self._serial = 0
        self._scene: PreviewScene | None = None
        self._style: StyleSpec | None = None
        self._source = None
        self._pending_since: int | None = None
        self._shown = (0, False, False)  # (request serial, styled, draft) on screen
        self.binding = 0  # strokes drawn over frames still being bound to the mesh
        self.renderer = PreviewRenderer(self)
        self.renderer.frameReady.connect(self._show)
        self.renderer.failed.connect(self._failed)
        self.renderer.strokes.failed.connect(self._strokes_failed)
        self.renderer.taskDone.connect(self._task_done)
        self.renderer.start()

        self.display = FrameDisplay()
        self.display.orbit.connect(lambda d: self.set_azimuth(self.azimuth.value() + d))
        title = QLabel("Preview")
        title.setObjectName("panelTitle")
        self.front = QPushButton("Front")
        self.side = QPushButton("Side")
        self.front.clicked.connect(lambda: self.set_azimuth(0))
        self.side.clicked.connect(lambda: self.set_azimuth(90))
        self.azimuth = QSlider(Qt.Orientation.Horizontal)
        self.azimuth.setRange(-180, 180)
        self.azimuth.setValue(30)
        self.azimuth.setToolTip("Orbit: camera azimuth (or drag the preview)")
        self.azimuth.valueChanged.connect(lambda _: self.refresh())
        self.angle = QLabel("30°")
        self.angle.setMinimumWidth(36)
        self.styled = QCheckBox("Draw with strokes")
        self.styled.setChecked(True)
        self.styled.setToolTip("Draw each frame with the chosen stroke style (a quick draft "
                               "in plain lines shows first)")
        self.styled.toggled.connect(lambda _: self.refresh())
        self.correct = QPushButton("Correct Pose")
        self.correct.setCheckable(True)
        self.correct.setToolTip("Drag a joint of this frame to correct the pose from this "
                                "frame on (undo with Ctrl+Z)")
        self.correct.toggled.connect(self._correcting)
        self.display.jointMoved.connect(self.correct_joint)
        self.display.strokeDrawn.connect(self.draw_on_frame)
        self.clear_redraws = QPushButton("Clear Redraws")
        self.clear_redraws.setToolTip("Give this frame its generated strokes back")
        self.clear_redraws.clicked.connect(lambda: self.doc.clear_frame_redraws(self.doc.frame))
        self.clear_redraws.setEnabled(False)
        self.sketching = QPushButton("Sketch Pose")
        self.sketching.setCheckable(True)
        self.sketching.setToolTip("Sketch a key pose as a stick figure over this frame "
                                  "(Key Poses panel)")
        self.sketching.toggled.connect(self.show_stage)
        self.sketching.setEnabled(False)
        self.stage: QWidget | None = None
        self.stack = QStackedWidget()
        self.stack.addWidget(self.display)
        controls = QHBoxLayout()
        for w in (self.front, self.side):
            controls.addWidget(w)
        controls.addWidget(QLabel("Orbit"))
        controls.addWidget(self.azimuth, 1)
        controls.addWidget(self.angle)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(6, 6, 6, 6)
        layout.addWidget(title)
        layout.addWidget(self.stack, 1)
        layout.addLayout(controls)
        options = QHBoxLayout()
        options.addWidget(self.styled)
        options.addStretch(1)
        options.addWidget(self.sketching)
        options.addWidget(self.clear_redraws)
        options.addWidget(self.correct)
        layout.addLayout(options)

        for signal in (doc.projectChanged, doc.motionChanged, doc.registrationChanged):
            signal.connect(self._scene_changed)
        doc.styleChanged.connect(lambda _: self._style_changed())
        doc.strokesChanged.connect(lambda layer, view: self._style_changed())
        doc.coloursChanged.connect(lambda key, box: self._source_changed())
        doc.frameDrawingsChanged.connect(self._source_changed)
        doc.frameChanged.connect(lambda _: self.refresh())
        doc.editsChanged.connect(self._motion_changed)

    def add_stage(self, stage: QWidget) -> None:
        """Host the stick-figure ``stage``, shown over the frame while sketching."""
        self.stage = stage
        self.stack.addWidget(stage)
        self.sketching.setEnabled(True)

    def show_stage(self, on: bool) -> None:
        """Show the stick-figure stage over the current frame (or the frame again)."""
        if self.stage is None:
            return
        self.sketching.setChecked(on)
        self.stage.background = self.display.image
        self.stack.setCurrentWidget(self.stage if on else self.display)

    def set_azimuth(self, degrees: float) -> None:
        """Turn the preview camera to ``degrees`` (wrapped to -180..180)."""
        wrapped = (degrees + 180.0) % 360.0 - 180.0
        self.azimuth.setValue(int(round(wrapped)))

    def frame_view(self) -> FrameView:
        """The preview's viewpoint and size."""
        return FrameView(float(self.azimuth.value()), 5.0, self.size_px)

    def scene(self) -> PreviewScene | None:
        """The mesh and motion to preview, or None before a motion is loaded."""
        if self._scene is None and self.doc.is_open and self.doc.has_motion:
            self._scene = PreviewScene(self.doc.mesh(), self.doc.motion())
        return self._scene

    def style_spec(self) -> StyleSpec | None:
        """The stroke style captured on the front view, or None without a project."""
        if self._style is None and self.doc.is_open:
            front = self.doc.project.views["front"]
            sheet = self.doc.sheet_of("front")
            x0, y0, x1, y1 = (int(v) for v in front.box)
            self._style = StyleSpec(self.doc.style,
                                    tuple(self.doc.view_strokes("strokes", "front")),
                                    front.contour, (x0, y0, x1, y1), sheet.pixels)
        return self._style

    def source(self):
        """What a registered document's frames are drawn from, or None.

        What a registered document's frames are drawn from (an ExportSource), or None before
        registration; taken once per change of the document.
        """
        doc = self.doc
        if self._source is None and doc.is_open and doc.registration is not None \
                and doc.has_motion:
            from sheetanim_gui.export import document_source

            self._source = document_source(doc)
        return self._source

    def set_tool(self, tool: str) -> None:
        """The main window's tool: the pen and the detail pen draw over the frame."""
        self.display.set_draw_tool(tool)

    def _scene_changed(self) -> None:
        self._scene = None
        self._style = None
        self._source = None
        self.display.image = None
        self.display.pending.clear()
        self.refresh()

    def _motion_changed(self) -> None:
        """The corrections changed: redraw, keeping the old frame until the new one is in."""
        self._scene = None
        self._source = None
        self.refresh()

    def _source_changed(self) -> None:
        self._source = None
        self.refresh()

    def _correcting(self, on: bool) -> None:
        self.display.set_correcting(on)
        self.refresh()

    def frame_camera(self, frame: int | None = None):
        """The camera the preview shows ``frame`` (default the current one) with."""
        scene = self.scene()
        frame = self.doc.frame if frame is None else frame
        return frame_camera(scene, min(frame, scene.motion.frames - 1), self.frame_view())

    def joint_pixels(self, frame: int | None = None) -> dict[str, tuple[float, float]]:
        """Joints (chain ends left out) in the preview's pixels at ``frame``."""
        from sheetanim.skeleton import END_JOINTS

        scene = self.scene()
        if scene is None:
            return {}
        frame = min(self.doc.frame if frame is None else frame, scene.motion.frames - 1)
        pixels = self.frame_camera(frame).project(scene.motion.positions[frame])
        names = scene.motion.skeleton.names
        return {n: (float(x), float(y)) for n, (x, y) in zip(names, pixels, strict=True)
                if n not in END_JOINTS}

    def correct_joint(self, joint: str, x: float, y: float) -> None:
        """Move ``joint`` of the current frame to pixel (x, y): an edit from this frame on."""
        from sheetanim.motion import SkeletonEdit

        if self.scene() is None:
            return
        frame = min(self.doc.frame, self.scene().motion.frames - 1)
        self.doc.add_edit(SkeletonEdit(frame, joint, (x, y), self.frame_camera(frame)))

    def _style_changed(self) -> None:
        self._style = None
        self._source = None
        self.refresh()

    def draw_on_frame(self, tool: str, points: np.ndarray, pressure: np.ndarray) -> None:
        """A stroke drawn over the current frame (frame pixels).

        The pen redraws the lines of the bone it runs along at this frame, the detail pen adds a
        detail (both undoable); bound to the mesh on the preview thread.
        """
        from sheetanim.animation import bind_frame_detail, bind_frame_redraw

        doc, scene = self.doc, self.scene()
        if scene is None or doc.registration is None:
            self.display.pending.clear()
            self.display.update()
            self.status.emit("Register the character (Ctrl+R) to draw over its frames")
            return
        frame = min(doc.frame, scene.motion.frames - 1)
        ink = PEN_INK if tool == "pen" else DETAIL_INK
        stroke = Stroke(np.asarray(points, float), np.asarray(pressure, float),
                        float(self.display.pen_width), ink)
        mesh, registration = scene.mesh, doc.registration
        vertices, camera = frame_vertices(scene, frame), self.frame_camera(frame)
        bind = bind_frame_redraw if tool == "pen" else bind_frame_detail

        def done(item) -> None:
            self.binding -= 1
            self._pending_since = None  # set again by the refresh the new drawing causes
            if doc.registration is registration and doc.has_motion:
                doc.add_frame_drawing(item)
            else:
                self.display.pending.clear()
                self.display.update()

        self.binding += 1
        self.renderer.submit(lambda r: bind([stroke], frame, vertices, mesh, camera, r), done)

    def _task_done(self, outcome) -> None:
        done, result, message = outcome
        if message is None:
            try:
                done(result)
                return
            except Exception as error:  # every error is a dialog
                message = error_message(error)
        self.binding = max(self.binding - 1, 0)
        self.display.pending.clear()
        self.display.update()
        self.error.emit("Cannot draw over this frame", message)

    def refresh(self) -> None:
        """Ask for the current frame (replacing any request not yet started)."""
        self.angle.setText(f"{self.azimuth.value()}°")
        scene = self.scene()
        if scene is None:
            self.display.image = None
            self.display.update()
            return
        self._serial += 1
        source = self.source()
        styled = self.styled.isChecked()
        style = self.style_spec() if styled and source is None else None
        frame = min(self.doc.frame, scene.motion.frames - 1)
        self.display.image_size = self.size_px
        self.clear_redraws.setEnabled(frame in self.doc.frame_drawings.redrawn_frames)
        if self._pending_since is None and self.display.pending:
            self._pending_since = self._serial  # the first frame drawn with the new strokes
        if self.display.correcting:
            self.display.handles = self.joint_pixels(frame)
            self.display.update()
        request = PreviewRequest(self._serial, scene, frame, self.frame_view(), style,
                                 time.perf_counter(), source, styled)
        self.renderer.request(request)
        cached = self.renderer.cached(request)
        if cached is not None:  # shown now; the thread's copy of it is then skipped
            self._show(cached)

    def _show(self, result: PreviewResult) -> None:
        serial, shown = result.request.serial, (result.request.serial, result.styled,
                                                result.draft)
        if serial < self._shown[0] or (result.styled and serial != self._serial) \
                or shown == self._shown:
            return  # an older request's frame arriving late, or the one on screen
        self._shown = shown
        self.latencies.append(time.perf_counter() - result.request.requested)
        self.display.image = qimage(result.image)
        redrawn = result.request.frame in self.doc.frame_drawings.redrawn_frames
        self.display.caption = (f"frame {result.request.frame + 1}"
                                + (" · drafting strokes…" if result.draft else "")
                                + (" · strokes" if result.styled else "")
                                + (" · redrawn" if redrawn else ""))
        if self._pending_since is not None and result.request.serial >= self._pending_since \
                and not self.binding:
            self.display.pending.clear()
            self._pending_since = None
        self.display.update()
        if self.stage is not None:
            self.stage.background = self.display.image
            self.stage.update()
        self.shown.emit(result)

    def _failed(self, message: str) -> None:
        self.display.image = None
        self.display.message = f"Cannot draw this frame: {message}"
        self.display.update()

    def _strokes_failed(self, message: str) -> None:
        """The styled frame failed: the draft stays, the caption says why."""
        self.display.caption = f"strokes failed: {message}"
        self.display.update()
        self.status.emit(f"Cannot draw this frame's strokes: {message}")

    def shutdown(self) -> None:
        """Stop the render threads."""
        self.renderer.stop()
