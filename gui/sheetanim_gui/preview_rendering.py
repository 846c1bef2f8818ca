"""The preview's render threads.

A quick draft of each requested frame first, its styled frame after, both cached.

Progressive display, as 3D viewports do. :class:`PreviewRenderer` (a QThread with its own
FrameRenderer) draws the requested frame's *draft*: the same animation job without its stroke
style (the bone curves drawn as plain lines, no stroke synthesis), with the colours, details
and redraws, quick to draw. Unless a newer request is already waiting, it hands the request
on to :class:`StrokeRenderer` (a second QThread with its own renderer), which draws the styled
frame (the stroke synthesis takes most of a frame's time) and replaces the draft. Cached
frames are shown at once, from the GUI thread (:meth:`PreviewRenderer.cached`). Stroke
synthesis never holds up the draft thread: a new request is drafted while an older one's
strokes are still drawn.

Both threads are latest-request-wins: a request replaces any not started yet, and a styled
frame finished for a request replaced since is cached, not shown. While no request is being
served, frames near the last request (±:data:`PREFETCH_FRAMES`) are rendered ahead into the
cache: drafts by the draft thread (stopped at the next stage when a request comes), styled
frames by the stroke thread after a quiet moment (:data:`QUIET_S`).
Other work that needs the GL context (binding strokes drawn over a frame to
the mesh) is queued as tasks on the draft thread, run first.
"""

from __future__ import annotations

import gc
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np
from PySide6.QtCore import QThread, Signal

from sheetanim.animation import FrameCancelled, layers_from_geometry
from sheetanim_gui.frame_preview import (
    FrameView,
    PreviewScene,
    StyleSpec,
    draw_curves,
    draw_strokes,
    frame_curves,
    job_frame,
    over_white,
    preview_job,
    styled_strokes,
)
from sheetanim_gui.jobs import error_message

#: Frames kept per stage (drafts, styled; least recently used out) and rendered ahead of the
#: current one while idle, so scrubbing over them shows each at once.
CACHED_FRAMES = 24
PREFETCH_FRAMES = 8
#: Styled frames are rendered ahead only after this long without a request or a requested
#: styled frame (seconds): one takes ~0.1-0.3 s and cannot be stopped, and while the user is
#: still scrubbing or stepping it would slow the next draft down (on two cores) for nothing.
QUIET_S = 0.25


@dataclass(frozen=True, eq=False)
class PreviewRequest:
    """A frame to draw.

    ``requested`` is ``time.perf_counter()`` at the request; ``serial`` counts requests (-1:
    rendered ahead, cached, not shown).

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
    """A drawn frame.

    (size, size, 3) uint8 RGB ``image``; ``styled`` when drawn in strokes; ``draft`` when it stands
    in for a styled frame still being drawn; ``layers`` (FrameLayers) when it came out of the
    animation pipeline.
    """

    request: PreviewRequest
    image: np.ndarray
    styled: bool
    seconds: float
    layers: object | None = None
    draft: bool = False


class FrameCache:
    """Pipeline frames of one document state, shared by both threads (locked).

    Up to ``capacity`` drafts and as many styled frames, least recently used out. Keys are ``(frame,
    view, styled job)``; the source object itself (not its id) names the state.
    """

    def __init__(self, capacity: int = CACHED_FRAMES) -> None:
        self.capacity = capacity
        self._lock = threading.Lock()
        self._source = None
        self._frames: dict[bool, OrderedDict] = {False: OrderedDict(), True: OrderedDict()}

    @staticmethod
    def key(request: PreviewRequest, frame: int | None = None) -> tuple:
        """The cache key of ``request`` (at ``frame`` when given)."""
        return (request.frame if frame is None else frame, request.view, request.styled)

    def use(self, source) -> None:
        """Frames of ``source`` from now on (a new document state drops the old frames)."""
        with self._lock:
            if source is not self._source:
                self._source = source
                for frames in self._frames.values():
                    frames.clear()

    def get(self, source, key: tuple, styled: bool) -> PreviewResult | None:
        """The cached frame of ``source`` under ``key``, or None."""
        with self._lock:
            frames = self._frames[styled]
            if source is not self._source or key not in frames:
                return None
            frames.move_to_end(key)
            return frames[key]

    def has(self, source, key: tuple, styled: bool) -> bool:
        """Whether a frame of ``source`` is cached under ``key``."""
        with self._lock:
            return source is self._source and key in self._frames[styled]

    def put(self, source, key: tuple, styled: bool, result: PreviewResult) -> None:
        """Keep ``result`` (dropped when ``source`` is stale).

        A styled frame replaces its draft.
        """
        with self._lock:
            if source is not self._source:
                return
            frames = self._frames[styled]
            frames[key] = result
            while len(frames) > self.capacity:
                frames.popitem(last=False)
            if styled:
                self._frames[False].pop(key, None)


class PreviewJobs:
    """The animation jobs of the current document state, built once.

    The animation jobs of the current document state (styled or plain lines), built once by
    whichever thread asks first (~0.6 s: colour projection), plain data both threads draw from.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._source = None
        self._jobs: dict[bool, object] = {}

    def job(self, request: PreviewRequest, renderer):
        """The animation job ``request`` draws with, built on first use."""
        with self._lock:
            if request.source is not self._source:
                self._source, self._jobs = request.source, {}
            if request.styled not in self._jobs:
                self._jobs[request.styled] = preview_job(request.source, request.scene,
                                                         request.view, renderer, request.styled)
                # The job and the modules its set-up loaded, out of the cycle collector's
                # full passes (see MainWindow); collected first, so no garbage is kept.
                gc.collect()
                gc.freeze()
            return self._jobs[request.styled]


