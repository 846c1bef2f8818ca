"""Model sheet data: the views of a drawn character, their outlines, masks and joints.

Pixel coordinates are ``(x, y)`` with x to the right and y down, in the frame of the source
image a view was cut from (origin at the top-left corner of the top-left pixel, so pixel
``(i, j)`` covers ``[j, j + 1) x [i, i + 1)`` and its centre is ``(j + 0.5, i + 0.5)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array

#: View names in the order a model sheet shows them.
VIEW_NAMES: tuple[str, ...] = ("front", "side")


@dataclass(frozen=True, eq=False)
class SheetView:
    """One view of the character on a model sheet.

    Parameters
    ----------
    name : str
        ``'front'`` or ``'side'``.
    image_size : (2,) int64
        ``(width, height)`` of the source image the view lies in.
    box : (4,) int64
        ``(x0, y0, x1, y1)``: the view's rectangle in the source image, x1/y1 exclusive.
    mask : (y1 - y0, x1 - x0) bool
        The character's filled silhouette inside ``box``.
    contour : (n, 2) float64
        The character's closed outer boundary in source-image pixels, counter-clockwise on
        screen (y down), without repeating the first point.
    source : str, optional
        File the view came from.
    """

    name: str
    image_size: np.ndarray
    box: np.ndarray
    mask: np.ndarray
    contour: np.ndarray
    source: str | None = None

    def __post_init__(self) -> None:
        if self.name not in VIEW_NAMES:
            raise InputError(f"expected one of {VIEW_NAMES}, got {self.name!r}", argument="name")
        size = frozen_array(self.image_size, np.int64)
        box = frozen_array(self.box, np.int64)
        mask = frozen_array(self.mask, bool)
        contour = array_of_shape(frozen_array(self.contour), ("n", 2), "contour", finite=True,
                                 min_len=3, what="closed contour", path=self.source)
        if size.shape != (2,) or np.any(size <= 0):
            raise InputError("expected (width, height) > 0", argument="image_size")
        x0, y0, x1, y1 = (int(v) for v in box) if box.shape == (4,) else (0, 0, -1, -1)
        if not (0 <= x0 < x1 <= size[0] and 0 <= y0 < y1 <= size[1]):
            raise InputError(f"expected a box inside the {size[0]}x{size[1]} image, got "
                             f"{box.tolist()}", argument="box", path=self.source)
        if mask.shape != (y1 - y0, x1 - x0):
            raise InputError(f"expected mask shape {(y1 - y0, x1 - x0)}, got {mask.shape}",
                             argument="mask", path=self.source)
        for attr, value in (("image_size", size), ("box", box), ("mask", mask),
                            ("contour", contour)):
            object.__setattr__(self, attr, value)

    @cached_property
    def full_mask(self) -> np.ndarray:
        """(height, width) bool: the mask placed in the whole source image."""
        out = np.zeros((int(self.image_size[1]), int(self.image_size[0])), bool)
        x0, y0, x1, y1 = (int(v) for v in self.box)
        out[y0:y1, x0:x1] = self.mask
        return out

    @cached_property
    def height_px(self) -> float:
        """Height of the character (mask rows spanned), pixels."""
        rows = np.flatnonzero(self.mask.any(axis=1))
        return float(rows[-1] - rows[0] + 1) if rows.size else 0.0


@dataclass(frozen=True, eq=False)
class ViewJoints:
    """The canonical skeleton's joints placed on one view.

    Parameters
    ----------
    view : str
        ``'front'`` or ``'side'``.
    names : tuple of str
        Joint names (canonical), ``J`` of them.
    positions : (J, 2) float64
        Pixel positions in the source image; NaN rows for joints not placed.
    confidence : (J,) float64, optional
        How sure automatic placement is of each joint, 0 to 1 (1 for joints given by a user or
        a file); None when not known.
    """

    view: str
    names: tuple[str, ...]
    positions: np.ndarray
    confidence: np.ndarray | None = None

    def __post_init__(self) -> None:
        names = tuple(self.names)
        pos = array_of_shape(frozen_array(self.positions), (len(names), 2), "positions",
                             what="positions")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "names", names)
        if self.confidence is not None:
            conf = frozen_array(self.confidence)
            if conf.shape != (len(names),) or not np.all((conf >= 0) & (conf <= 1)):
                raise InputError(f"expected {len(names)} confidences in [0, 1], got shape "
                                 f"{conf.shape}", argument="confidence")
            object.__setattr__(self, "confidence", conf)

    def get(self, name: str) -> np.ndarray | None:
        """(2,) position of joint ``name``, or None when it is not placed."""
        if name not in self.names:
            return None
        p = self.positions[self.names.index(name)]
        return None if np.any(np.isnan(p)) else p

    def as_dict(self) -> dict[str, list[float]]:
        """``{name: [x, y]}`` for the placed joints."""
        return {n: [float(v) for v in p] for n, p in zip(self.names, self.positions, strict=True)
                if not np.any(np.isnan(p))}
