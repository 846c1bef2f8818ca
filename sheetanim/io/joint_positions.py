"""Joint positions as ``.npz`` (serialisation only)."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import write_atomically


def write_joint_positions(path: str | os.PathLike, positions: np.ndarray,
                          joint_names: Sequence[str], fps: float) -> None:
    """Write arrays ``positions`` (frames, joints, 3) metres Y up, ``joint_names`` and ``fps``.

    Parameters
    ----------
    path : str or PathLike
    positions : (F, J, 3) float64
    joint_names : sequence of str, length J
    fps : float
    """
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 3 or positions.shape[1:] != (len(joint_names), 3):
        raise InputError(f"expected (frames, {len(joint_names)}, 3), got {positions.shape}",
                         argument="positions", path=path)
    write_atomically(path, lambda f: np.savez(f, positions=positions,
                                              joint_names=np.array(joint_names), fps=fps))


def read_joint_positions(path: str | os.PathLike) -> tuple[np.ndarray, tuple[str, ...], float]:
    """Read what :func:`write_joint_positions` wrote: positions, joint names, fps."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return (data["positions"], tuple(str(n) for n in data["joint_names"]),
                    float(data["fps"]))
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"expected a joint-positions .npz with positions, joint_names and fps "
                         f"({exc})", path=path) from exc
