"""Shape checks of array arguments, with one message format for a wrong shape.

Every stage refuses a malformed array at function entry with an
:class:`~sheetanim.errors.InputError` that names the argument and the expected shape; this
module holds the check so that the message reads the same everywhere.
"""

from __future__ import annotations

from os import PathLike

import numpy as np
from numpy.typing import DTypeLike

from sheetanim.errors import InputError


def array_of_shape(value, shape: tuple[int | str, ...], argument: str, *,
                   dtype: DTypeLike = np.float64, finite: bool = False, min_len: int = 0,
                   what: str = "array", path: str | PathLike | None = None) -> np.ndarray:
    """Return ``value`` as an array of ``shape``, or raise naming what was expected.

    Parameters
    ----------
    value : array_like
        The argument to check.
    shape : tuple of int or str
        Expected shape: an int is an exact axis length, a str (``"n"``, ``"V"``) names an
        axis of any length in the message.
    argument : str
        Name of the argument, for the error.
    dtype : dtype, optional
        Type to convert to (``np.asarray``: no copy when ``value`` already has it).
    finite : bool, optional
        Also require every entry to be finite.
    min_len : int, optional
        Least length of the first axis; the message says ``(n >= min_len, ...)``.
    what : str, optional
        What the array holds (``"points"``), for the message.
    path : str or PathLike, optional
        File the value came from, for the error.

    Returns
    -------
    numpy.ndarray
        ``value`` as ``dtype``, of ``shape``.

    Raises
    ------
    InputError
        When the shape, the first axis' length or (with ``finite``) a value is wrong.
    """
    out = np.asarray(value, dtype=dtype)
    fits = (out.ndim == len(shape)
            and all(isinstance(want, str) or got == want
                    for got, want in zip(out.shape, shape, strict=True))
            and (out.ndim == 0 or len(out) >= min_len))
    if not fits or (finite and not np.all(np.isfinite(out))):
        axes = [str(axis) for axis in shape]
        if min_len and axes:
            axes[0] = f"{axes[0]} >= {min_len}"
        expected = "(" + ", ".join(axes) + ("," if len(axes) == 1 else "") + ")"
        raise InputError(f"expected {'finite ' if finite else ''}{expected} {what}, got shape "
                         f"{out.shape}", argument=argument, path=path)
    return out
