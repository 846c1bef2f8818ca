"""A frame's colour regions as curves that share their borders, for vector output.

The colour layer is the drawing's texture sampled on the posed surface (one render pass).
Its regions are the drawing's flat fills as the surface carries them, so they are found
from the drawing once and looked up per pixel:

1. **Palette, at set-up** (:meth:`RegionPalette.from_images`): the texture's images
   quantised to 4 bits a channel; the most common colours, each at least ``merge_delta_e``
   (CIE76) from those already taken and covering at least ``min_share`` of the pixels, are
   the palette, painted as drawn (the colour of their own bin), and every 4-bit colour maps
   to the nearest of them in Lab (a 4096-entry lookup table).
2. **Labels, per frame**: each covered pixel's palette index by the table, then a 5 px
   median against the speckle of blended fills (the silhouette stays the render's), and
   pieces under ``MIN_PIECE_PX`` pixels join the region round them.
3. **Arrangement**: the label image traced once along the cracks between pixels
   (:func:`sheetanim.render._region_tracing.trace_chains`): every border between two
   regions is one chain, cut where three regions meet.
4. **Curves**: each chain simplified once (staircases to slopes, then Douglas-Peucker) and
   fitted with cubic Béziers; each region's outline is its chains joined end to end (a chain
   walked backwards for the region on its other side), so neighbours share every point and
   handle and no seam can open between them.

Regions are painted over an underlay, the whole silhouette in the largest region's colour:
antialiasing renderers blend the two sides of a shared border each at half coverage, which
lets the paper show through faintly (conflation); over the underlay it shows figure colour.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.render._region_tracing import (
    absorb_specks,
    bezier_handles,
    colour_histogram,
    covered_box,
    link_loops,
    palette_labels,
    simplify_chains,
    take_filtered,
    trace_chains,
)

#: Colours a palette holds at most.
MAX_COLOURS = 64
#: Median filter over the labels, pixels (odd).
SPECKLE_PX = 5
#: Pieces of a region smaller than this join the region round them, pixels.
MIN_PIECE_PX = 24


@dataclass(frozen=True, eq=False)
class RegionPalette:
    """The drawing's fill colours and which of them each 4-bit colour belongs to.

    Parameters
    ----------
    colours : (P, 3) uint8
        RGB as drawn.
    lookup : (4096,) int32
        Palette index of each 4-bit colour ``(r >> 4) << 8 | (g >> 4) << 4 | b >> 4``.
    """

    colours: np.ndarray
    lookup: np.ndarray

    def __post_init__(self) -> None:
        colours = np.asarray(self.colours)
        lookup = np.asarray(self.lookup)
        if (colours.dtype != np.uint8 or colours.ndim != 2 or colours.shape[1] != 3
                or not 1 <= len(colours) <= MAX_COLOURS):
            raise InputError(f"expected (P, 3) uint8 colours, 1 <= P <= {MAX_COLOURS}",
                             argument="colours")
        if lookup.shape != (4096,) or lookup.min() < 0 or lookup.max() >= len(colours):
            raise InputError("expected 4096 palette indices", argument="lookup")
        object.__setattr__(self, "colours", frozen_array(colours, np.uint8))
        object.__setattr__(self, "lookup", frozen_array(lookup, np.int32))

    @classmethod
    def from_images(cls, images: Sequence[np.ndarray], *, min_share: float = 0.001,
                    merge_delta_e: float = 8.0) -> RegionPalette:
        """The palette of a texture's images (see the module's notes).

        Parameters
        ----------
        images : sequence of (h, w, 3) uint8
            RGB, every pixel a fill (:func:`sheetanim.appearance.fill_image`).
        min_share : float
            Least share of all pixels a palette colour's 4-bit bin covers.
        merge_delta_e : float
            Least CIE76 distance between two palette colours.
        """
        pixels = [np.asarray(i).reshape(-1, 3) for i in images]
        if not pixels or any(p.dtype != np.uint8 or not len(p) for p in pixels):
            raise InputError("expected (h, w, 3) uint8 images", argument="images")
        rgb = np.ascontiguousarray(np.concatenate(pixels))
        counts, means = colour_histogram(rgb)
        lab = _lab(means)
        chosen: list[int] = []
        for key in np.argsort(-counts, kind="stable"):
            if counts[key] < min_share * len(rgb) and chosen:
                break
            if all(np.linalg.norm(lab[key] - lab[k]) >= merge_delta_e for k in chosen):
                chosen.append(int(key))
                if len(chosen) == MAX_COLOURS:
                    break
        centres = _lab((np.stack(np.unravel_index(np.arange(4096), (16, 16, 16)), 1) * 16
                        + 8).astype(np.float64))
        seen = counts > 0  # colours that occur keep their own mean, the rest their centre
        centres[seen] = lab[seen]
        distance = ((centres[:, None, :] - lab[chosen][None, :, :]) ** 2).sum(axis=2)
        return cls(np.rint(means[chosen]).astype(np.uint8),
                   np.argmin(distance, axis=1).astype(np.int32))

    def labels(self, colour: np.ndarray) -> tuple[np.ndarray, tuple[int, int]]:
        """The colour layer's palette indices inside its drawn box.

        Parameters
        ----------
        colour : (H, W, 4) uint8
            Straight RGBA; alpha below 128 is outside.

        Returns
        -------
        labels : (h, w) int32
            ``-1`` outside; the box is the covered pixels' bounding box.
        origin : (2,) int
            (x, y) of the box's top-left pixel.
        """
        layer = np.asarray(colour)
        if layer.dtype != np.uint8 or layer.ndim != 3 or layer.shape[2] != 4:
            raise InputError(f"expected an (H, W, 4) uint8 layer, got {layer.dtype} "
                             f"{layer.shape}", argument="colour")
        labels, origin, _ = self._labels_and_area(layer)
        return labels, origin

    def _labels_and_area(self, layer: np.ndarray):
        """:meth:`labels` and the pixels of each palette colour, (P,) int64."""
        box = covered_box(np.ascontiguousarray(layer[..., 3]))
        labels = palette_labels(layer, self.lookup, box)
        filtered = (cv2.medianBlur((labels + 1).astype(np.uint8), SPECKLE_PX) if labels.size
                    else np.zeros(labels.shape, np.uint8))
        take_filtered(labels, filtered)
        absorb_specks(labels, MIN_PIECE_PX)
        area = np.bincount(labels[labels >= 0].ravel(), minlength=len(self.colours))
        return labels, (int(box[0]), int(box[1])), area[:len(self.colours)]


def _lab(rgb: np.ndarray) -> np.ndarray:
    """(n, 3) float64 CIE Lab of (n, 3) RGB in 0..255."""
    image = (np.asarray(rgb, np.float32) / 255.0).reshape(-1, 1, 3)
    return cv2.cvtColor(image, cv2.COLOR_RGB2Lab).reshape(-1, 3).astype(np.float64)


@dataclass(frozen=True, eq=False)
class RegionOutlines:
    """A frame's colour regions: shared Bézier chains, and each region's loops of them.

    Parameters
    ----------
    points : (M, 2) float64
        Every chain's points, concatenated; frame pixels, pixel-corner frame (x right,
        y down). A closed chain repeats its first point at its end.
    handles : (M, 4) float64
        Row ``i``: the Bézier handle leaving point ``i`` and the one arriving at point
        ``i + 1`` (unused on a chain's last point).
    offsets : (C + 1,) int64
        Chain ``c`` is ``points[offsets[c]:offsets[c + 1]]``.
    loops : (K,) int64
        The chains of every loop, in order: ``c`` walks chain ``c`` forwards, ``~c``
        (``-c - 1``) backwards.
    loop_offsets : (L + 1,) int64
        Loop ``k`` is ``loops[loop_offsets[k]:loop_offsets[k + 1]]``.
    region_offsets : (R + 1,) int64
        Region ``r``'s loops are ``loop_offsets[region_offsets[r]:region_offsets[r + 1]]``:
        its outlines and holes (fill with the even-odd rule).
    colours : (R, 3) uint8
        Each region's RGB, in painting order. Region 0 is the underlay: the whole
        silhouette, in the colour of the largest region (region 1).
    """

    points: np.ndarray
    handles: np.ndarray
    offsets: np.ndarray
    loops: np.ndarray
    loop_offsets: np.ndarray
    region_offsets: np.ndarray
    colours: np.ndarray

    def __post_init__(self) -> None:
        # Made for the dataclass by region_outlines every frame: frozen, not copied.
        for name, dtype in (("points", np.float64), ("handles", np.float64),
                            ("offsets", np.int64), ("loops", np.int64),
                            ("loop_offsets", np.int64), ("region_offsets", np.int64),
                            ("colours", np.uint8)):
            object.__setattr__(self, name, frozen_array(getattr(self, name), dtype,
                                                        copy=False))
        if (self.points.shape[1:] != (2,) or self.handles.shape != (len(self.points), 4)
                or len(self.region_offsets) != len(self.colours) + 1):
            raise InputError("expected (M, 2) points, (M, 4) handles and one colour a region",
                             argument="regions")

    def __len__(self) -> int:
        return len(self.colours)

    def region_loops(self, region: int) -> list[np.ndarray]:
        """Region ``region``'s loops, each a (k,) int64 array of signed chain indices."""
        a, b = self.region_offsets[region], self.region_offsets[region + 1]
        return [self.loops[self.loop_offsets[k]:self.loop_offsets[k + 1]]
                for k in range(a, b)]

    def polygons(self, region: int, samples: int = 8) -> list[np.ndarray]:
        """Region ``region``'s loops as (n, 2) float64 polygons, curves sampled."""
        t = np.linspace(0.0, 1.0, samples, endpoint=False)[1:, None]
        out = []
        for loop in self.region_loops(region):
            parts = []
            for ref in loop:
                c = int(ref) if ref >= 0 else int(~ref)
                a, b = self.offsets[c], self.offsets[c + 1]
                p, h = self.points[a:b], self.handles[a:b - 1]
                curve = [p[:1]]
                for j in range(b - a - 1):
                    p0, c1, c2, p1 = p[j], h[j, :2], h[j, 2:], p[j + 1]
                    curve.append((1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * c1
                                 + 3 * (1 - t) * t ** 2 * c2 + t ** 3 * p1)
                    curve.append(p1[None])
                points = np.concatenate(curve)
                parts.append(points if ref >= 0 else points[::-1])
            out.append(np.concatenate(parts))
        return out


def region_outlines(colour: np.ndarray, palette: RegionPalette, *,
                    tolerance_px: float = 0.8, corner_degrees: float = 60.0
                    ) -> RegionOutlines | None:
    """A colour layer's regions by ``palette``, as shared curves (see the module's notes).

    Parameters
    ----------
    colour : (H, W, 4) uint8
        The frame's colour layer, straight RGBA.
    palette : RegionPalette
        Of the texture the layer was sampled from.
    tolerance_px : float
        Furthest a simplified border strays from the pixel border's slope.
    corner_degrees : float
        Turns sharper than this stay corners; gentler ones are smoothed.

    Returns
    -------
    RegionOutlines or None
        None where the layer covers no pixel.
    """
    layer = np.asarray(colour)
    if layer.dtype != np.uint8 or layer.ndim != 3 or layer.shape[2] != 4:
        raise InputError(f"expected an (H, W, 4) uint8 layer, got {layer.dtype} "
                         f"{layer.shape}", argument="colour")
    labels, (x0, y0), area = palette._labels_and_area(layer)
    if not area.any():
        return None
    corners, offsets_in, left, right, closed = trace_chains(labels)
    points, offsets = simplify_chains(corners, offsets_in, closed, float(tolerance_px))
    handles = bezier_handles(points, offsets, closed, float(np.cos(np.radians(corner_degrees))))
    # Corners count from the padded image's corner: one pixel left of and above the box.
    shift = np.array([x0 - 1.0, y0 - 1.0])
    points = points + shift
    handles = handles + np.tile(shift, 2)
    order = np.array([k for k in np.argsort(-area, kind="stable") if area[k]], np.int32)
    loops, loop_offsets, region_offsets = link_loops(corners, offsets_in, left, right,
                                                     np.concatenate([[-1], order]).astype(
                                                         np.int32))
    colours = palette.colours[np.concatenate([order[:1], order])]
    return RegionOutlines(points, handles, offsets, loops, loop_offsets, region_offsets,
                          colours)
