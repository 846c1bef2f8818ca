"""SVG frames (serialisation only): colour regions as filled paths under the strokes.

A frame's document is :func:`sheetanim.io.svg_writer.format_strokes_svg`'s with a
``<g id="colour">`` group before the strokes: one ``<path>`` per colour region of a
:class:`sheetanim.render.RegionOutlines` (made by :func:`sheetanim.render.region_outlines`),
cubic Béziers (``C``), even-odd fill, no stroke. The first path, ``id="underlay"``, is the
whole silhouette in the largest region's colour (so antialiased seams between regions show
figure colour, not paper); then ``region1``, ``region2``... Neighbouring regions are written
from the same chains, one of them backwards, so their borders are the very same numbers.

Coordinates are written with one decimal (a tenth of a pixel), all regions' in one pass
(:func:`sheetanim.io._svg_numbers.region_path_data`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

from sheetanim.io._svg_numbers import region_path_data
from sheetanim.io.atomic import atomic_path
from sheetanim.io.svg_writer import format_strokes_svg
from sheetanim.strokes import Stroke

if TYPE_CHECKING:
    from sheetanim.render import RegionOutlines

def region_paths(regions: RegionOutlines) -> list[str]:
    """The ``<path>`` elements of the colour group, underlay first."""
    if not len(regions.points):
        return []
    data, starts = region_path_data(regions.points, regions.handles, regions.offsets,
                                    regions.loops, regions.loop_offsets,
                                    regions.region_offsets)
    text = data.tobytes().decode("ascii")
    elements = []
    for region in range(len(regions)):
        if starts[region] == starts[region + 1]:
            continue
        r, g, b = (int(v) for v in regions.colours[region])
        name = "underlay" if region == 0 else f"region{region}"
        elements.append(f'    <path id="{name}" d="{text[starts[region]:starts[region + 1]]}" '
                        f'fill="#{r:02x}{g:02x}{b:02x}" fill-rule="evenodd" stroke="none"/>')
    return elements


def format_frame_svg(strokes: Sequence[Stroke], size: tuple[int, int],
                     regions: RegionOutlines | None = None) -> str:
    """One frame as SVG: colour regions (filled paths) under the strokes (paths)."""
    text = format_strokes_svg(strokes, size)
    if regions is None:
        return text
    lines = ['  <g id="colour">', *region_paths(regions), "  </g>"]
    marker = '  <g id="strokes">'
    return text.replace(marker, "\n".join(lines) + "\n" + marker, 1)


def write_frame_svg(path: str | os.PathLike, strokes: Sequence[Stroke], size: tuple[int, int],
                    regions: RegionOutlines | None = None) -> None:
    """Write :func:`format_frame_svg`'s document atomically."""
    text = format_frame_svg(strokes, size, regions)
    with atomic_path(path, suffix=".svg") as tmp:
        tmp.write_text(text, encoding="utf-8")
