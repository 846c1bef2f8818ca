"""Pose matching: synthetic ground truth in two orthographic views, front-only, real drawings."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.registration._pose_matching import match_pose
from sheetanim.sheet._views import ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS, canonical_skeleton

SIZES = {"front": (600, 800), "side": (500, 700)}


def _rotations(skeleton, **euler_deg):
    q = skeleton.identity_rotations()
    for name, angles in euler_deg.items():
        q[skeleton.index(name)] = Rotation.from_euler("XYZ", angles, degrees=True).as_quat()
    return q


def _truth():
    """A cartoon-proportioned skeleton (its head-to-ankle chain kept) in a non-trivial pose."""
    sk = canonical_skeleton()
    scale = np.ones(len(sk))
    scale[sk.index("head_top")] = 1.6
    for n in ("left_knee", "right_knee"):
        scale[sk.index(n)] = 0.8
    for n in ("left_ankle", "right_ankle"):
        scale[sk.index(n)] = 0.75
    chain = ["spine", "chest", "neck", "head", "head_top"]
    legs = ["hip", "knee", "ankle"]
    lengths = np.linalg.norm(sk.offsets, axis=1)

    def chain_length(s):
        return sum(s[sk.index(n)] * lengths[sk.index(n)] for n in chain) + sum(
            s[sk.index(f"left_{n}")] * lengths[sk.index(f"left_{n}")] for n in legs)

    scale[1:] *= chain_length(np.ones(len(sk))) / chain_length(scale)
    truth = sk.with_bone_scale(scale)
    q = _rotations(sk, pelvis=(0, 20, 0), spine=(10, 0, 5), neck=(10, 0, 0),
                   left_shoulder=(0, -30, -70), right_shoulder=(0, 20, 60),
                   left_elbow=(0, -60, 0), right_elbow=(0, 40, 0), left_hip=(-40, 0, 10),
                   left_knee=(60, 0, 0), right_hip=(10, 0, -5), right_knee=(20, 0, 0))
    return truth, scale, q


def _views(skeleton, q, side_azimuth=90.0):
    _, pos = skeleton.forward_kinematics(q, np.array([0.1, 0.9, 0.05]))
    front_cam = Camera.orthographic_view(np.array([0.0, 0.9, 0.0]), 1.0, 0, 0, *SIZES["front"])
    side_cam = Camera.orthographic_view(np.array([0.2, 1.0, 0.1]), 1.3, side_azimuth, 0,
                                        *SIZES["side"])
    return (pos, ViewJoints("front", CANONICAL_JOINTS, front_cam.project(pos)),
            ViewJoints("side", CANONICAL_JOINTS, side_cam.project(pos)), front_cam, side_cam)


def _bone_angles(a, b, skeleton):
    out = []
    for j in range(1, len(skeleton)):
        p = skeleton.parents[j]
        u, v = a[j] - a[p], b[j] - b[p]
        cos = np.dot(u, v) / np.linalg.norm(u) / np.linalg.norm(v)
        out.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return np.array(out)


@pytest.mark.parametrize("azimuth", [90.0, -90.0])
def test_two_views_recover_pose_proportions_and_cameras(azimuth):
    truth, scale, q = _truth()
    pos, front, side, front_cam, side_cam = _views(truth, q, azimuth)
    m = match_pose(front, side, image_sizes=SIZES)
    assert not m.separate_poses
    assert m.bone_disagreement.max() < 1e-6
    for name, joints in (("front", front), ("side", side)):
        assert np.abs(m.views[name].joint_pixels - joints.positions).max() < 0.5
    got = m.views["front"].joint_positions
    assert np.linalg.norm((got - got[0]) - (pos - pos[0]), axis=1).max() < 0.01 * 1.75
    assert _bone_angles(got, pos, truth).max() < 1.0
    np.testing.assert_allclose(m.bone_scale[1:], scale[1:], rtol=0.02)
    for name, cam in (("front", front_cam), ("side", side_cam)):
        fitted = m.views[name].camera
        np.testing.assert_allclose(fitted.pose[:3, :3], cam.pose[:3, :3], atol=1e-9)
        np.testing.assert_allclose(fitted.ymag, cam.ymag, rtol=0.02)
        assert (fitted.width, fitted.height) == SIZES[name]
    assert f"azimuth {int(azimuth)} (toes)" in m.warnings[0]


def test_side_azimuth_from_limits_without_toes():
    truth, _, q = _truth()
    _, front, side, _, _ = _views(truth, q, 90.0)
    toes = [CANONICAL_JOINTS.index(n) for n in ("left_toe", "right_toe")]
    pos = side.positions.copy()
    pos[toes] = np.nan
    m = match_pose(front, ViewJoints("side", CANONICAL_JOINTS, pos), image_sizes=SIZES)
    assert "azimuth 90 (limits)" in m.warnings[0]


def test_given_side_azimuth_must_be_a_side():
    truth, _, q = _truth()
    _, front, side, _, _ = _views(truth, q)
    with pytest.raises(InputError, match="side azimuth"):
        match_pose(front, side, image_sizes=SIZES, side_azimuth_deg=45)


def test_side_in_another_pose_is_posed_on_its_own():
    truth, _, q = _truth()
    _, front, _, _, _ = _views(truth, q)
    stride = q.copy()
    for name, angles in (("left_hip", (-70, 0, 10)), ("left_knee", (20, 0, 0)),
                         ("right_hip", (30, 0, -5)), ("right_knee", (70, 0, 0))):
        stride[truth.index(name)] = Rotation.from_euler("XYZ", angles, degrees=True).as_quat()
    _, _, side, _, _ = _views(truth, stride)
    m = match_pose(front, side, image_sizes=SIZES)
    assert m.separate_poses
    legs = [truth.index(n) for n in ("left_hip", "right_knee")]
    assert np.all(m.bone_disagreement[legs] > 0.05)
    assert m.bone_disagreement[truth.index("spine")] < 0.01
    height = np.ptp(front.positions[:, 1])
    # The analytic poses break the ankles' and hips' limits (the side shows another pose, so
    # the front's depths are guessed); the refinement trades a little reprojection for them.
    assert np.abs(m.views["front"].joint_pixels - front.positions).max() < 0.005 * height
    assert np.abs(m.views["side"].joint_pixels - side.positions).max() < 0.005 * height
    assert not np.allclose(m.views["front"].rotations, m.views["side"].rotations)
    analytic = match_pose(front, side, image_sizes=SIZES, refine=False)
    assert _limit_violation(m) < 0.8 * _limit_violation(analytic)


def _limit_violation(match):
    """Summed radians by which every view's local rotations leave the joint limits."""
    total = 0.0
    for pose in match.views.values():
        sk = pose.skeleton
        euler = Rotation.from_quat(pose.rotations).as_euler("XYZ")
        total += float(np.sum(np.maximum(sk.lower_limits - euler, 0)
                              + np.maximum(euler - sk.upper_limits, 0)))
    return total