class _RenderThread(QThread):
    """A thread owning one FrameRenderer (created and closed on it), serving ``_next()``.

    Both preview threads share one condition (``wake``): each one's state (pending work,
    the draft thread's ``busy`` and ``active``) is read and changed under it, and every change
    notifies both.
    """

    frameReady = Signal(object)
    failed = Signal(str)

    def __init__(self, wake: threading.Condition, parent=None) -> None:
        super().__init__(parent)
        self._wake = wake
        self._stopping = False

    def stop(self) -> None:
        with self._wake:
            self._stopping = True
            self._wake.notify_all()
        self.wait()

    def run(self) -> None:
        from sheetanim.render import FrameRenderer

        renderer = None
        try:
            while (work := self._next()) is not None:
                try:
                    if renderer is None:
                        renderer = FrameRenderer()
                    self._serve(work, renderer)
                except Exception as error:  # shown in the panel; the thread keeps serving
                    self.failed.emit(error_message(error))
        finally:
            if renderer is not None:
                renderer.close()

    def _next(self):
        raise NotImplementedError

    def _serve(self, work, renderer) -> None:
        raise NotImplementedError


def near_frames(request: PreviewRequest, stride: int = 0) -> list[int]:
    """The frames to render ahead around ``request``'s, in order, inside the motion.

    Its own, then the frames ``stride`` and twice ``stride`` on (where the user steps next when
    stepping by ``stride``: the last step's size), then those within ±PREFETCH_FRAMES, nearest
    first, the side ``stride`` points to first.
    """
    frames = request.scene.motion.frames
    frame = request.frame
    ahead = 1 if stride >= 0 else -1
    order = [frame, frame + stride, frame + 2 * stride]
    order += [frame + side * step for step in range(1, PREFETCH_FRAMES + 1)
              for side in (ahead, -ahead)]
    return [f for f in dict.fromkeys(order) if 0 <= f < frames]


@dataclass(frozen=True)
class _Ahead:
    """A frame the draft thread drafts ahead, into the cache only."""

    request: PreviewRequest


