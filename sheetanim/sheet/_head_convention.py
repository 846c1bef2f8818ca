"""The sheet's head joint in the template's convention: one conversion, for posing.

On a sheet the ``head`` joint is the middle of the face (where people click "head", where
AnimatedDrawings puts its ``neck``, where joint placement puts it) and the ``neck`` the
narrowest spot of the drawn neck, just under the chin. The template's ``head`` joint is the
skull's base, the pivot at the chin's height with the whole head above it. Posed on the
sheet's joints as they are, the template
put its skull's base on the face centre: the skull sat far too high (AnimatedDrawings char1:
the head's lowest row a tenth of the figure's height above the drawn neck) and the neck bone
took the lower face.

:func:`template_head_joints` puts the template's head joint where the skull's base is
drawn: just above the drawn neck, towards the head top. The neck joint stays the drawn neck
(moving it down towards the chest too made the clavicles' vertices bind to the neck on
chibi drawings). Registration poses the template on the converted joints; the sheet (and
what is drawn over it) keeps its own.
"""

from __future__ import annotations

import numpy as np

from sheetanim.sheet._views import ViewJoints

#: The skull's base this share of the way from the drawn neck (its narrowest spot) to the
#: head top. Measured on the bundled example and AnimatedDrawings char1, char2 and char4: the
#: registered head's lowest row (the chin) then lies 0.006-0.017 of the figure's height above
#: the drawn neck, as a chin does (0.1 put it on or just below the neck, so the neck bone sat
#: on the collar; the face centre as the skull's base, as before, left it 0.025-0.109 above).
SKULL_BASE_ABOVE_NECK = 0.15


def template_head_joints(joints: ViewJoints) -> ViewJoints:
    """``joints`` with ``head`` moved from the sheet's convention to the template's.

    Parameters
    ----------
    joints : ViewJoints
        One view's joints in the sheet's convention (``head`` the face centre, ``neck`` the
        drawn neck's narrowest spot), with ``neck`` and ``head_top`` placed.

    Returns
    -------
    ViewJoints
        ``head`` the skull's base, :data:`SKULL_BASE_ABOVE_NECK` of the way from the drawn
        neck to the head top; every other joint as given. Unchanged when ``neck``,
        ``head`` or ``head_top`` is not placed, or when ``head`` already lies no further
        than that from the neck (it is then taken as the skull's base).
    """
    drawn_neck, top, head = joints.get("neck"), joints.get("head_top"), joints.get("head")
    if drawn_neck is None or top is None or head is None:
        return joints
    axis = top - drawn_neck
    along = float(np.dot(head - drawn_neck, axis) / max(float(np.dot(axis, axis)), 1e-12))
    if along <= SKULL_BASE_ABOVE_NECK:
        # Already at or below the skull's base (a rig's own head joint, or one given at the
        # chin): it is the template's head joint; raising it would stretch the neck.
        return joints
    positions = np.array(joints.positions)
    positions[list(joints.names).index("head")] = (
        drawn_neck + SKULL_BASE_ABOVE_NECK * (top - drawn_neck))
    return ViewJoints(joints.view, joints.names, positions, confidence=joints.confidence)