def test_front_only_reprojects_and_bends_knees_backward():
    truth, _, q = _truth()
    _pos, front, _, _, _ = _views(truth, q)
    m = match_pose(front, None, image_sizes={"front": SIZES["front"]})
    assert set(m.views) == {"front"}
    height = np.ptp(front.positions[:, 1])
    assert np.abs(m.views["front"].joint_pixels - front.positions).max() < 0.015 * height
    got = m.views["front"].joint_positions
    sk = m.views["front"].skeleton
    for side in ("left", "right"):
        hip, knee, ankle = (got[sk.index(f"{side}_{n}")] for n in ("hip", "knee", "ankle"))
        # The knee lies in front of the hip-ankle line (it bends backward).
        t = np.dot(knee - hip, ankle - hip) / np.dot(ankle - hip, ankle - hip)
        assert knee[2] - (hip + t * (ankle - hip))[2] > -1e-6
    elbow = sk.index("left_elbow")
    euler = Rotation.from_quat(m.views["front"].rotations[elbow]).as_euler("XYZ")
    assert np.all(euler >= sk.lower_limits[elbow] - 1e-6)
    assert np.all(euler <= sk.upper_limits[elbow] + 1e-6)


def test_missing_required_joint_and_image_size_are_refused():
    truth, _, q = _truth()
    _, front, side, _, _ = _views(truth, q)
    pos = front.positions.copy()
    pos[CANONICAL_JOINTS.index("left_knee")] = np.nan
    with pytest.raises(InputError, match="left_knee"):
        match_pose(ViewJoints("front", CANONICAL_JOINTS, pos), None, image_sizes=SIZES)
    with pytest.raises(InputError, match="image_sizes"):
        match_pose(front, side, image_sizes={"front": (600, 800)})
    with pytest.raises(InputError, match="front view"):
        match_pose(side, None, image_sizes=SIZES)


