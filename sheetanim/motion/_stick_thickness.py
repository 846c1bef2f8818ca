"""Depth signs read from thickness contrast: extra strokes mean nearer (Mao et al. 4.3).

A figure's thickness counts the strokes over each joint and the bone ending at it. Where a
bone's two ends differ, the thicker end is the nearer one; where they do not, a hip or
shoulder thicker than its opposite (the paper's groups G6 and G7: pelvis and shoulder line)
is nearer than it, so its bone from the trunk comes toward the viewer and the other's goes
away.
"""

from __future__ import annotations

import numpy as np

from sheetanim.motion._stick_figure import StickFigure

_PAIRS = (("left_hip", "right_hip"), ("left_shoulder", "right_shoulder"))


def thickness_signs(figure: StickFigure) -> np.ndarray:
    """(n,) int8: +1 where a bone comes toward the viewer, -1 away, 0 where no cue says."""
    t = figure.thickness
    parents = figure.parents
    signs = np.zeros(len(figure), np.int8)
    has = parents >= 0
    signs[has] = np.sign(t[has] - t[parents[has]])
    for left, right in _PAIRS:
        a, b = figure.index(left), figure.index(right)
        contrast = int(np.sign(t[a] - t[b]))
        if contrast and parents[a] == parents[b]:
            signs[a] = signs[a] or contrast
            signs[b] = signs[b] or -contrast
    return signs
