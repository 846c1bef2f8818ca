"""Forward kinematics and Euler-angle conversion for :class:`~sheetanim.io.bvh.BvhData`.

BVH conventions used here:

* Rotation channels listed as e.g. ``Zrotation Xrotation Yrotation`` mean the local rotation
  ``R = Rz @ Rx @ Ry``: intrinsic rotations in listed order, which is scipy's upper-case
  sequence ``Rotation.from_euler('ZXY', ...)``. Joints without rotation channels do not rotate.
* A joint's local translation is its ``OFFSET``. Position channels of a *root* replace the
  offset (what Blender's importer does; Rokoko, CMU and FAIR files and MakeHuman's
  zombieWalk1/dance1 put the absolute root position there, e.g. Rokoko's Hips OFFSET is
  (0, 94, 0) while frame 0 holds (-6.2, 87.7, -161.7)). Position channels of a *non-root*
  joint are by default displacements added to the offset: the MakeHuman exports in the shared
  data carry six channels on 134-144 non-root joints, all within 7e-4 of zero, and replacing
  the offsets with them would collapse the skeleton. Files that store absolute local
  translations on every joint (some MotionBuilder exports) need ``child_positions='replace'``.
* World frame = file frame, file units; world rotation of a joint = parent world rotation @
  local rotation; world position = parent world position + parent world rotation @ local
  translation.

Quaternions are scipy's scalar-last ``(x, y, z, w)``.
"""

from __future__ import annotations

import warnings
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData

ChildPositions = Literal["add", "replace"]
_TAIT_BRYAN = frozenset({"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"})


def _rotation_columns(channels: tuple[str, ...]) -> tuple[list[int], str]:
    columns = [i for i, name in enumerate(channels) if name.endswith("rotation")]
    return columns, "".join(channels[i][0] for i in columns)


def rotation_order(data: BvhData, joint: int) -> str:
    """Upper-case axis sequence of a joint's rotation channels, e.g. ``'ZXY'`` ('' if none)."""
    return _rotation_columns(data.channels[joint])[1]


def _quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def _intrinsic_euler_quaternions(order: str, degrees: np.ndarray) -> np.ndarray:
    """Quaternions of intrinsic rotations ``(..., len(order))`` degrees, as q1 * q2 * q3.

    Hand-written equivalent of ``Rotation.from_euler(order, ..., degrees=True).as_quat()``,
    which costs about 1 us per rotation in scipy 1.17; this is 4-5 times faster.
    """
    half = np.radians(degrees) / 2.0
    sines, cosines = np.sin(half), np.cos(half)
    result = None
    for k, axis in enumerate(order):
        factor = np.zeros(degrees.shape[:-1] + (4,))
        factor[..., "XYZ".index(axis)] = sines[..., k]
        factor[..., 3] = cosines[..., k]
        result = factor if result is None else _quaternion_product(result, factor)
    return result


def local_rotations(data: BvhData) -> np.ndarray:
    """Local joint rotations from the rotation channels.

    Returns
    -------
    (F, J, 4) float64
        Unit quaternions ``(x, y, z, w)``; identity for joints without rotation channels.
    """
    quats = np.zeros((data.frames, len(data), 4))
    quats[..., 3] = 1.0
    groups: dict[str, list[tuple[int, np.ndarray]]] = {}
    for joint, channels in enumerate(data.channels):
        columns, order = _rotation_columns(channels)
        if columns:
            start = data.channel_slices[joint].start
            groups.setdefault(order, []).append((joint, start + np.asarray(columns)))
    for order, members in groups.items():
        # One vectorised call per distinct channel order: all its joints and frames at once.
        angles = np.stack([data.motion[:, cols] for _, cols in members], axis=1)
        joints = [joint for joint, _ in members]
        quats[:, joints] = _intrinsic_euler_quaternions(order, angles)
    return quats


def _check_child_positions(child_positions: str) -> None:
    if child_positions not in ("add", "replace"):
        raise InputError(f"expected 'add' or 'replace', got {child_positions!r}",
                         argument="child_positions")


def local_translations(data: BvhData, *, child_positions: ChildPositions = "add") -> np.ndarray:
    """Local joint translations: offsets, with position channels applied (see module notes).

    Parameters
    ----------
    child_positions : {'add', 'replace'}
        How position channels of non-root joints combine with their offsets. Root position
        channels always replace the offset.

    Returns
    -------
    (F, J, 3) float64
        File units.
    """
    _check_child_positions(child_positions)
    translations = np.broadcast_to(data.offsets, (data.frames, len(data), 3)).copy()
    for joint, channels in enumerate(data.channels):
        start = data.channel_slices[joint].start
        replaces = data.parents[joint] < 0 or child_positions == "replace"
        for i, name in enumerate(channels):
            if name.endswith("position"):
                axis = "XYZ".index(name[0])
                values = data.motion[:, start + i]
                translations[:, joint, axis] = values if replaces else values + data.offsets[
                    joint, axis]
    return translations