@pytest.mark.parametrize("char", ["char1", "char2", "char3", "char4"])
def test_real_drawings_front_only(shared_data, char):
    import cv2
    import imageio.v3 as iio

    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.sheet._joint_placement import place_joints
    from sheetanim.sheet._views import SheetView

    folder = shared_data / "drawings" / "animateddrawings" / char
    mask = iio.imread(folder / "mask.png") > 127
    ys, xs = np.nonzero(mask)
    box = (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    contour = max(contours, key=cv2.contourArea)[:, 0].astype(float)
    view = SheetView("front", (mask.shape[1], mask.shape[0]), box,
                     mask[box[1]:box[3], box[0]:box[2]], contour)
    given = read_joints_file(folder / "char_cfg.yaml")["front"]
    joints = place_joints(view, known=given)
    m = match_pose(joints, None, image_sizes={"front": tuple(view.image_size)})
    err = np.linalg.norm(m.views["front"].joint_pixels - joints.positions, axis=1)
    # The girdle joints (AnimatedDrawings' hip joint sits on the hip line, its torso joint
    # level with the shoulders) are met as well as every other joint.
    girdle = [CANONICAL_JOINTS.index(n) for n in ("pelvis", "left_hip", "right_hip",
                                                  "left_clavicle", "right_clavicle",
                                                  "left_shoulder", "right_shoulder")]
    assert err[girdle].max() < 0.02 * view.height_px
    assert np.delete(err, girdle).max() < 0.012 * view.height_px
    analytic = match_pose(joints, None, image_sizes={"front": tuple(view.image_size)},
                          refine=False)
    before = np.linalg.norm(analytic.views["front"].joint_pixels - joints.positions, axis=1)
    assert err[girdle].max() < before[girdle].max()
    assert np.all(m.bone_scale > 0.1) and np.all(m.bone_scale < 3.0)


@pytest.mark.parametrize("preset", ["hero", "chibi", "heavy", "lanky"])
def test_generated_sheets_same_pose(renderer, preset):
    from sheetanim.examples.character_design import CharacterDesign
    from sheetanim.examples.sheet_generator import generate_model_sheet

    g = generate_model_sheet(CharacterDesign.preset(preset), height_px=400, side_pose="front",
                             renderer=renderer)
    h, w = g.image.shape[:2]
    m = match_pose(g.joints["front"], g.joints["side"], image_sizes={"front": (w, h),
                                                                     "side": (w, h)})
    assert not m.separate_poses
    for view in ("front", "side"):
        err = np.linalg.norm(m.views[view].joint_pixels - g.joints[view].positions, axis=1)
        assert np.nanmax(err) < 0.5
    true_scale = (np.linalg.norm(g.poses["front"].skeleton.offsets, axis=1)
                  / np.linalg.norm(canonical_skeleton().offsets, axis=1))
    ratio = m.bone_scale[1:] / true_scale[1:]
    # Proportions up to the one free unit (metres per pixel), which keeps the template height.
    np.testing.assert_allclose(ratio, np.median(ratio), rtol=0.02)


@pytest.mark.parametrize(("preset", "pose"), [("hero", "stride"), ("chibi", "gesture")])
def test_generated_sheets_other_side_pose(renderer, preset, pose):
    from sheetanim.examples.character_design import CharacterDesign
    from sheetanim.examples.sheet_generator import generate_model_sheet

    g = generate_model_sheet(CharacterDesign.preset(preset), height_px=400, side_pose=pose,
                             renderer=renderer)
    h, w = g.image.shape[:2]
    m = match_pose(g.joints["front"], g.joints["side"], image_sizes={"front": (w, h),
                                                                     "side": (w, h)})
    assert m.separate_poses
    for view in ("front", "side"):
        err = np.linalg.norm(m.views[view].joint_pixels - g.joints[view].positions, axis=1)
        assert np.nanmax(err) < 0.015 * g.height_px
