"""What the animator drew over generated frames, bound to the mesh: the data.

A :class:`FrameRedraw` holds strokes redrawn over one frame, each for the bone whose curve it
runs along; a :class:`FrameDetail` a detail drawn on a frame; :class:`FrameDrawings` all of
them, in the order they were drawn. Both are bound to the mesh surface as the details drawn on
the sheet are (:class:`~sheetanim.appearance.BoundDetails`). Binding them and drawing a frame
with them is :mod:`sheetanim.animation`'s (``bind_frame_redraw``, ``bind_frame_detail``); their
JSON records are :mod:`sheetanim.io.project_records`'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sheetanim.appearance._details import BoundDetails
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array


def frame_number(frame: Any) -> int:
    """``frame`` as an int; InputError unless it is a frame number >= 0."""
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or frame < 0:
        raise InputError(f"expected a frame number >= 0, got {frame!r}", argument="frame")
    return int(frame)


@dataclass(frozen=True, eq=False)
class FrameRedraw:
    """Strokes redrawn over one generated frame, bound to the mesh.

    Parameters
    ----------
    frame : int
        Motion frame they were drawn on and replace the lines of.
    bones : (s,) int64
        Bone each stroke is drawn for (the bone whose curve it runs along).
    bound : BoundDetails
        The ``s`` strokes' samples bound to the mesh surface.
    """

    frame: int
    bones: np.ndarray
    bound: BoundDetails

    def __post_init__(self) -> None:
        _check_frame_and_bound(self)
        bones = frozen_array(self.bones, np.int64).reshape(-1)
        if len(bones) != len(self.bound.widths) or (len(bones) and bones.min() < 0):
            raise InputError(f"expected one bone index >= 0 per stroke "
                             f"({len(self.bound.widths)}), got {len(bones)}", argument="bones")
        object.__setattr__(self, "bones", bones)


@dataclass(frozen=True, eq=False)
class FrameDetail:
    """A detail drawn on a generated frame, bound to the mesh (shown in every frame).

    Parameters
    ----------
    frame : int
        Motion frame it was drawn on.
    bound : BoundDetails
    """

    frame: int
    bound: BoundDetails

    def __post_init__(self) -> None:
        _check_frame_and_bound(self)


def _check_frame_and_bound(item: FrameRedraw | FrameDetail) -> None:
    """Check ``item``'s frame number (kept as an int) and that it holds BoundDetails."""
    object.__setattr__(item, "frame", frame_number(item.frame))
    if not isinstance(item.bound, BoundDetails):
        raise InputError(f"expected BoundDetails, got {type(item.bound).__name__}",
                         argument="bound")


@dataclass(frozen=True, eq=False)
class FrameDrawings:
    """Everything drawn over generated frames, in the order it was drawn.

    Parameters
    ----------
    redraws : tuple of FrameRedraw
    details : tuple of FrameDetail
    """

    redraws: tuple[FrameRedraw, ...] = ()
    details: tuple[FrameDetail, ...] = ()

    def __post_init__(self) -> None:
        for name, kind in (("redraws", FrameRedraw), ("details", FrameDetail)):
            items = tuple(getattr(self, name))
            if not all(isinstance(item, kind) for item in items):
                raise InputError(f"expected {name} as {kind.__name__} objects", argument=name)
            object.__setattr__(self, name, items)

    def __bool__(self) -> bool:
        return bool(self.redraws or self.details)

    def redraws_at(self, frame: int) -> tuple[FrameRedraw, ...]:
        return tuple(r for r in self.redraws if r.frame == frame)

    @property
    def redrawn_frames(self) -> frozenset[int]:
        return frozenset(r.frame for r in self.redraws)
