import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.render import CameraPath, camera_for_frame, fit_frame_range


def _figure(raise_arm=0.0, x=0.0):
    """A stick figure's points: 1.8 m tall, an arm reaching ``raise_arm`` m above the head."""
    body = np.array([[x, 0.0, 0.0], [x, 1.8, 0.0], [x - 0.25, 1.4, 0.0], [x + 0.25, 1.4, 0.0]])
    hand = np.array([[x + 0.3, 1.8 + raise_arm, 0.1]])
    return np.vstack([body, hand])


def _pixels(path, frames, size=(160, 120)):
    total = len(frames)
    return [camera_for_frame(path, n, total, p, *size).project(p) for n, p in enumerate(frames)]


@pytest.mark.parametrize("follow", [False, True])
@pytest.mark.parametrize("camera", [CameraPath.fixed(0.0), CameraPath.fixed(30.0, 15.0),
                                    CameraPath.orbit(0, 180),
                                    CameraPath.fixed(0.0, projection="perspective")])
def test_every_frame_fits_with_the_margin(camera, follow):
    # The arm rises only in the middle of the range (a first-frame fit cuts it off) while
    # the figure walks 1 m to the right.
    frames = [_figure(0.6 * np.sin(np.pi * t), x=t) for t in np.linspace(0, 1, 21)]
    path = fit_frame_range(camera.__class__(**{**camera.__dict__, "follow": follow}), frames,
                           160, 120)
    border = 0.5 * path.margin * 120 / 2  # half the margin, in pixels, at the tighter side
    for px in _pixels(path, frames):
        assert px[:, 0].min() > border and px[:, 0].max() < 160 - border
        assert px[:, 1].min() > border and px[:, 1].max() < 120 - border
    if camera.projection == "orthographic" and camera.kind == "fixed":
        # And tight: some frame reaches the margin (within a pixel).
        edges = [min(px[:, 0].min(), 160 - px[:, 0].max(), px[:, 1].min(),
                     120 - px[:, 1].max()) for px in _pixels(path, frames)]
        assert min(edges) == pytest.approx(path.margin * 120 / 2, abs=1.0)


def test_a_first_frame_fit_cuts_off_the_raised_arm():
    frames = [_figure(0.0), _figure(0.6)]
    first = CameraPath.fixed(0.0).fitted(frames[0], 120)
    assert _pixels(first, frames)[1][:, 1].min() < 0  # the hand is above the picture
    shot = fit_frame_range(CameraPath.fixed(0.0, follow=False), frames, 160, 120)
    assert _pixels(shot, frames)[1][:, 1].min() > 0


def test_a_shot_keeps_one_look_at_point():
    frames = [_figure(x=t) for t in (0.0, 2.0)]
    shot = fit_frame_range(CameraPath.fixed(0.0, follow=False), frames, 120, 120)
    assert shot.centre[0] == pytest.approx(1.025)  # the middle of -0.25 .. 2.3
    a, b = _pixels(shot, frames, (120, 120))
    assert b[:, 0].mean() - a[:, 0].mean() == pytest.approx(2.0 / shot.metres_per_pixel)


def test_fixed_scales_and_bad_frames():
    fixed = CameraPath.fixed(0.0, metres_per_pixel=0.01)
    assert fit_frame_range(fixed, [_figure()], 64, 64) is fixed
    for bad in ([], [np.zeros((0, 3))], [np.full((2, 3), np.nan)]):
        with pytest.raises(InputError):
            fit_frame_range(CameraPath.fixed(0.0), bad, 64, 64)
