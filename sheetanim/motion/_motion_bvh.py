"""Convert a :class:`~sheetanim.motion.Motion` into BVH content (and so into a file)."""

from __future__ import annotations

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData
from sheetanim.motion._bvh_kinematics import euler_from_quaternions
from sheetanim.motion._motion import Motion
from sheetanim.skeleton import END_JOINTS

_AXIS_CHANNEL = {"X": "Xrotation", "Y": "Yrotation", "Z": "Zrotation"}


def motion_to_bvh(motion: Motion, *, rotation_order: str = "ZXY",
                  units_per_metre: float = 100.0) -> BvhData:
    """BVH content for a motion: one joint per skeleton joint, rotations as continuous Euler.

    Parameters
    ----------
    motion : Motion
    rotation_order : str
        Channel order of every joint's rotations, e.g. ``'ZXY'``.
    units_per_metre : float
        File units; 100 writes centimetres, the most common BVH unit.

    Returns
    -------
    BvhData
        The root has 6 channels, every other joint 3; chain-end joints get an End Site that
        continues their parent's bone by a tenth, so importers show a bone for them.
    """
    if units_per_metre <= 0:
        raise InputError("expected a positive scale", argument="units_per_metre")
    sk = motion.skeleton
    angles = euler_from_quaternions(motion.rotations, rotation_order)  # (F, J, 3)
    rot_channels = tuple(_AXIS_CHANNEL[a] for a in rotation_order)
    channels = [("Xposition", "Yposition", "Zposition") + rot_channels]
    channels += [rot_channels] * (len(sk) - 1)
    end_sites = np.full((len(sk), 3), np.nan)
    for j, name in enumerate(sk.names):
        if not sk.children[j]:
            # Chain ends continue along the parent's bone; others point where the bone would.
            direction = sk.offsets[j] if name in END_JOINTS else np.array([0.0, 0.05, 0.0])
            end_sites[j] = 0.1 * direction * units_per_metre
    offsets = sk.offsets * units_per_metre
    offsets[0] = 0.0
    root = motion.root_positions * units_per_metre
    columns = np.concatenate([root, angles.reshape(motion.frames, -1)], axis=1)
    return BvhData(sk.names, sk.parents, offsets, tuple(channels), end_sites,
                   1.0 / motion.fps, columns)
