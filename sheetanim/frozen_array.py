"""Read-only copies of arrays, for the fields of frozen dataclasses."""

from __future__ import annotations

import numpy as np


def frozen_array(array, dtype=np.float64) -> np.ndarray:
    """A read-only copy of ``array`` as ``dtype``, so a frozen dataclass stays frozen."""
    out = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out
