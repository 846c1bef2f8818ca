import itertools

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.render._bone_curves import BoneCurve, FrameCurves
from sheetanim.strokes._stroke import Stroke
from sheetanim.strokes._temporal_smoothing import (
    FramePose,
    SmoothingOptions,
    joint_angle_change,
    smooth_frame,
)


def _quat(axis, degrees):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    half = np.radians(degrees) / 2
    return np.concatenate([axis * np.sin(half), [np.cos(half)]])


def _rot(axis, degrees):
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(_quat(axis, degrees)).as_matrix()


def _pose(frame, pixels, local=None, view=None):
    j = 2
    local = np.tile([0.0, 0.0, 0.0, 1.0], (j, 1)) if local is None else local
    view = np.tile(np.eye(3), (j, 1, 1)) if view is None else view
    bones = np.array([0] * (len(pixels) // 2) + [1] * (len(pixels) - len(pixels) // 2))
    return FramePose(frame, local, view, np.asarray(pixels, float), bones)


def test_joint_angle_change_is_the_local_angle_or_the_roots_swing_off_the_image_plane():
    pixels = np.zeros((4, 2))
    rest = _pose(0, pixels)
    local = np.array([[0, 0, 0, 1], _quat([1, 0, 0], 7.0)])
    assert joint_angle_change(rest, _pose(1, pixels, local=local)) == pytest.approx([0, 7])
    # A turn of the body in the image plane (about the view axis) is what the 2D motion
    # reproduces; a swing of one bone alone (its parents' angles) is not a viewpoint change.
    in_plane = np.stack([_rot([0, 0, 1], 30.0), np.eye(3)])
    assert joint_angle_change(rest, _pose(1, pixels, view=in_plane)) == pytest.approx(
        [0, 0], abs=1e-6)
    child_swing = np.stack([np.eye(3), _rot([0, 1, 0], 12.0)])
    assert joint_angle_change(rest, _pose(1, pixels, view=child_swing)) == pytest.approx(
        [0, 0], abs=1e-6)
    # The whole body turning away from the camera changes every bone's outline.
    out_of_plane = np.stack([_rot([0, 1, 0], 12.0), _rot([0, 1, 0], 12.0)])
    assert joint_angle_change(rest, _pose(1, pixels, view=out_of_plane)) == pytest.approx(
        [12, 12])


def _curves(offset=0.0):
    line = np.column_stack([np.linspace(10, 90, 81), np.full(81, 50.0 + offset)])
    return FrameCurves((BoneCurve(1, "silhouette", line, False),), 100, 100)


def test_strokes_are_reused_moved_while_the_pose_stays_close():
    calls = []

    def synthesize(curves):
        calls.append(curves[0].bone)
        p = curves[0].points
        return (Stroke.from_points(p[: len(p) // 2 + 2]), Stroke.from_points(p[len(p) // 2:]))

    pixels = np.column_stack([np.linspace(10, 90, 20), np.full(20, 50.0)])
    first = smooth_frame(_curves(), _pose(0, pixels), None, synthesize, SmoothingOptions())
    assert calls == [1] and not first.reused
    # The bone moves 1.5 px down: its strokes follow without a new synthesis.
    second = smooth_frame(_curves(1.5), _pose(1, pixels + [0, 1.5]), first.state, synthesize,
                          SmoothingOptions())
    assert calls == [1] and second.reused == {1}
    assert np.allclose(second.strokes[0].points, first.strokes[0].points + [0, 1.5])
    # Past the threshold (local angle 8 degrees) the bone is synthesized anew.
    bent = np.array([[0, 0, 0, 1], _quat([1, 0, 0], 8.0)])
    third = smooth_frame(_curves(1.5), _pose(2, pixels + [0, 1.5], local=bent), second.state,
                         synthesize, SmoothingOptions())
    assert calls == [1, 1] and not third.reused
    # Smoothing off: always anew.
    smooth_frame(_curves(1.5), _pose(1, pixels + [0, 1.5]), first.state, synthesize, None)
    assert calls == [1, 1, 1]


def test_uncovered_curve_is_filled_and_strokes_off_the_curve_dropped():
    def synthesize(curves):
        return tuple(Stroke.from_points(c.points) for c in curves)

    pixels = np.column_stack([np.linspace(10, 90, 20), np.full(20, 50.0)])
    short = FrameCurves((BoneCurve(1, "silhouette", _curves().curves[0].points[:60], False),),
                        100, 100)
    first = smooth_frame(short, _pose(0, pixels), None, synthesize, SmoothingOptions())
    # The curve grew by 20 px: the old stroke stays and a new one covers the rest.
    second = smooth_frame(_curves(), _pose(1, pixels), first.state, synthesize,
                          SmoothingOptions())
    assert second.reused == {1} and len(second.strokes) == 2
    assert np.array_equal(second.strokes[0].points, first.strokes[0].points)
    assert second.strokes[1].points[:, 0].max() == pytest.approx(90, abs=1)


def _limb(t):
    """Frame ``t`` of a limb turning 3 degrees a frame about (50, 50) while it foreshortens
    (a swing out of the image plane): its closed outline and its vertices' pixels."""
    angle = np.radians(3.0 * t)
    length = 30.0 + 12.0 * np.cos(2 * np.pi * t / 45)
    s = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    local = np.column_stack([length * (1 + np.cos(s)), 9.0 * np.sin(s)])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    outline = local @ rot.T + 50.0
    inside = np.column_stack([np.repeat(np.linspace(0, 2, 9), 3) * length,
                              np.tile([-6.0, 0.0, 6.0], 9)]) @ rot.T + 50.0
    curves = FrameCurves((BoneCurve(1, "silhouette", outline, True),), 100, 100)
    local_rotations = np.array([[0, 0, 0, 1], _quat([0, 0, 1], 3.0 * t)])
    pose = FramePose(t, local_rotations, np.tile(np.eye(3), (2, 1, 1)),
                     np.vstack([[[50.0, 50.0]], inside]), np.array([0] + [1] * len(inside)))
    return curves, pose


def test_strokes_carried_along_a_slow_long_turn_stay_on_the_outline():
    """Under the frame-to-frame test a bone turning 3 degrees a frame is never past the
    threshold; over 90 frames (270 degrees, the outline changing shape) the re-fit and the
    guards must keep its strokes on the outline, in few pieces."""
    from sheetanim.strokes._metrics import coverage, fidelity

    def synthesize(curves):
        out = []
        for c in curves:
            p = c.points
            n = len(p)
            cuts = [0, n // 3, 2 * n // 3, n] if c.closed else [0, n]
            for a, b in itertools.pairwise(cuts):
                idx = np.arange(a, b + 3 if c.closed else b) % n
                wobble = 0.8 * np.sin(np.linspace(0, np.pi, len(idx)))[:, None]
                out.append(Stroke.from_points(p[idx] + wobble * [0.0, 1.0]))
        return tuple(out)

    state, reused = None, 0
    for t in range(91):
        curves, pose = _limb(t)
        smoothed = smooth_frame(curves, pose, state, synthesize, SmoothingOptions())
        state = smoothed.state
        reused += 1 in smoothed.reused
        assert fidelity(smoothed.strokes, curves) >= 0.95, t
        assert coverage(smoothed.strokes, curves) >= 0.9, t
        # Cut apart and gap-filled, its 3 lines must not break into ever more pieces.
        assert len(smoothed.strokes) <= 5, t
    assert joint_angle_change(_limb(0)[1], _limb(90)[1])[1] == pytest.approx(90.0)
    assert reused >= 60  # mostly carried, so the guards did the work, not the threshold


def test_options_are_checked():
    with pytest.raises(InputError):
        SmoothingOptions(threshold_deg=-1)
    with pytest.raises(InputError):
        SmoothingOptions(min_fidelity=2)
    with pytest.raises(InputError):
        smooth_frame("curves", None, None, None)


def test_smoothing_cuts_flicker_on_the_default_walk_and_keeps_fidelity(example):
    from sheetanim.strokes._flicker import summarize_flicker
    from tests.flicker_fixtures import walk_frames

    project, _, renderer = example
    results = {}
    for name, smoothing in (("off", None), ("default", SmoothingOptions()),
                            ("since strokes", SmoothingOptions(since="strokes"))):
        frames, fids, reused, _ = walk_frames(project, renderer, smoothing=smoothing)
        results[name] = (summarize_flicker(frames).mean, float(fids.mean()), fids.min(), reused)
    print(results)
    off = results["off"][0]
    for name in ("default", "since strokes"):
        _flicker, mean_fidelity, min_fidelity, reused = results[name]
        assert mean_fidelity >= 0.95 and min_fidelity >= 0.9, name
        assert reused > 0.7, name
    # The default (the paper's frame-to-frame test) cuts flicker at least 3x (issue 5); the
    # change since the bone's last synthesis re-synthesizes a walking leg every other frame
    # and cuts it about 2.5x.
    assert SmoothingOptions().since == "previous"
    assert results["default"][0] * 3 <= off
    assert results["since strokes"][0] * 2 <= off
