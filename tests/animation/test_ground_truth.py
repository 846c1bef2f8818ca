"""Frames in new poses against the 3D characters' own rigs (small benchmarks/bench_ground_truth).

The truth itself is checked first (its rest pose reproduces the provided render, its BVH form
the clip's joints), then sheetanim's frames of the knight's walk are held against it at
levels measured on this benchmark minus a margin, so a regression in registration, binding,
retargeting, the camera or the colours fails here.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sheetanim.appearance import round_trip_fidelity
from sheetanim.motion import world_positions
from tests.ground_truth_3d import PART_NAMES, Character, TruthRenderer, register_character
from tests.ground_truth_frames import clip_frames, measure

SCALE = 0.35  # 268 x 339 px frames
#: Medians measured at 18:15 (knight, Walking_A frames 0 and 16, azimuths 0 and 30: IoU 0.89,
#: colour share 0.78, head part 0.93, limb parts' mean 0.30) less a margin; raise them as the
#: frames improve.
LEVELS = {"iou": 0.85, "colour_share": 0.72, "head": 0.88, "limbs": 0.2}
#: Retargeted joints against the truth's, frame pixels: measured median 2.2, largest 4.2.
JOINT_MEDIAN_PX, JOINT_MAX_PX = 3.5, 8.0


@pytest.fixture(scope="module")
def knight(shared_data):
    folder = shared_data / "characters3d" / "kaykit_knight"
    if not (folder / "Knight.glb").is_file():
        pytest.skip("the KayKit knight is not in the shared data")
    return Character.load(folder)


@pytest.fixture(scope="module")
def walk_pairs(knight, renderer):
    project, image, traced = register_character(knight, renderer)
    assert traced  # the knight's sheet is traced, not given its masks
    truth = TruthRenderer(knight, renderer)
    return list(clip_frames(knight, project, image, "Walking_A", [0, 16], [0.0, 30.0],
                            scale=SCALE, truth=truth, renderer=renderer))


def test_truth_rest_pose_reproduces_the_provided_render(knight, renderer):
    frame = TruthRenderer(knight, renderer).render(knight.node_worlds(), knight.sheet_camera())
    crop = knight.crop("front")
    assert frame.image.shape == crop.shape
    fidelity = round_trip_fidelity(crop, crop[..., 3] >= 128, frame.image)
    assert fidelity.iou > 0.99 and fidelity.colour_share > 0.97
    # Every part is there, the head on top, the feet at the bottom.
    parts = frame.parts
    assert set(np.unique(parts[parts >= 0])) == set(range(14))
    rows = {k: np.nonzero(parts == PART_NAMES.index(k))[0].mean()
            for k in ("head", "left_foot", "right_foot")}
    assert rows["head"] < 0.4 * crop.shape[0] < 0.8 * crop.shape[0] < min(
        rows["left_foot"], rows["right_foot"])


def test_clip_in_bvh_form_reproduces_the_clips_joints(knight):
    clip = knight.clip("Cheer")
    bvh = knight.clip_as_bvh(clip, 30.0)
    positions = world_positions(bvh)
    nodes = [knight.joint_node(name) for name in bvh.names]
    for frame in (0, bvh.frames // 2, bvh.frames - 1):
        worlds = knight.node_worlds(clip, frame / 30.0)
        np.testing.assert_allclose(positions[frame], worlds[nodes, :3, 3], atol=1e-5)


def test_sheetanim_joints_land_on_the_truths(walk_pairs):
    """The camera, scale and anchoring agree: retargeted joints over the true ones."""
    for pair in walk_pairs:
        named = np.isfinite(pair.truth_joints[:, 0])
        error = np.linalg.norm(pair.truth_joints[named] - pair.our_joints[named], axis=1)
        assert np.median(error) < JOINT_MEDIAN_PX and error.max() < JOINT_MAX_PX, (
            pair.frame, pair.azimuth, error.round(1))


def test_walk_frames_stay_at_their_measured_levels(walk_pairs):
    records = [measure(pair) for pair in walk_pairs]
    for key in ("iou", "colour_share"):
        assert np.median([r[key] for r in records]) >= LEVELS[key], (key, records)
    assert np.median([r["parts"]["head"] for r in records]) >= LEVELS["head"], records
    limbs = [np.mean([v for k, v in r["parts"].items() if k not in ("head", "torso")])
             for r in records]
    assert np.median(limbs) >= LEVELS["limbs"], records
    # Sheetanim's frame is the right size and where the truth is: its silhouette's box.
    for pair in walk_pairs:
        boxes = [cv2.boundingRect((image[..., 3] >= 128).astype(np.uint8))
                 for image in (pair.truth.image, pair.ours.composite)]
        (_, top, _, height), (_, our_top, _, our_height) = boxes
        assert abs(top - our_top) < 0.05 * height and abs(our_height - height) < (
            0.08 * height), boxes
