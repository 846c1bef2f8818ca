"""Strokes: the animator's drawn lines, and their capture against the sheet's contour curve.

SheetAnim section 5.2: each style stroke drawn over the model sheet is tied to the part of the
character's contour curve it runs along, so every frame's boundary curves can be redrawn with
the same strokes. Coordinates are pixels of the image the strokes were drawn on (x right,
y down).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array


@dataclass(frozen=True, eq=False)
class Stroke:
    """One drawn stroke.

    Parameters
    ----------
    points : (n, 2) float64
        Samples along the stroke in drawing order, pixels; n >= 2, all finite.
    pressure : (n,) float64
        Pen pressure per sample in [0, 1]; the drawn width is ``width * pressure``.
    width : float
        Width at full pressure, pixels.
    colour : (4,) float64
        RGBA in [0, 1].
    """

    points: np.ndarray
    pressure: np.ndarray
    width: float = 2.0
    colour: np.ndarray = (0.1, 0.1, 0.12, 1.0)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        pts = array_of_shape(frozen_array(self.points), ("n", 2), "points", finite=True,
                             min_len=2, what="points")
        pressure = frozen_array(self.pressure)
        colour = frozen_array(self.colour)
        if pressure.shape != (len(pts),) or not np.all((pressure >= 0) & (pressure <= 1)):
            raise InputError(f"expected ({len(pts)},) pressures in [0, 1]", argument="pressure")
        if not (np.isfinite(self.width) and self.width > 0):
            raise InputError(f"expected a positive width, got {self.width}", argument="width")
        if colour.shape != (4,) or not np.all((colour >= 0) & (colour <= 1)):
            raise InputError("expected RGBA in [0, 1]", argument="colour")
        for name, value in (("points", pts), ("pressure", pressure), ("colour", colour)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "width", float(self.width))

    @classmethod
    def from_points(cls, points, width: float = 2.0, colour=(0.1, 0.1, 0.12, 1.0)) -> Stroke:
        """A stroke at constant full pressure."""
        pts = np.asarray(points, dtype=np.float64)
        return cls(pts, np.ones(len(pts)), width, colour)

    @cached_property
    def length(self) -> float:
        """Arc length, pixels."""
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())

    def with_samples(self, points: np.ndarray, pressure: np.ndarray) -> Stroke:
        """The stroke's width and colour on new samples, without the checks.

        For samples sheetanim derives from a checked stroke (moved, pushed or cut: finite
        points, a slice of its pressures), where the checks would cost more than the work: a
        frame builds a hundred such strokes. The arrays are kept (made read-only), not copied.

        Parameters
        ----------
        points : (m >= 2, 2) float64
        pressure : (m,) float64
        """
        stroke = object.__new__(Stroke)
        for name, value in (("points", points), ("pressure", pressure)):
            value = np.asarray(value, dtype=np.float64)
            value.setflags(write=False)
            object.__setattr__(stroke, name, value)
        object.__setattr__(stroke, "width", self.width)
        object.__setattr__(stroke, "colour", self.colour)
        return stroke

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> Stroke:
        """The stroke moved rigidly: ``rotation (2, 2) @ p + translation (2,)``."""
        return Stroke(self.points @ np.asarray(rotation).T + translation, self.pressure,
                      self.width, self.colour)


@dataclass(frozen=True, eq=False)
class CapturedStroke:
    """A style stroke with its capture attributes (SheetAnim section 5.2).

    Parameters
    ----------
    stroke : Stroke
        The stroke S_i with samples s_ij.
    segment_start : int
        Index on the style's contour samples where the stroke's contour segment C_i starts.
    segment_length : int
        Number of contour samples in C_i; the segment runs forward (wrapping around the
        closed contour) from ``segment_start``.
    sample_indices : (n,) int64
        n_ij: for each stroke sample, the index within C_i (0 .. segment_length - 1) of the
        contour sample it lies closest to.
    overlap : float
        O_i: contour samples shared with the previously drawn stroke, 0 when none.
    sample_positions : (n,) float64, optional
        Where each stroke sample projects onto C_i, in fractional segment samples
        (0 .. segment_length - 1, within half a sample of n_ij); default ``sample_indices``.
        At a coarse contour spacing many stroke samples share one n_ij, and equation (8)'s
        push is interpolated at these positions so a stroke stays smooth.
    """

    stroke: Stroke
    segment_start: int
    segment_length: int
    sample_indices: np.ndarray
    overlap: float = 0.0
    sample_positions: np.ndarray | None = None

    def __post_init__(self) -> None:
        idx = frozen_array(self.sample_indices, np.int64)
        if idx.shape != (len(self.stroke.points),):
            raise InputError(f"expected ({len(self.stroke.points)},) indices",
                             argument="sample_indices")
        if self.segment_length < 2 or idx.min() < 0 or idx.max() >= self.segment_length:
            raise InputError("expected indices within a segment of at least 2 samples",
                             argument="sample_indices")
        object.__setattr__(self, "sample_indices", idx)
        positions = idx if self.sample_positions is None else self.sample_positions
        positions = frozen_array(positions)
        if positions.shape != idx.shape or not np.all(np.abs(positions - idx) <= 1.0):
            raise InputError("expected one position per sample, within a sample of its index",
                             argument="sample_positions")
        object.__setattr__(self, "sample_positions",
                           frozen_array(np.clip(positions, 0.0, self.segment_length - 1)))


@dataclass(frozen=True, eq=False)
class StrokeStyle:
    """Everything captured from strokes drawn over one view of the sheet.

    Parameters
    ----------
    contour : (m, 2) float64
        The view's closed contour curve resampled at ``spacing``; C_i index into it.
    spacing : float
        Sample spacing along the contour (and along boundary curves at synthesis), pixels.
    strokes : tuple of CapturedStroke
        The style strokes, in drawing order.
    average_overlap : float
        O_avg, in contour samples.
    details : tuple of Stroke
        Strokes drawn away from the contour (glasses, pockets): not style strokes.
    break_penalty : float, optional
        The style's own b_p (equation 5), px^3 (a squared distance integrated along the
        curve; :func:`sheetanim.strokes._synthesis.sample_penalty`); None uses the synthesis
        default. Calibrated styles carry the value that gives their stroke lengths.
    """

    contour: np.ndarray
    spacing: float
    strokes: tuple[CapturedStroke, ...]
    average_overlap: float = 0.0
    details: tuple[Stroke, ...] = ()
    break_penalty: float | None = None

    def __post_init__(self) -> None:
        contour = array_of_shape(frozen_array(self.contour), ("m", 2), "contour", min_len=3,
                                 what="closed contour")
        if not self.spacing > 0:
            raise InputError("expected a positive spacing", argument="spacing")
        object.__setattr__(self, "contour", contour)
        object.__setattr__(self, "strokes", tuple(self.strokes))
        object.__setattr__(self, "details", tuple(self.details))
        if self.break_penalty is not None:
            if not (np.isfinite(self.break_penalty) and self.break_penalty >= 0):
                raise InputError(f"expected a non-negative break penalty, got "
                                 f"{self.break_penalty!r}", argument="break_penalty")
            object.__setattr__(self, "break_penalty", float(self.break_penalty))

    def scaled(self, factor: float) -> StrokeStyle:
        """The style at another pixel scale.

        (capture is scale-covariant: the contour, spacing, stroke samples and widths scale by
        ``factor``, b_p (px^3) by ``factor**3``; indices into the contour and overlaps in samples
        stay).
        """
        if not (np.isfinite(factor) and factor > 0):
            raise InputError(f"expected a positive scale factor, got {factor!r}",
                             argument="factor")

        def scale(stroke: Stroke) -> Stroke:
            return Stroke(stroke.points * factor, stroke.pressure, stroke.width * factor,
                          stroke.colour)

        captured = tuple(CapturedStroke(scale(c.stroke), c.segment_start, c.segment_length,
                                        c.sample_indices, c.overlap, c.sample_positions)
                         for c in self.strokes)
        penalty = None if self.break_penalty is None else self.break_penalty * factor ** 3
        return StrokeStyle(self.contour * factor, self.spacing * factor, captured,
                           self.average_overlap, tuple(scale(s) for s in self.details),
                           penalty)

    def segment(self, stroke: CapturedStroke) -> np.ndarray:
        """(segment_length, 2) float64: the contour samples C_i of a captured stroke."""
        idx = (stroke.segment_start + np.arange(stroke.segment_length)) % len(self.contour)
        return self.contour[idx]