class PreviewRenderer(_RenderThread):
    """The draft thread: the newest requested frame drafted at once.

    Drafts the newest requested frame at once (or shows its cached styled frame) and hands it to
    :attr:`strokes` for the styled frame; emits ``frameReady(PreviewResult)`` for both (the stroke
    thread's is forwarded; its ``failed`` is its own). ``start``/``stop`` run both threads.
    """

    taskDone = Signal(object)  # (done callable, result, error message or None)

    def __init__(self, parent=None) -> None:
        super().__init__(threading.Condition(), parent)
        self._pending: PreviewRequest | None = None
        self._tasks: list = []
        self.latest = 0  # serial of the newest request
        self.busy = False  # serving a request or task (not rendering ahead)
        self.active = 0.0  # perf_counter() of the last request or requested styled frame
        self.cache = FrameCache()
        self.jobs = PreviewJobs()
        self.last: PreviewRequest | None = None  # what both threads render ahead around
        self.stride = 0  # frames from the request before ``last`` to it (same view)
        self.strokes = StrokeRenderer(self, self._wake, parent)
        self.strokes.frameReady.connect(self.frameReady)

    def start(self) -> None:
        """Start the draft and the stroke threads."""
        super().start()
        self.strokes.start()

    def stop(self) -> None:
        """Stop both threads."""
        super().stop()
        self.strokes.stop()

    def request(self, request: PreviewRequest) -> None:
        """Draw ``request`` next, replacing any request not started yet."""
        with self._wake:
            self._pending = request
            self.latest = request.serial
            self.active = time.perf_counter()
            self._wake.notify_all()

    def is_current(self, request: PreviewRequest) -> bool:
        """Whether ``request`` is the newest one."""
        return request.serial == self.latest

    def submit(self, function, done) -> None:
        """Run ``function(renderer)`` on this thread before the next frame.

        ``done(result)`` runs on the GUI thread through ``taskDone``.
        """
        with self._wake:
            self._tasks.append((function, done))
            self._wake.notify_all()

    def _next(self):
        with self._wake:
            self.busy = False
            self._wake.notify_all()  # idle: the stroke thread may render ahead
            while self._pending is None and not self._tasks and not self._stopping:
                ahead = self._draft_ahead()
                if ahead is not None:
                    return ahead
                self._wake.wait()
            if self._stopping:
                return None
            self.busy = True
            if self._tasks:
                return self._tasks.pop(0)
            request, self._pending = self._pending, None
            return request

    def cached(self, request: PreviewRequest) -> PreviewResult | None:
        """The frame ``request`` would show at once, from the cache, or None.

        The frame ``request`` would show at once, from the cache (its styled frame, else its draft,
        flagged ``draft``), or None; safe to call on the GUI thread.
        """
        if request.source is None:
            return None
        key = FrameCache.key(request)
        if request.styled:
            done = self.cache.get(request.source, key, True)
            if done is not None:
                return replace(done, request=request, seconds=0.0)
        draft = self.cache.get(request.source, key, False)
        return None if draft is None else replace(draft, request=request, seconds=0.0,
                                                  draft=request.styled)

    def superseded(self) -> bool:
        """Whether a newer request, a task or a stop waits."""
        with self._wake:
            return self._pending is not None or self._stopping or bool(self._tasks)

    def _draft_ahead(self) -> _Ahead | None:
        """The next frame to draft ahead, or None.

        The first frame of :func:`near_frames` around the last request with no cached draft or
        styled frame, to draft ahead, or None. Here rather than on the stroke thread: a request then
        waits at most for the stage under way (the draft ahead stops at its next stage), instead of
        sharing the interpreter with a whole draft ahead.
        """
        last = self.last
        if last is None or last.source is None or last.serial != self.latest:
            return None
        for frame in near_frames(last, self.stride):
            key = FrameCache.key(last, frame)
            if not self.cache.has(last.source, key, False) \
                    and not (last.styled and self.cache.has(last.source, key, True)):
                return _Ahead(replace(last, frame=frame, serial=-1))
        return None

    def _serve(self, work, renderer) -> None:
        if isinstance(work, _Ahead):
            try:
                pipeline_frame(work.request, self.jobs, self.cache, renderer, False,
                               self.superseded)
            except FrameCancelled:
                pass
            return
        if not isinstance(work, PreviewRequest):
            function, done = work
            try:
                self.taskDone.emit((done, function(renderer), None))
            except Exception as error:  # reported by the panel as a dialog
                self.taskDone.emit((done, None, error_message(error)))
            return
        start = time.perf_counter()
        if work.source is not None:
            self._draw_job(work, renderer, start)
            return
        curves = frame_curves(work.scene, work.frame, work.view, renderer)
        draft = PreviewResult(work, draw_curves(curves, work.view.size), False,
                              time.perf_counter() - start, draft=work.style is not None)
        self.frameReady.emit(draft)
        if draft.draft and not self.superseded():
            self.strokes.request(draft)

    def _draw_job(self, request: PreviewRequest, renderer, start: float) -> None:
        """The frame through the animation pipeline.

        Its cached styled frame, else its draft and then, unless a newer request waits, the styled
        frame on the stroke thread.
        """
        last = self.last
        self.stride = (request.frame - last.frame if last is not None
                       and last.source is request.source and last.view == request.view else 0)
        self.last = request
        self.cache.use(request.source)
        if request.styled:
            done = self.cache.get(request.source, FrameCache.key(request), True)
            if done is not None:
                self.frameReady.emit(replace(done, request=request,
                                             seconds=time.perf_counter() - start))
                return
        draft = replace(pipeline_frame(request, self.jobs, self.cache, renderer, False),
                        request=request, seconds=time.perf_counter() - start,
                        draft=request.styled)
        self.frameReady.emit(draft)
        if request.styled and not self.superseded():
            self.strokes.request(draft)


