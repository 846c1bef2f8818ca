"""Sketched key poses on the timeline, without Qt: lifting, editing, timing, the motion.

A :class:`~sheetanim.project.SketchedMotion` holds the key poses (each at a frame), the motion
path and the timing. The functions here make new ones from old ones (each change an undoable
value for :class:`~sheetanim_gui.document.Document`): a pose added, replaced, moved or
deleted, a path drawn, the keys retimed evenly (one a second by default, or the slider's
spacing) or as the path was drawn ("act it out", Mao et al. section 5.1). :func:`keys_motion`
makes the motion through :func:`sheetanim.motion.key_poses_motion`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sheetanim.errors import InputError
from sheetanim.motion import (
    STICK_JOINTS,
    LiftedPose,
    Motion,
    StickFigure,
    key_poses_motion,
    key_times,
    lift_stick_figure,
    progress_from_drawing,
    stick_parent_names,
)
from sheetanim.project import SketchedMotion, SketchedPose
from sheetanim.skeleton import Skeleton
from sheetanim_gui.stick_sketch import StickReference, StickSketch, stick_reference

#: The preview draws the figure so that 1.2 figure heights span the frame.
FRAME_HEIGHTS = 1.2


def stick_bones() -> tuple[tuple[str, str], ...]:
    """The stick figure's bones (parent, child), the torso first."""
    parents = stick_parent_names(STICK_JOINTS)
    return tuple((p, c) for p, c in zip(parents, STICK_JOINTS, strict=True) if p is not None)


def stage_scale(skeleton: Skeleton, size: int) -> float:
    """Stage pixels per metre at which ``skeleton`` stands as tall as in the preview."""
    heights = skeleton.rest_positions[:, 1]
    return size / (FRAME_HEIGHTS * float(heights.max() - heights.min()))


def character_reference(skeleton: Skeleton, pixels_per_metre: float) -> StickReference:
    """The sketch reference of a character's skeleton (its registration's, or the template)."""
    return stick_reference(skeleton.names, skeleton.rest_positions, stick_bones(),
                           pixels_per_metre)


def lift(sketch: StickSketch, frame: int, previous: LiftedPose | None = None) -> LiftedPose:
    """The complete ``sketch`` lifted to 3D with its reference's bone lengths and scale.

    ``previous`` is the key pose before it (coherence). InputError for an incomplete sketch.
    """
    missing = sketch.missing()
    if missing:
        raise InputError(f"frame {frame + 1}: draw the bone {missing[0][0]} → {missing[0][1]}"
                         f" first ({len(missing)} bones to go)", argument="sketch")
    figure = StickFigure.from_mapping(sketch.positions(), sketch.thickness, frame)
    ref = sketch.reference
    return lift_stick_figure(figure, bone_lengths=dict(ref.lengths),
                             pixels_per_metre=ref.pixels_per_metre, previous=previous)


def sketched_pose(sketch: StickSketch, lifted: LiftedPose, frame: int,
                  corrected: bool = True) -> SketchedPose:
    """The key pose to store: the drawing and the lifted pose, corrected or as lifted."""
    drawn = sketch.positions()
    names = lifted.names
    return SketchedPose(frame, names, [drawn[n] for n in names],
                        lifted.positions if corrected else lifted.uncorrected,
                        dict(sketch.thickness))


def lifted_pose(pose: SketchedPose, pixels_per_metre: float) -> LiftedPose:
    """A stored key pose as the :class:`LiftedPose` the motion is made from."""
    drawn = np.asarray(pose.drawn)
    pelvis = drawn[pose.names.index("pelvis")] if "pelvis" in pose.names else drawn[0]
    return LiftedPose(pose.names, pose.positions, (), (), pose.positions,
                      ("drawing",) * len(pose.names), pelvis, pixels_per_metre, pose.frame)


def previous_pose(keys: SketchedMotion | None, frame: int) -> LiftedPose | None:
    """The key pose before ``frame`` (the coherence reference), or None."""
    if keys is None:
        return None
    before = [p for p in keys.poses if p.frame < frame]
    return None if not before else lifted_pose(before[-1], keys.pixels_per_metre)


def ambiguous_bones(sketch: StickSketch, lifted: LiftedPose) -> set[str]:
    """The bones (by child joint) to highlight as ambiguous: those the lifting left unsettled.

    Only foreshortened ones: a bone drawn at (nearly) full length barely leaves the drawing's
    plane, so which way it leans is no question worth asking the user.
    """
    return {n for n in lifted.ambiguous
            if (bone := sketch.bone(n)) is not None and bone.foreshortened}


def moved_by_correction(lifted: LiftedPose) -> set[str]:
    """The joints the pose check's correction moves (what accepting it would change)."""
    moved = np.linalg.norm(lifted.positions - lifted.uncorrected, axis=1) > 1e-6
    return {n for n, m in zip(lifted.names, moved, strict=True) if m}


def drawing_before(keys: SketchedMotion | None, frame: int) -> dict[str, np.ndarray]:
    """The drawn joints of the key pose before ``frame`` (the onion skin); empty when none."""
    before = [] if keys is None else [p for p in keys.poses if p.frame < frame]
    return {} if not before else dict(zip(before[-1].names, before[-1].drawn, strict=True))