def forward_kinematics(
    data: BvhData, *, child_positions: ChildPositions = "add"
) -> tuple[np.ndarray, np.ndarray]:
    """World rotations ``(F, J, 3, 3)`` and world positions ``(F, J, 3)`` in file units.

    Vectorised over frames; the loop runs over joints, parents first.
    """
    local = Rotation.from_quat(local_rotations(data).reshape(-1, 4)).as_matrix()
    local = local.reshape(data.frames, len(data), 3, 3)
    translations = local_translations(data, child_positions=child_positions)
    rotations = np.empty_like(local)
    positions = np.empty_like(translations)
    for joint, parent in enumerate(data.parents):
        if parent < 0:
            rotations[:, joint] = local[:, joint]
            positions[:, joint] = translations[:, joint]
        else:
            rotations[:, joint] = rotations[:, parent] @ local[:, joint]
            positions[:, joint] = positions[:, parent] + np.einsum(
                "fij,fj->fi", rotations[:, parent], translations[:, joint])
    return rotations, positions


def world_rotations(data: BvhData) -> np.ndarray:
    """(F, J, 3, 3) float64 world rotation matrices of the joints."""
    return forward_kinematics(data)[0]


def end_site_joints(data: BvhData) -> np.ndarray:
    """(E,) int64: joints that hold an End Site, in joint order."""
    return np.flatnonzero(data.has_end_site).astype(np.int64)


def parents_with_end_sites(data: BvhData) -> np.ndarray:
    """(J + E,) int64: joint parents followed by the parent joint of each End Site."""
    return np.concatenate([data.parents, end_site_joints(data)])


def world_positions(
    data: BvhData, end_sites: bool = False, *, child_positions: ChildPositions = "add"
) -> np.ndarray:
    """World joint positions in file units.

    Returns
    -------
    (F, J, 3) float64, or (F, J + E, 3) with ``end_sites``
        End Sites follow the joints in :func:`end_site_joints` order; their parents are
        given by :func:`parents_with_end_sites`.
    """
    rotations, positions = forward_kinematics(data, child_positions=child_positions)
    if not end_sites:
        return positions
    holders = end_site_joints(data)
    tips = positions[:, holders] + np.einsum("fjik,jk->fji", rotations[:, holders],
                                             data.end_sites[holders])
    return np.concatenate([positions, tips], axis=1)


def rest_world_positions(data: BvhData, end_sites: bool = False) -> np.ndarray:
    """(J, 3) or (J + E, 3) float64: positions with zero rotations and offsets only."""
    positions = np.zeros((len(data), 3))
    for joint, parent in enumerate(data.parents):
        positions[joint] = data.offsets[joint] + (positions[parent] if parent >= 0 else 0.0)
    if not end_sites:
        return positions
    holders = end_site_joints(data)
    return np.concatenate([positions, positions[holders] + data.end_sites[holders]])


def quaternions_continuous(quaternions: np.ndarray) -> np.ndarray:
    """Flip quaternion signs so consecutive frames lie in the same hemisphere.

    Parameters
    ----------
    quaternions : (F, ..., 4) float64
        Frames along the first axis.

    Returns
    -------
    (F, ..., 4) float64
        Same rotations; ``dot(q[t], q[t-1]) >= 0`` everywhere.
    """
    q = np.asarray(quaternions, dtype=np.float64)
    if q.ndim < 2 or q.shape[-1] != 4:
        raise InputError(f"expected shape (frames, ..., 4), got {q.shape}",
                         argument="quaternions")
    flips = np.sum(q[1:] * q[:-1], axis=-1) < 0
    parity = np.concatenate([np.zeros((1,) + flips.shape[1:], dtype=np.int64),
                             np.cumsum(flips, axis=0)])
    return q * np.where(parity % 2 == 1, -1.0, 1.0)[..., None]


def _wrap_degrees(angles: np.ndarray) -> np.ndarray:
    return (angles + 180.0) % 360.0 - 180.0


