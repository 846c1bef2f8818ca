"""numpy image <-> QImage conversions (copies, so the arrays may change afterwards)."""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QImage


def qimage(array: np.ndarray) -> QImage:
    """A QImage copy of an (H, W, 3) RGB or (H, W, 4) RGBA (straight alpha) uint8 array."""
    array = np.ascontiguousarray(array, dtype=np.uint8)
    h, w = array.shape[:2]
    fmt = QImage.Format.Format_RGBA8888 if array.shape[2] == 4 else QImage.Format.Format_RGB888
    return QImage(array.data, w, h, array.strides[0], fmt).copy()


def rgb_array(image: QImage) -> np.ndarray:
    """(H, W, 3) uint8 RGB copy of a QImage."""
    image = image.convertToFormat(QImage.Format.Format_RGB888)
    h, w = image.height(), image.width()
    data = np.frombuffer(image.constBits(), np.uint8, count=image.bytesPerLine() * h)
    return data.reshape(h, image.bytesPerLine())[:, :w * 3].reshape(h, w, 3).copy()
