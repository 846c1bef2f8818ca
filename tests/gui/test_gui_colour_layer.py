"""Colour-layer painting (no widgets): brush, fill bounded by lines, undoable patches."""

from __future__ import annotations

import numpy as np
from sheetanim_gui.colour_layer import apply_patch, blank_layer, brush_patch, fill_patch


def _sheet():
    sheet = np.full((60, 80, 4), 255, np.uint8)
    sheet[10:50, 20] = sheet[10:50, 60] = sheet[10, 20:61] = sheet[49, 20:61] = (0, 0, 0, 255)
    return sheet


def test_fill_stays_inside_the_lines_and_undoes():
    sheet, layer = _sheet(), blank_layer(80, 60)
    patch = fill_patch(sheet, layer, (40, 30), (200, 0, 0, 255))
    apply_patch(layer, patch)
    painted = layer[..., 3] > 0
    assert painted[30, 40] and not painted[5, 5] and not painted[30, 70]
    # grown a pixel onto the lines, never past them
    assert painted[30, 20] and not painted[30, 18]
    apply_patch(layer, patch, undo=True)
    assert not layer.any()
    assert fill_patch(sheet, layer, (500, 5), (1, 2, 3, 255)) is None


def test_brush_paints_and_erases_along_its_path():
    layer = blank_layer(80, 60)
    patch = brush_patch(layer, [(10.5, 10.5), (30.5, 10.5)], 3, (0, 0, 255, 255))
    apply_patch(layer, patch)
    assert layer[10, 20, 3] == 255 and layer[10, 32, 3] == 255 and layer[20, 20, 3] == 0
    erase = brush_patch(layer, [(20.5, 10.5)], 2, (0, 0, 0, 0))
    apply_patch(layer, erase)
    assert layer[10, 20, 3] == 0 and layer[10, 12, 3] == 255
    assert patch.box[0] <= 8 and patch.box[2] >= 33