def euler_from_quaternions(quaternions: np.ndarray, order: str) -> np.ndarray:
    """Intrinsic Euler angles in degrees that change continuously from frame to frame.

    Each rotation has two Tait-Bryan solutions, ``(a, b, c)`` and ``(a + 180, 180 - b,
    c + 180)``, each defined modulo 360 per angle. Hand-written (scipy returns one solution per
    frame independently): the map between the two solutions is an isometry of the angle torus
    and its own inverse, so whether to switch solution at frame t does not depend on the
    solution chosen at t-1; the choice is a cumulative parity, then :func:`numpy.unwrap`
    removes 360-degree jumps. Near gimbal lock (middle angle near +-90) both exact solutions
    trade the first and third angles quickly, so a jump remains there (CMU 01_01's Hips: 44
    degrees in one frame for a 1.6 degree rotation, as in the file itself).

    Parameters
    ----------
    quaternions : (F, ..., 4) float64
        ``(x, y, z, w)``, frames along the first axis.
    order : str
        Three distinct upper-case axes in channel order, e.g. ``'ZXY'`` for
        ``Zrotation Xrotation Yrotation``.

    Returns
    -------
    (F, ..., 3) float64
        Angles in channel order; frame 0 uses scipy's solution (middle angle within +-90).
    """
    if not isinstance(order, str) or order not in _TAIT_BRYAN:
        raise InputError(f"expected one of {sorted(_TAIT_BRYAN)}, got {order!r}",
                         argument="order")
    q = np.asarray(quaternions, dtype=np.float64)
    if q.ndim < 2 or q.shape[-1] != 4:
        raise InputError(f"expected shape (frames, ..., 4), got {q.shape}",
                         argument="quaternions")
    if not np.isfinite(q).all() or np.any(np.linalg.norm(q, axis=-1) < 1e-12):
        raise InputError("quaternions must be finite and non-zero", argument="quaternions")
    frames, rest = q.shape[0], q.shape[1:-1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns at gimbal lock; the result stays valid
        first = Rotation.from_quat(q.reshape(-1, 4)).as_euler(order, degrees=True)
    first = first.reshape(frames, -1, 3)
    second = _wrap_degrees(first + np.array([180.0, 0.0, 180.0]))
    second[..., 1] = _wrap_degrees(180.0 - first[..., 1])

    def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.abs(_wrap_degrees(a - b)).sum(axis=-1)

    switch = distance(second[1:], first[:-1]) < distance(first[1:], first[:-1])
    parity = np.concatenate([np.zeros((1, switch.shape[1]), dtype=np.int64),
                             np.cumsum(switch, axis=0)]) % 2
    chosen = np.where(parity[..., None] == 1, second, first)
    return np.unwrap(chosen, period=360.0, axis=0).reshape((frames,) + rest + (3,))


def motion_channels(
    data: BvhData,
    rotations: np.ndarray,
    translations: np.ndarray | None = None,
    *,
    child_positions: ChildPositions = "add",
) -> np.ndarray:
    """Channel values that reproduce given local rotations and translations in ``data``'s rig.

    The inverse of :func:`local_rotations` / :func:`local_translations`, used to write new
    motion (``data.with_motion(motion_channels(...))``). Rotation angles are continuous over
    frames (:func:`euler_from_quaternions`). A joint with fewer than three rotation channels
    keeps only its channels' angles of the full decomposition, exact only when the rotation
    has no component about the missing axes.

    Parameters
    ----------
    rotations : (F, J, 4) float64
        Local quaternions ``(x, y, z, w)``.
    translations : (F, J, 3) float64, optional
        Local translations in file units; default: the offsets (position channels then hold
        the offset for roots and zero displacement for other joints).

    Returns
    -------
    (F, C) float64
    """
    _check_child_positions(child_positions)
    rotations = np.asarray(rotations, dtype=np.float64)
    if rotations.ndim != 3 or rotations.shape[1:] != (len(data), 4):
        raise InputError(f"expected shape (frames, {len(data)}, 4), got {rotations.shape}",
                         argument="rotations")
    frames = rotations.shape[0]
    if translations is None:
        translations = np.broadcast_to(data.offsets, (frames, len(data), 3))
    translations = np.asarray(translations, dtype=np.float64)
    if translations.shape != (frames, len(data), 3):
        raise InputError(f"expected shape ({frames}, {len(data)}, 3), got {translations.shape}",
                         argument="translations")
    motion = np.zeros((frames, sum(len(c) for c in data.channels)))
    for joint, channels in enumerate(data.channels):
        start = data.channel_slices[joint].start
        columns, order = _rotation_columns(channels)
        if columns:
            full = order + "".join(axis for axis in "XYZ" if axis not in order)
            angles = euler_from_quaternions(rotations[:, joint], full)
            motion[:, start + np.asarray(columns)] = angles[:, : len(order)]
        displacement = data.parents[joint] >= 0 and child_positions == "add"
        for i, name in enumerate(channels):
            if name.endswith("position"):
                axis = "XYZ".index(name[0])
                value = translations[:, joint, axis]
                motion[:, start + i] = value - data.offsets[joint, axis] if displacement else value
    return motion
