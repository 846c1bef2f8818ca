"""Read-only arrays, for the fields of frozen dataclasses."""

from __future__ import annotations

import numpy as np


def frozen_array(array, dtype=np.float64, *, copy: bool = True) -> np.ndarray:
    """A read-only copy of ``array`` as ``dtype``, so a frozen dataclass stays frozen.

    Parameters
    ----------
    array : array_like
        The values.
    dtype : dtype, optional
        Type of the result; None keeps the array's own.
    copy : bool, optional
        False for arrays made for the dataclass and handed over, such as a render pass's
        buffers every frame: ``array`` itself (converted only when its type differs) is made
        read-only, not copied.

    Returns
    -------
    numpy.ndarray
        Read-only.
    """
    out = np.array(array, dtype=dtype) if copy else np.asarray(array, dtype=dtype)
    out.setflags(write=False)
    return out
