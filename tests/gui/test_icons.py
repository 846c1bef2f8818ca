"""The toolbar icons drawn in code: undo and redo read as such (not back/forward arrows)."""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QImage
from sheetanim_gui.icons import icon


def _pixels(qicon) -> np.ndarray:
    """(48, 48) alpha of the icon's 48 px image."""
    image = qicon.pixmap(48, 48).toImage().convertToFormat(QImage.Format.Format_RGBA8888)
    return np.array(image.constBits(), np.uint8).reshape(48, 48, 4)[..., 3].copy()


def test_undo_and_redo_are_hooked_arrows_mirrored(window):
    undo, redo = _pixels(icon("undo")), _pixels(icon("redo"))
    assert (undo > 0).sum() > 60  # drawn
    assert np.abs(undo.astype(int) - redo[:, ::-1]).max() <= 40  # mirror images
    assert (undo[:, :24] > 0).sum() != (undo[:, 24:] > 0).sum()  # not symmetric itself
    # The arrowhead at the upper left, the hook's end at the lower right.
    assert undo[:24, :24].sum() > undo[24:, :24].sum()
    assert np.array_equal(_pixels(window.controls.actions["undo"].icon()), undo)
    assert np.array_equal(_pixels(window.controls.actions["redo"].icon()), redo)