def pipeline_frame(request: PreviewRequest, jobs: PreviewJobs, cache: FrameCache, renderer,
                   styled: bool, cancelled=None) -> PreviewResult:
    """``request``'s frame from the cache, else drawn and cached.

    Styled, or its draft (the job without its style: plain bone-curve lines, no synthesis);
    ``cancelled`` as in :func:`sheetanim.animation.iter_animation_frames`. A styled frame whose
    draft is cached starts from the draft's geometry (the same frame, camera and fill): no second
    render and curve tracing, ~10 ms less of work that could not be stopped.
    """
    key = FrameCache.key(request)
    result = cache.get(request.source, key, styled)
    if result is None:
        job = jobs.job(request, renderer)
        if request.styled and not styled:
            job = replace(job, style=None)
        draft = cache.get(request.source, key, False) if styled else None
        if draft is not None and draft.layers is not None:
            layers = layers_from_geometry(job, draft.layers.geometry, cancelled=cancelled)
        else:
            layers = job_frame(job, request.scene, request.frame, request.view, renderer,
                               cancelled)
        result = PreviewResult(request, over_white(layers.composite), styled, 0.0, layers)
        cache.put(request.source, key, styled, result)
    return result


class StrokeRenderer(_RenderThread):
    """The styled frames' thread.

    The styled frames: draws the newest draft handed over in strokes, and replaces it (emits
    ``frameReady``) if its request is still the newest. After a quiet moment without requests,
    renders styled frames ahead.
    """

    def __init__(self, drafts: PreviewRenderer, wake: threading.Condition,
                 parent=None) -> None:
        super().__init__(wake, parent)
        self._drafts = drafts
        self._pending: PreviewResult | None = None
        self._styles: tuple[object, object] | None = None  # (StyleSpec, its StrokeStyle)

    def request(self, draft: PreviewResult) -> None:
        """Draw the styled frame of ``draft`` next, replacing any not started yet."""
        with self._wake:
            self._pending = draft
            self._wake.notify_all()

    def _next(self):
        with self._wake:
            while self._pending is None and not self._stopping:
                work, wait = self._ahead()
                if work is not None:
                    return work
                self._wake.wait(wait)
            if self._stopping:
                return None
            draft, self._pending = self._pending, None
            return draft

    def _ahead(self) -> tuple[PreviewRequest | None, float | None]:
        """A styled frame to render ahead, or how long to wait for one.

        A styled frame to render ahead near the draft thread's last request, ``(request, None)``,
        after a quiet moment and only while the draft thread serves no request (it drafts ahead
        itself). Else ``(None, seconds to wait or None)``.
        """
        drafts = self._drafts
        last, cache = drafts.last, drafts.cache
        if drafts.busy or last is None or last.source is None or not last.styled \
                or last.serial != drafts.latest:  # a newer request is on its way
            return None, None
        quiet = QUIET_S - (time.perf_counter() - drafts.active)
        if quiet > 0:
            return None, quiet
        for frame in near_frames(last, drafts.stride):
            if not cache.has(last.source, FrameCache.key(last, frame), True):
                return replace(last, frame=frame, serial=-1), None
        return None, None

    def _serve(self, item: PreviewRequest | PreviewResult, renderer) -> None:
        ahead = isinstance(item, PreviewRequest)  # else the draft of a request, to style
        request = item if ahead else item.request
        if not ahead and not self._drafts.is_current(request):
            return  # replaced while waiting
        start = time.perf_counter()
        if request.source is None:
            result = self._draw_scene(item, renderer)
        else:
            drafts = self._drafts
            # Dropped as soon as nobody waits for it, so a new request's draft never shares
            # the cores with it: work ahead yields to any request, a requested frame to a
            # newer one.
            if ahead:
                def cancelled() -> bool:
                    return self._stopping or drafts.busy or drafts.superseded()
            else:
                def cancelled() -> bool:
                    return self._stopping or not drafts.is_current(request)
            try:
                result = pipeline_frame(request, drafts.jobs, drafts.cache, renderer, True,
                                        cancelled)
            except FrameCancelled:
                return
        if ahead:
            return
        with self._wake:
            self._drafts.active = time.perf_counter()
        if self._drafts.is_current(request):
            self.frameReady.emit(replace(result, request=request,
                                         seconds=time.perf_counter() - start))

    def _draw_scene(self, draft: PreviewResult, renderer) -> PreviewResult:
        """Before registration: the template's curves redrawn in the style's strokes.

        Before registration: the template's curves redrawn with the style's strokes (the draft shown
        as final when the style has nothing to draw with).
        """
        request = draft.request
        if self._styles is None or self._styles[0] is not request.style:
            self._styles = (request.style, request.style.build())
        style = self._styles[1]
        if style is None:
            return replace(draft, draft=False)
        scene = PreviewScene(request.scene.mesh, request.scene.motion, style,
                             request.style.height_px)
        strokes = styled_strokes(scene, request.frame, request.view, renderer)
        return PreviewResult(request, draw_strokes(strokes, request.view.size), True, 0.0)
