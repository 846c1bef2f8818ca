"""Seconds spent per stage, for the ``timings`` and ``stages`` dicts that runs report."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def timed(timings: dict[str, float], key: str) -> Iterator[None]:
    """Add the wall-clock seconds the ``with`` block takes to ``timings[key]``.

    The key starts at 0 when missing. A block left by an exception adds nothing: a run that
    fails reports no timings.

    Parameters
    ----------
    timings : dict of str to float
        Seconds per stage, updated in place.
    key : str
        The stage the block belongs to.
    """
    start = time.perf_counter()
    yield
    timings[key] = timings.get(key, 0.0) + time.perf_counter() - start