def path_key_points(keys: SketchedMotion | None) -> np.ndarray:
    """(K, 2) where the K keys sit along the drawn path, at even shares of its length.

    As :func:`sheetanim.motion.key_poses_motion` places them; (0, 2) without a path or keys.
    """
    if keys is None or len(keys.path) < 2 or not keys.poses:
        return np.zeros((0, 2))
    path = np.asarray(keys.path)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if arc[-1] <= 0:
        return np.zeros((0, 2))
    share = np.linspace(0.0, 1.0, len(keys.poses)) if len(keys.poses) > 1 else np.zeros(1)
    return np.column_stack([np.interp(share * arc[-1], arc, path[:, c]) for c in (0, 1)])


def sketch_of(pose: SketchedPose, reference: StickReference) -> StickSketch:
    """The sketch of a stored key pose, to redraw it."""
    return StickSketch.from_joints(reference, dict(zip(pose.names, pose.drawn, strict=True)),
                                   pose.thickness)


# ---------------------------------------------------------------------- editing


def with_pose(keys: SketchedMotion | None, pose: SketchedPose,
              pixels_per_metre: float) -> SketchedMotion:
    """``keys`` with ``pose`` added at its frame (replacing the pose there)."""
    keys = SketchedMotion(pixels_per_metre=pixels_per_metre) if keys is None else keys
    poses = sorted([p for p in keys.poses if p.frame != pose.frame] + [pose],
                   key=lambda p: p.frame)
    return replace(keys, poses=tuple(poses))


def without_pose(keys: SketchedMotion, frame: int) -> SketchedMotion:
    """``keys`` without the pose at ``frame``."""
    return replace(keys, poses=tuple(p for p in keys.poses if p.frame != frame))


def moved_pose(keys: SketchedMotion, frame: int, to: int) -> SketchedMotion:
    """``keys`` with the pose at ``frame`` moved to frame ``to`` (InputError when taken)."""
    if keys.pose_at(to) is not None and to != frame:
        raise InputError(f"frame {to + 1} holds a key pose already", argument="to")
    pose = keys.pose_at(frame)
    if pose is None:
        raise InputError(f"no key pose at frame {frame + 1}", argument="frame")
    return with_pose(without_pose(keys, frame), replace(pose, frame=int(to)),
                     keys.pixels_per_metre)


def next_frame(keys: SketchedMotion | None, frame: int) -> int:
    """Where a new key goes: ``frame`` when it holds none, else one key spacing after the last.

    So keys drawn one after another at the end of the timeline come one a second (by
    default), and a key drawn at a free frame between two goes in between.
    """
    if keys is None or keys.pose_at(frame) is None:
        return frame
    return keys.poses[-1].frame + max(int(round(keys.seconds_per_key * keys.fps)), 1)


def with_path(keys: SketchedMotion, points: np.ndarray, seconds: np.ndarray) -> SketchedMotion:
    """``keys`` with the motion path drawn at ``points`` (n, 2) at ``seconds`` (n,)."""
    return replace(keys, path=points, path_seconds=seconds)


def _placed(keys: SketchedMotion, seconds: np.ndarray) -> SketchedMotion:
    frames = np.round(np.asarray(seconds) * keys.fps).astype(int)
    for i in range(1, len(frames)):
        frames[i] = max(frames[i], frames[i - 1] + 1)
    poses = tuple(replace(p, frame=int(f)) for p, f in zip(keys.poses, frames, strict=True))
    return replace(keys, poses=poses)


def evenly_timed(keys: SketchedMotion, seconds_per_key: float) -> SketchedMotion:
    """The keys ``seconds_per_key`` apart (the default timing is one a second)."""
    spaced = replace(keys, seconds_per_key=seconds_per_key)
    return _placed(spaced, key_times(len(keys.poses), keys_every=spaced.seconds_per_key))


def acted_timing(keys: SketchedMotion) -> SketchedMotion:
    """The keys timed as the path was drawn: key k when the pen passed k/(K-1) of it."""
    if len(keys.path) < 2 or len(keys.poses) < 2:
        raise InputError("acting the timing out needs a drawn path and two key poses",
                         argument="keys")
    curve = progress_from_drawing(keys.path, keys.path_seconds)
    return _placed(keys, key_times(len(keys.poses), timing=curve))


def keys_motion(keys: SketchedMotion, skeleton: Skeleton) -> Motion:
    """The motion through the key poses at their frames, on ``skeleton``.

    The root follows the path when one is drawn (else the pelvis as drawn); rotations by a
    smooth spline.
    """
    if not keys.poses:
        raise InputError("expected at least one key pose", argument="keys")
    poses = [lifted_pose(p, keys.pixels_per_metre) for p in keys.poses]
    times = [p.frame / keys.fps for p in keys.poses]
    path = keys.path if len(keys.path) >= 2 else None
    return key_poses_motion(poses, times, fps=keys.fps, path=path, skeleton=skeleton)
