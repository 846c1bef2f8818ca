"""Videos encoded while an export renders: frames to the encoder in order, as they finish.

Workers finish chunks out of order; :class:`VideoStream` holds the frames that come early (a
reorder buffer, spilled to raw files in the export folder past :data:`BUFFER_BYTES`) and hands
each to the encoders as soon as every frame before it was sent. Encoding runs on a thread of
its own, into ffmpeg processes (:class:`~sheetanim.io.frame_writers.VideoWriter`), so neither
rendering nor the pipes wait for each other. Frames an earlier run left as PNGs and that this
run does not render are read back when their turn comes.

A worker process hands its frames to the exporting process through a ring of shared-memory
slots (:class:`FrameRing`): the frame is copied in once, the message only names the slot,
and the parent frees it as soon as it has copied it out. No PNG is encoded or decoded on the
way.
"""

from __future__ import annotations

import queue
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from multiprocessing import shared_memory
from pathlib import Path

import numpy as np

from sheetanim.errors import SheetanimError
from sheetanim.io.frame_writers import VideoWriter, over_background

#: Frames held out of order in memory before later ones go to raw files, bytes.
BUFFER_BYTES = 256 * 1024 * 1024
#: Frames waiting for the encoder thread (the renderer waits beyond it).
ENCODER_QUEUE = 4
#: Shared-memory slots per worker process.
RING_SLOTS = 6


def video_frame(composite: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8: a composite as the videos show it, over white."""
    return np.ascontiguousarray(over_background(composite))


class VideoStream:
    """The export's videos, fed frame by frame in order.

    Parameters
    ----------
    writers : sequence of VideoWriter
        Every video of the export (each gets every frame).
    frames : range
        The export's frames, sent in this order.
    rendered : iterable of int
        Frames this run renders (they come through :meth:`put`); the others are read by
        ``read_back`` when their turn comes.
    read_back : callable
        ``read_back(frame)``: an earlier run's (H, W, 3|4) uint8 frame.
    spill : Path
        Folder for frames spilled out of memory (hidden ``.frame_spill_*`` files).
    """

    def __init__(self, writers: Sequence[VideoWriter], frames: range, rendered: Iterable[int],
                 read_back: Callable[[int], np.ndarray], spill: Path,
                 buffer_bytes: int = BUFFER_BYTES) -> None:
        self.writers = list(writers)
        self._order = iter(frames)
        self._next = next(self._order, None)
        self._rendered = set(rendered)
        self._read_back = read_back
        self._spill = Path(spill)
        self._budget = int(buffer_bytes)
        self._held: dict[int, np.ndarray | Path] = {}
        self._held_bytes = 0
        self._queue: queue.Queue = queue.Queue(ENCODER_QUEUE)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._encode, name="video-encoder", daemon=True)
        self._thread.start()
        self._advance()

    def put(self, frame: int, rgb: np.ndarray) -> None:
        """A rendered frame (over white, (H, W, 3) uint8), in any order; kept until its turn."""
        frame = int(frame)
        if frame in self._held or self._next is None or frame < self._next:
            return  # already sent or held (a chunk rendered twice)
        if frame != self._next and self._held_bytes + rgb.nbytes > self._budget:
            path = self._spill / f".frame_spill_{frame:06d}.npy"
            np.save(path, rgb)
            self._held[frame] = path
        else:
            self._held[frame] = rgb
            self._held_bytes += rgb.nbytes
        self._advance()

    def _advance(self) -> None:
        while self._next is not None:
            frame = self._next
            if frame in self._held:
                item = self._held.pop(frame)
                if isinstance(item, Path):
                    rgb = np.load(item)
                    item.unlink(missing_ok=True)
                else:
                    self._held_bytes -= item.nbytes
                    rgb = item
            elif frame not in self._rendered:
                rgb = self._read_back(frame)
            else:
                return
            self._send(rgb)
            self._next = next(self._order, None)

    def _send(self, rgb: np.ndarray) -> None:
        while True:
            self._raise_failure()
            try:
                self._queue.put(rgb, timeout=0.5)
                return
            except queue.Full:
                continue

    def _encode(self) -> None:
        try:
            while (rgb := self._queue.get()) is not None:
                for writer in self.writers:
                    writer.write(rgb)
        except BaseException as exc:  # raised in the exporting thread
            self._error = exc
            while self._queue.get() is not None:  # let the renderer go on to its failure
                pass

    def _raise_failure(self) -> None:
        if self._error is not None:
            raise self._error

    def finish(self, outputs: list[str]) -> None:
        """Every frame sent: close, verify and rename each video.

        Each video's file name is appended to ``outputs`` once it is in place; after a
        failure the videos not finished yet are aborted.
        """
        if self._next is not None:
            raise SheetanimError(f"the video stream misses frame {self._next}")
        self._stop()
        pending = list(self.writers)
        try:
            self._raise_failure()
            while pending:
                pending[0].finish()
                outputs.append(pending.pop(0).target.name)
        except BaseException:
            for writer in pending:  # the one that failed removed its temporary already
                writer.abort()
            raise

    def abort(self) -> None:
        """Stop encoding; no video appears; spilled frames are removed."""
        self._stop()
        for writer in self.writers:
            writer.abort()
        for item in self._held.values():
            if isinstance(item, Path):
                item.unlink(missing_ok=True)
        self._held.clear()

    def _stop(self) -> None:
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()


def _untracked(owner: bool) -> dict[str, bool]:
    """SharedMemory's arguments that keep an attaching worker off the resource tracker.

    Only the parent, which made the block, unlinks it. A spawned worker shares its parent's
    resource tracker (spawn hands it the tracker's pipe), so before Python 3.13 (no
    ``track``) the worker's attach registers the name a second time there, which changes
    nothing (the tracker keeps a set); unregistering it in the worker would take the parent's
    entry away, and the parent's unlink would then fail in the tracker (a KeyError traceback
    when the command exits).
    """
    return {} if owner or sys.version_info < (3, 13) else {"track": False}


class FrameRing:
    """A worker's ring of shared-memory frame slots, in the worker and the parent.

    Parameters
    ----------
    name : str or None
        The block's name (None: create it, in the parent).
    shape : (3,) int
        (H, W, 3) of a frame.
    free : multiprocessing Semaphore
        Counts free slots: the worker takes one before it writes, the parent gives it back
        once it copied the frame out. Slots are used in turn, and the worker's messages come
        in the order it sent them, so the parent frees them in turn too.
    """

    def __init__(self, name: str | None, shape: tuple[int, int, int], free,
                 slots: int = RING_SLOTS) -> None:
        size = int(np.prod(shape)) * slots
        self.owner = name is None
        self.memory = shared_memory.SharedMemory(name=name, create=self.owner, size=size,
                                                 **_untracked(self.owner))
        self.name = self.memory.name
        self.slots = np.ndarray((slots, *shape), np.uint8, buffer=self.memory.buf)
        self._free = free
        self._turn = 0

    def put(self, rgb: np.ndarray) -> int:
        """(Worker) copy a frame into the next slot once it is free; the slot's index."""
        self._free.acquire()
        slot = self._turn
        self._turn = (self._turn + 1) % len(self.slots)
        self.slots[slot] = rgb
        return slot

    def take(self, slot: int) -> np.ndarray:
        """(Parent) a copy of the frame in ``slot``, which is freed."""
        rgb = self.slots[slot].copy()
        self._free.release()
        return rgb

    def close(self) -> None:
        """Detach (and, in the parent, remove the block)."""
        del self.slots
        self.memory.close()
        if self.owner:
            self.memory.unlink()
