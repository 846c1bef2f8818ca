"""The animation preview: a render thread with latest-request-wins, and its panel.

:class:`PreviewRenderer` is one QThread that owns one FrameRenderer (created and closed on
that thread). A request replaces any request not yet started, so scrubbing fast never queues
stale frames: the thread always renders the newest one next. Other work that needs the GL
context (binding strokes drawn over a frame to the mesh) is queued as tasks, run first.

With the pen or the detail tool, strokes drawn over the preview are drawn over the generated
frame: the pen redraws the lines of the bones it runs along at that frame, the detail pen adds
a detail that from then on shows in every frame (:mod:`sheetanim.frame_redraws`).
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np
from PySide6.QtCore import Qt, QThread, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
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
    draw_curves,
    draw_strokes,
    frame_camera,
    frame_curves,
    frame_vertices,
    job_frame,
    over_white,
    preview_job,
    styled_strokes,
)
from sheetanim_gui.jobs import error_message
from sheetanim_gui.qt_images import qimage

#: Pipeline frames kept (latest used first out) and rendered ahead of the current one while
#: the thread is idle, so scrubbing over them shows each at once.
CACHED_FRAMES = 24
PREFETCH_FRAMES = 8



@dataclass(frozen=True, eq=False)
class PreviewRequest:
    """A frame to draw. ``requested`` is ``time.perf_counter()`` at the request.

    ``source`` (an :class:`~sheetanim_gui.export.ExportSource`) is set once the character is
    registered: the frame then comes out of the animation pipeline (colours, details,
    redrawn strokes); ``styled`` asks for the stroke style's lines as well.
    """

    serial: int
    scene: PreviewScene
    frame: int
    view: FrameView
    style: StyleSpec | None
    requested: float
    source: object | None = None
    styled: bool = False


@dataclass(frozen=True, eq=False)
class PreviewResult:
    """A drawn frame: (size, size, 3) uint8 RGB ``image``; ``styled`` when drawn in strokes;
    ``layers`` (FrameLayers) when it came out of the animation pipeline."""

    request: PreviewRequest
    image: np.ndarray
    styled: bool
    seconds: float
    layers: object | None = None


class PreviewRenderer(QThread):
    """Renders the newest requested frame; emits ``frameReady(PreviewResult)``."""

    frameReady = Signal(object)
    failed = Signal(str)
    taskDone = Signal(object)  # (done callable, result, error message or None)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self._wake = threading.Condition()
        self._pending: PreviewRequest | None = None
        self._tasks: list = []
        self._stopping = False
        self._styles: dict[int, object] = {}
        self._jobs: dict[tuple[int, bool], object] = {}
        self._cache: OrderedDict[tuple, PreviewResult] = OrderedDict()
        self._last: PreviewRequest | None = None  # what to render ahead around

    def request(self, request: PreviewRequest) -> None:
        with self._wake:
            self._pending = request
            self._wake.notify()

    def submit(self, function, done) -> None:
        """Run ``function(renderer)`` on this thread before the next frame; ``done(result)``
        runs on the GUI thread through ``taskDone``."""
        with self._wake:
            self._tasks.append((function, done))
            self._wake.notify()

    def stop(self) -> None:
        with self._wake:
            self._stopping = True
            self._wake.notify()
        self.wait()

    def _next(self):
        with self._wake:
            while self._pending is None and not self._tasks and not self._stopping:
                ahead = self._ahead()
                if ahead is not None:
                    return ahead
                self._wake.wait()
            if self._stopping:
                return None
            if self._tasks:
                return self._tasks.pop(0)
            request, self._pending = self._pending, None
            return request

    def _superseded(self) -> bool:
        with self._wake:
            return self._pending is not None or self._stopping or bool(self._tasks)

    def run(self) -> None:
        from sheetanim.render import FrameRenderer

        renderer = None
        try:
            while (work := self._next()) is not None:
                try:
                    if renderer is None:
                        renderer = FrameRenderer()
                    if isinstance(work, PreviewRequest):
                        self._draw(work, renderer)
                    else:
                        self._task(work, renderer)
                except Exception as error:  # shown in the panel; the thread keeps serving
                    self.failed.emit(error_message(error))
        finally:
            if renderer is not None:
                renderer.close()

    @staticmethod
    def _key(request: PreviewRequest, frame: int, styled: bool) -> tuple:
        return (id(request.source), frame, request.view, styled)

    def _ahead(self) -> PreviewRequest | None:
        """The next frame near the last request not cached yet (plain lines), or None."""
        last = self._last
        if last is None or last.source is None:
            return None
        frames = last.scene.motion.frames
        for step in range(1, PREFETCH_FRAMES + 1):
            for frame in (last.frame + step, last.frame - step):
                if 0 <= frame < frames and self._key(last, frame, False) not in self._cache:
                    return replace(last, frame=frame, styled=False, serial=-1)
        return None

    def _task(self, task, renderer) -> None:
        function, done = task
        try:
            self.taskDone.emit((done, function(renderer), None))
        except Exception as error:  # reported by the panel as a dialog
            self.taskDone.emit((done, None, error_message(error)))

    def _job(self, request: PreviewRequest, renderer, styled: bool):
        key = (id(request.source), styled)
        if key not in self._jobs:
            if not any(k[0] == key[0] for k in self._jobs):
                self._jobs = {}  # a new document state: older jobs are stale
            self._jobs[key] = preview_job(request.source, request.scene, request.view,
                                          renderer, styled)
        return self._jobs[key]

    def _draw(self, request: PreviewRequest, renderer) -> None:
        start = time.perf_counter()
        if request.source is not None:
            self._draw_job(request, renderer, start)
            return
        size = request.view.size
        curves = frame_curves(request.scene, request.frame, request.view, renderer)
        self.frameReady.emit(PreviewResult(request, draw_curves(curves, size), False,
                                           time.perf_counter() - start))
        if request.style is None or self._superseded():
            return
        key = id(request.style)
        if key not in self._styles:
            self._styles = {key: request.style.build()}
        style = self._styles[key]
        if style is None or self._superseded():
            return
        scene = PreviewScene(request.scene.mesh, request.scene.motion, style,
                             request.style.height_px)
        strokes = styled_strokes(scene, request.frame, request.view, renderer)
        if not self._superseded():
            self.frameReady.emit(PreviewResult(request, draw_strokes(strokes, size), True,
                                               time.perf_counter() - start))

    def _draw_job(self, request: PreviewRequest, renderer, start: float) -> None:
        """The frame through the animation pipeline: plain lines first, then (when asked) the
        style's strokes. Results are cached; a request with ``serial`` -1 renders ahead
        (cached, not shown)."""
        ahead = request.serial < 0
        if not ahead:
            self._last = request
        if any(k[0] != id(request.source) for k in self._cache):
            self._cache.clear()  # the document changed
        for styled in (False, True) if request.styled else (False,):
            if styled and self._superseded():
                return
            key = self._key(request, request.frame, styled)
            cached = self._cache.get(key)
            if cached is None:
                layers = job_frame(self._job(request, renderer, styled), request.scene,
                                   request.frame, request.view, renderer)
                cached = PreviewResult(request, over_white(layers.composite), styled, 0.0,
                                       layers)
                self._cache[key] = cached
                while len(self._cache) > CACHED_FRAMES:
                    self._cache.popitem(last=False)
            self._cache.move_to_end(key)
            if ahead or (styled and self._superseded()):
                return
            self.frameReady.emit(replace(cached, request=request,
                                         seconds=time.perf_counter() - start))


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
        self.binding = 0  # strokes drawn over frames still being bound to the mesh
        self.renderer = PreviewRenderer(self)
        self.renderer.frameReady.connect(self._show)
        self.renderer.failed.connect(self._failed)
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
        self.styled.setToolTip("Redraw each frame with the chosen stroke style (slower)")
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
        controls = QHBoxLayout()
        for w in (self.front, self.side):
            controls.addWidget(w)
        controls.addWidget(QLabel("Orbit"))
        controls.addWidget(self.azimuth, 1)
        controls.addWidget(self.angle)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(6, 6, 6, 6)
        layout.addWidget(title)
        layout.addWidget(self.display, 1)
        layout.addLayout(controls)
        options = QHBoxLayout()
        options.addWidget(self.styled)
        options.addStretch(1)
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

    def set_azimuth(self, degrees: float) -> None:
        wrapped = (degrees + 180.0) % 360.0 - 180.0
        self.azimuth.setValue(int(round(wrapped)))

    def frame_view(self) -> FrameView:
        return FrameView(float(self.azimuth.value()), 5.0, self.size_px)

    def scene(self) -> PreviewScene | None:
        if self._scene is None and self.doc.is_open and self.doc.motion_state is not None:
            self._scene = PreviewScene(self.doc.mesh(), self.doc.motion())
        return self._scene

    def style_spec(self) -> StyleSpec | None:
        if self._style is None and self.doc.is_open:
            front = self.doc.project.views["front"]
            sheet = self.doc.sheet_of("front")
            x0, y0, x1, y1 = (int(v) for v in front.box)
            self._style = StyleSpec(self.doc.style,
                                    tuple(self.doc.view_strokes("strokes", "front")),
                                    front.contour, (x0, y0, x1, y1), sheet.pixels)
        return self._style

    def source(self):
        """What a registered document's frames are drawn from (an ExportSource), or None
        before registration; taken once per change of the document."""
        doc = self.doc
        if self._source is None and doc.is_open and doc.registration is not None \
                and doc.motion_state is not None:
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
        from sheetanim.skeleton_edits import SkeletonEdit

        if self.scene() is None:
            return
        frame = min(self.doc.frame, self.scene().motion.frames - 1)
        self.doc.add_edit(SkeletonEdit(frame, joint, (x, y), self.frame_camera(frame)))

    def _style_changed(self) -> None:
        self._style = None
        self._source = None
        self.refresh()

    def draw_on_frame(self, tool: str, points: np.ndarray, pressure: np.ndarray) -> None:
        """A stroke drawn over the current frame (frame pixels): the pen redraws the lines of
        the bone it runs along at this frame, the detail pen adds a detail (both undoable);
        bound to the mesh on the preview thread."""
        from sheetanim.frame_redraws import bind_frame_detail, bind_frame_redraw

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
            if doc.registration is registration and doc.motion_state is not None:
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
        self.renderer.request(PreviewRequest(self._serial, scene, frame, self.frame_view(),
                                             style, time.perf_counter(), source, styled))

    def _show(self, result: PreviewResult) -> None:
        self.latencies.append(time.perf_counter() - result.request.requested)
        self.display.image = qimage(result.image)
        redrawn = result.request.frame in self.doc.frame_drawings.redrawn_frames
        self.display.caption = (f"frame {result.request.frame + 1}"
                                + (" · strokes" if result.styled else "")
                                + (" · redrawn" if redrawn else ""))
        if self._pending_since is not None and result.request.serial >= self._pending_since \
                and not self.binding:
            self.display.pending.clear()
            self._pending_since = None
        self.display.update()
        self.shown.emit(result)

    def _failed(self, message: str) -> None:
        self.display.image = None
        self.display.message = f"Cannot draw this frame: {message}"
        self.display.update()

    def shutdown(self) -> None:
        self.renderer.stop()
