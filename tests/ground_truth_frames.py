"""Frames of a 3D character's own clip: its ground truth beside sheetanim's, and the measures.

Both are seen through the same camera: rendered/'s scale (one frame pixel is one sheet pixel
times ``scale``) and crop, at any azimuth. Each clip is anchored once, at its first frame: the
truth's hip centre (middle of the thigh bones' heads) is moved to where the rest pose has it,
and sheetanim's camera is centred so that its own hip centre at that frame lands on the same
pixel; after that both move as their motions say (no per-frame fitting).

Measures per frame (:func:`measure`): silhouette IoU, colour share (truth fill pixels whose
sheetanim colour is within Delta E 10) and drawn-line recall/precision, as
:func:`sheetanim.appearance.round_trip_fidelity` holds a frame over a drawing, the truth being
the drawing; and IoU per body part (:data:`tests.ground_truth_3d.PARTS`), the truth's part
image against the bone pass of sheetanim's frame.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from sheetanim.animation import (
    FrameLayers,
    iter_animation_frames,
    job_from_project,
    registered_poses,
)
from sheetanim.appearance import fidelity_picture, round_trip_fidelity
from sheetanim.render import CameraPath
from sheetanim.skeleton import CANONICAL_JOINTS
from tests.ground_truth_3d import (
    BONE_PART,
    PART_NAMES,
    Character,
    TruthFrame,
    TruthRenderer,
)

#: Parts smaller than this many truth and sheetanim pixels together are not scored (a hand
#: behind the body, seen in a few pixels, says nothing about binding).
MIN_PART_PIXELS = 30


@dataclass(frozen=True, eq=False)
class FramePair:
    """One moment of a clip from one azimuth, truth and sheetanim.

    Parameters
    ----------
    clip : str
    frame : int
        Frame of the clip at the motion's rate.
    azimuth : float
    truth : TruthFrame
    ours : FrameLayers
    truth_joints, our_joints : (24, 2) float64
        Canonical joints in frame pixels: the truth's bones (NaN for joints the sheet does
        not name) and sheetanim's retargeted skeleton.
    """

    clip: str
    frame: int
    azimuth: float
    truth: TruthFrame
    ours: FrameLayers
    truth_joints: np.ndarray
    our_joints: np.ndarray


def _translated(worlds: np.ndarray, shift: np.ndarray) -> np.ndarray:
    moved = worlds.copy()
    moved[:, :3, 3] += shift
    return moved


def sheetanim_camera(truth_camera, azimuth: float, anchor_pixel: np.ndarray,
                     anchor: np.ndarray, metres_per_pixel: float) -> CameraPath:
    """A locked camera at ``azimuth`` showing world point ``anchor`` at ``anchor_pixel``."""
    az = np.radians(azimuth)
    right, up = np.array([np.cos(az), 0.0, -np.sin(az)]), np.array([0.0, 1.0, 0.0])
    half = np.array([truth_camera.width, truth_camera.height]) / 2.0
    du, dv = (anchor_pixel - half) * metres_per_pixel
    centre = anchor - right * du + up * dv
    return CameraPath.fixed(azimuth, metres_per_pixel=metres_per_pixel, follow=False,
                            centre=tuple(float(x) for x in centre))


def clip_frames(character: Character, project, image: np.ndarray, clip_name: str,
                frames: Sequence[int], azimuths: Sequence[float], *, scale: float,
                truth: TruthRenderer, renderer, fps: float = 30.0) -> Iterator[FramePair]:
    """Truth and sheetanim frames of one clip, every azimuth for each of ``frames``.

    Parameters
    ----------
    character : Character
    project : Project
        Registered on the character's sheet (:func:`tests.ground_truth_3d.register_character`).
    image : (H, W, 4) uint8
        The sheet (the colours' source).
    clip_name : str
    frames : sequence of int
        Frames at ``fps`` (clamped to the clip).
    azimuths : sequence of float
    scale : float
        Frame pixels per sheet pixel.
    truth : TruthRenderer
    renderer : FrameRenderer
    """
    clip = character.clip(clip_name)
    motion = character.sheetanim_motion(clip, project.registered_mesh.skeleton, fps)
    frames = sorted({min(max(int(f), 0), motion.frames - 1) for f in frames})
    front = registered_poses(project)["front"]
    ours_mpp = 2.0 * front.camera.ymag / front.camera.height / scale
    _, joints = motion.skeleton.forward_kinematics(motion.rotations, motion.root_positions)
    hips = [motion.skeleton.index(n) for n in ("left_hip", "right_hip")]
    ours_anchor = joints[frames[0], hips].mean(axis=0)
    rest_hips = character.hip_centre(character.node_worlds())
    shift = rest_hips - character.hip_centre(character.node_worlds(clip, frames[0] / fps))
    for azimuth in azimuths:
        camera = character.sheet_camera(azimuth, scale)
        pixel = camera.project(rest_hips[None])[0]
        path = sheetanim_camera(camera, azimuth, pixel, ours_anchor, ours_mpp)
        job = job_from_project(project, motion, size=(camera.width, camera.height),
                               camera=path, sheet_image=image, smoothing=None,
                               renderer=renderer)
        for frame in frames:  # one range each: the frames need not be consecutive
            layers = next(iter_animation_frames(job, range(frame, frame + 1), renderer=renderer))
            worlds = _translated(character.node_worlds(clip, frame / fps), shift)
            yield FramePair(clip.name, frame, float(azimuth), truth.render(worlds, camera),
                            layers, _truth_joints(character, worlds, camera),
                            layers.geometry.camera.project(joints[frame]))


def _truth_joints(character: Character, worlds: np.ndarray, camera) -> np.ndarray:
    out = np.full((len(CANONICAL_JOINTS), 2), np.nan)
    for joint, bone in character.sheet_joints.items():
        out[CANONICAL_JOINTS.index(joint)] = camera.project(
            worlds[character.joint_node(bone), :3, 3][None])[0]
    return out


def part_ious(truth_parts: np.ndarray, bone_ids: np.ndarray) -> dict[str, float]:
    """IoU of each part seen in either image (at least :data:`MIN_PART_PIXELS` together)."""
    ours = np.where(bone_ids >= 0, BONE_PART[np.maximum(bone_ids, 0)], -1)
    out = {}
    for k, name in enumerate(PART_NAMES):
        a, b = truth_parts == k, ours == k
        union = np.count_nonzero(a | b)
        if union >= MIN_PART_PIXELS:
            out[name] = float(np.count_nonzero(a & b) / union)
    return out


def measure(pair: FramePair) -> dict:
    """The frame's measures: ``iou``, ``colour_share``, ``line_recall``, ``line_precision``,
    ``parts`` (part name -> IoU)."""
    truth = pair.truth.image
    fidelity = round_trip_fidelity(truth, truth[..., 3] >= 128, pair.ours.composite,
                                   pair.ours.colour)
    record = fidelity.to_record()
    record["parts"] = {k: round(v, 4) for k, v in part_ious(
        pair.truth.parts, pair.ours.geometry.buffers.bone_ids).items()}
    return record


def _part_colours(parts: np.ndarray) -> np.ndarray:
    palette = (np.array([[(37 * k) % 200 + 40, (91 * k) % 200 + 40, (151 * k) % 200 + 40]
                         for k in range(len(PART_NAMES))], np.uint8))
    out = np.full((*parts.shape, 3), 255, np.uint8)
    out[parts >= 0] = palette[parts[parts >= 0]]
    return out


def picture(pair: FramePair) -> np.ndarray:
    """(H, 5W, 3) uint8: truth | sheetanim | difference | truth parts | sheetanim parts.

    Black dots on the part panels: the joints (the truth's bones, sheetanim's skeleton).

    The difference as :func:`sheetanim.appearance.fidelity_picture` draws it (red
    sheetanim's only, blue the truth's only, yellow colours off); parts in one colour each.
    """
    truth = pair.truth.image
    sheet = fidelity_picture(truth, truth[..., 3] >= 128, pair.ours.composite,
                             pair.ours.colour)
    ids = np.asarray(pair.ours.geometry.buffers.bone_ids)
    ours = np.where(ids >= 0, BONE_PART[np.maximum(ids, 0)], -1)
    panels = [_part_colours(pair.truth.parts), _part_colours(ours)]
    for panel, joints in zip(panels, (pair.truth_joints, pair.our_joints), strict=True):
        for x, y in joints[np.isfinite(joints[:, 0])]:
            cv2.circle(panel, (int(round(x)), int(round(y))), 3, (0, 0, 0), -1)
    return np.hstack([sheet, *panels])
