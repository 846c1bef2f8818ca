"""Least-squares pose refinement: recovers perturbed poses, frees the girdles, keeps limits."""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.registration._pose_refinement import SCALE_BOUNDS, refine_poses
from sheetanim.registration._view_pose import ViewPose
from sheetanim.skeleton import canonical_skeleton

SIZE = (600, 800)


def _pose(skeleton, rng, degrees):
    q = Rotation.from_euler("XYZ", rng.normal(0, np.radians(degrees), (len(skeleton), 3)))
    return q.as_quat()


def _cameras():
    front = Camera.orthographic_view(np.array([0.0, 0.9, 0.0]), 1.0, 0, 0, *SIZE)
    side = Camera.orthographic_view(np.array([0.0, 0.9, 0.0]), 1.0, 90, 0, *SIZE)
    return {"front": front, "side": side}


def _truth():
    sk = canonical_skeleton()
    q = sk.identity_rotations()
    for name, angles in (("left_shoulder", (0, -20, -60)), ("right_shoulder", (0, 20, 50)),
                         ("left_elbow", (0, -50, 0)), ("left_hip", (-30, 0, 5)),
                         ("left_knee", (40, 0, 0)), ("spine", (10, 5, 0))):
        q[sk.index(name)] = Rotation.from_euler("XYZ", angles, degrees=True).as_quat()
    return sk, q, np.array([0.0, 0.95, 0.0])


def test_recovers_a_perturbed_pose_and_bone_scale_from_two_views():
    sk, q, root = _truth()
    cams = _cameras()
    _, pos = sk.forward_kinematics(q, root)
    pixels = {v: c.project(pos) for v, c in cams.items()}
    rng = np.random.default_rng(3)
    scale = np.clip(rng.uniform(0.85, 1.15, len(sk)), *SCALE_BOUNDS)
    scale[0] = 1.0
    noisy = Rotation.from_quat(q) * Rotation.from_quat(_pose(sk, rng, 6.0))
    start_sk = sk.with_bone_scale(scale)
    views = {v: ViewPose(v, start_sk, noisy.as_quat(), root + 0.02, c) for v, c in cams.items()}
    before = max(np.abs(views[v].joint_pixels - pixels[v]).max() for v in cams)
    began = time.perf_counter()
    fit = refine_poses(sk, scale, views, pixels)
    seconds = time.perf_counter() - began
    assert fit.cost_after < 0.01 * fit.cost_before
    for v, cam in cams.items():
        _, got = fit.skeleton.forward_kinematics(fit.rotations[v], fit.root_positions[v])
        err = np.linalg.norm(cam.project(got) - pixels[v], axis=1)
        assert err.max() < 0.003 * 600, (v, err.max(), before)
    # Both views see every direction: bone lengths come back to the truth's.
    np.testing.assert_allclose(fit.bone_scale[1:], 1.0, atol=0.03)
    assert seconds < 1.0


def test_front_only_frees_level_hips_and_clavicles_and_keeps_depth():
    """AnimatedDrawings-like joints: the hips level with the pelvis joint, the chest joint level
    with the shoulders. The template's rigid girdles cannot meet them; the refined ones do."""
    sk, q, root = _truth()
    cam = _cameras()["front"]
    _, pos = sk.forward_kinematics(q, root)
    px = cam.project(pos)
    for side in ("left", "right"):
        hip = sk.index(f"{side}_hip")
        px[hip, 1] = px[0, 1]  # hips on the pelvis's row
    chest = sk.index("chest")
    px[chest, 1] = px[[sk.index("left_shoulder"), sk.index("right_shoulder")], 1].mean()
    views = {"front": ViewPose("front", sk, q, root, cam)}
    fit = refine_poses(sk, np.ones(len(sk)), views, {"front": px})
    _, got = fit.skeleton.forward_kinematics(fit.rotations["front"], fit.root_positions["front"])
    err = np.linalg.norm(cam.project(got) - px, axis=1)
    height = np.ptp(px[:, 1])
    girdle = [sk.index(n) for n in ("pelvis", "left_hip", "right_hip", "chest",
                                    "left_clavicle", "right_clavicle")]
    start = np.linalg.norm(views["front"].joint_pixels - px, axis=1)
    assert start[girdle].max() > 0.02 * height
    assert err[girdle].max() < 0.01 * height, err[girdle]
    assert err.max() < 0.015 * height
    # The hips' rest offsets turned level; nothing moved in depth, which no view sees.
    offsets = fit.skeleton.offsets
    for side in ("left", "right"):
        hip = sk.index(f"{side}_hip")
        assert abs(offsets[hip, 1]) < 0.25 * abs(sk.offsets[hip, 1])
    assert np.abs(got[:, 2] - pos[:, 2]).max() < 0.05
    # The rest skeleton is still a T-pose: arm and leg bones keep their directions.
    for name in ("left_elbow", "left_wrist", "left_knee", "right_ankle", "neck"):
        j = sk.index(name)
        cos = np.dot(offsets[j], sk.offsets[j]) / np.linalg.norm(offsets[j]) / np.linalg.norm(
            sk.offsets[j])
        assert cos > 1 - 1e-9


def test_pulls_rotations_back_inside_the_joint_limits():
    sk, q, root = _truth()
    cam = _cameras()["front"]
    knee = sk.index("left_knee")
    bent = q.copy()
    # A knee bent the wrong way (-40 degrees; the range is 0..150) projects to the same
    # front-view pixels as the right bend when the thigh hangs straight.
    hip = sk.index("left_hip")
    bent[hip] = np.array([0.0, 0.0, 0.0, 1.0])
    bent[knee] = Rotation.from_euler("XYZ", (-40, 0, 0), degrees=True).as_quat()
    views = {"front": ViewPose("front", sk, bent, root, cam)}
    right = bent.copy()
    right[knee] = Rotation.from_euler("XYZ", (40, 0, 0), degrees=True).as_quat()
    px = cam.project(sk.forward_kinematics(right, root)[1])
    fit = refine_poses(sk, np.ones(len(sk)), views, {"front": px})
    euler = Rotation.from_quat(fit.rotations["front"][knee]).as_euler("XYZ")
    before = Rotation.from_quat(bent[knee]).as_euler("XYZ")
    assert sk.lower_limits[knee, 0] - euler[0] < 0.5 * (sk.lower_limits[knee, 0] - before[0])


def test_refuses_mismatched_views_and_scales():
    sk, q, root = _truth()
    cam = _cameras()["front"]
    views = {"front": ViewPose("front", sk, q, root, cam)}
    px = cam.project(sk.forward_kinematics(q, root)[1])
    with pytest.raises(InputError, match="same views"):
        refine_poses(sk, np.ones(len(sk)), views, {"side": px})
    with pytest.raises(InputError, match="bone scales"):
        refine_poses(sk, np.ones(3), views, {"front": px})
    with pytest.raises(InputError, match="joint pixels"):
        refine_poses(sk, np.ones(len(sk)), views, {"front": px[:5]})
