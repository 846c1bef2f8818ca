"""Numbers for SVG path data, written for a whole array at once (numba kernels).

Formatting floats one at a time in Python costs about a microsecond each, which for a
frame's strokes and colour regions (tens of thousands of coordinates) was most of the time
an SVG frame took. These kernels write the ASCII digits straight into a byte buffer.

Numbers are rounded to ``decimals`` digits (half to even) and written without trailing
zeros or a trailing point (``2.5``, ``3``, ``-0.125``), never as ``-0``: the text
``f"{v:.{decimals}f}".rstrip("0").rstrip(".")`` gives, but for ties of the scaled value's
rounding.
"""

from __future__ import annotations

import numba
import numpy as np

#: Characters one number takes at most besides its decimals: separator, sign, seven digits
#: (values under 10 million), point.
_NUMBER_CHARS = 10


@numba.njit(cache=True, nogil=True)
def _write(buffer, pos, value, decimals):
    """Write ``value`` at ``buffer[pos:]``; returns the position after it."""
    scale = 10 ** decimals
    scaled = np.int64(np.rint(value * scale))
    if scaled < 0:
        buffer[pos] = 45  # '-'
        pos += 1
        scaled = -scaled
    whole, fraction = scaled // scale, scaled % scale
    start = pos
    while True:
        buffer[pos] = 48 + whole % 10
        pos += 1
        whole //= 10
        if whole == 0:
            break
    buffer[start:pos] = buffer[start:pos][::-1].copy()
    digits = decimals
    while digits > 0 and fraction % 10 == 0:
        fraction //= 10
        digits -= 1
    if digits:
        buffer[pos] = 46  # '.'
        for k in range(digits - 1, -1, -1):
            buffer[pos + 1 + k] = 48 + fraction % 10
            fraction //= 10
        pos += 1 + digits
    return pos


@numba.njit(cache=True, nogil=True)
def _numbers(values, decimals):
    buffer = np.empty(len(values) * (_NUMBER_CHARS + decimals) + 1, np.uint8)
    pos = 0
    for i in range(len(values)):
        if i:
            buffer[pos] = 32
            pos += 1
        pos = _write(buffer, pos, values[i], decimals)
    return buffer[:pos]


def format_numbers(values: np.ndarray, decimals: int = 3) -> str:
    """Numbers separated by single spaces (``"1.5 -2 0.125"``).

    Parameters
    ----------
    values : array of float
        Read in order (flattened); finite, ``|v| < 10**7``.
    decimals : int
    """
    flat = np.ascontiguousarray(values, np.float64).ravel()
    return _numbers(flat, int(decimals)).tobytes().decode("ascii")


@numba.njit(cache=True, nogil=True)
def _segments(buffer, pos, points, handles, a, b, forward):
    """A chain's cubic segments (``x1 y1 x2 y2 x y`` each), forwards or backwards."""
    count = b - a - 1
    for k in range(count):
        j = a + k if forward else b - 2 - k
        first, second = (0, 2) if forward else (2, 0)
        end = j + 1 if forward else j
        for value in (handles[j, first], handles[j, first + 1], handles[j, second],
                      handles[j, second + 1], points[end, 0], points[end, 1]):
            buffer[pos] = 32
            pos = _write(buffer, pos + 1, value, 1)
    return pos


@numba.njit(cache=True, nogil=True)
def region_path_data(points, handles, offsets, loops, loop_offsets, region_offsets):
    """Every region's path data (``M x y C ... Z`` a loop), one decimal.

    Arguments as :class:`sheetanim.render.RegionOutlines` holds them. Returns the ASCII
    bytes and ``(R + 1,)`` offsets of each region's data in them.
    """
    numbers = 2 * (6 * len(points) + 2 * len(loop_offsets))
    buffer = np.empty(numbers * (_NUMBER_CHARS + 1) + 8 * len(loop_offsets) + 16, np.uint8)
    starts = np.zeros(len(region_offsets), np.int64)
    pos = 0
    for r in range(len(region_offsets) - 1):
        starts[r] = pos
        for k in range(region_offsets[r], region_offsets[r + 1]):
            first = loops[loop_offsets[k]]
            c = first if first >= 0 else ~first
            start = offsets[c] if first >= 0 else offsets[c + 1] - 1
            if pos > starts[r]:
                buffer[pos] = 32
                pos += 1
            buffer[pos] = 77  # 'M'
            buffer[pos + 1] = 32
            pos = _write(buffer, pos + 2, points[start, 0], 1)
            buffer[pos] = 32
            pos = _write(buffer, pos + 1, points[start, 1], 1)
            buffer[pos] = 32
            buffer[pos + 1] = 67  # 'C'
            pos += 2
            for i in range(loop_offsets[k], loop_offsets[k + 1]):
                ref = loops[i]
                c = ref if ref >= 0 else ~ref
                pos = _segments(buffer, pos, points, handles, offsets[c], offsets[c + 1],
                                ref >= 0)
            buffer[pos] = 32
            buffer[pos + 1] = 90  # 'Z'
            pos += 2
    starts[len(region_offsets) - 1] = pos
    return buffer[:pos], starts
