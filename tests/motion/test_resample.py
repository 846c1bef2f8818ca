import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from sheetanim.errors import InputError
from sheetanim.motion import Motion, common_rate, default_motion, resample, slerp


def _walk(fps):
    return default_motion("walk", fps=fps)


@pytest.mark.parametrize(("fps", "rate"), [(120, 60), (29.99997, 30), (24, 24), (25, 25),
                                           (23.976, 24), (100, 60), (12, 24), (50, 60)])
def test_common_rate_is_the_nearest_usual_one(fps, rate):
    assert common_rate(fps) == rate


def test_slerp_matches_scipy():
    rng = np.random.default_rng(3)
    a, b = Rotation.random(2, random_state=rng)
    t = np.linspace(0, 1, 9)
    ours = slerp(np.broadcast_to(a.as_quat(), (9, 4)), np.broadcast_to(b.as_quat(), (9, 4)), t)
    theirs = Slerp([0, 1], Rotation.concatenate([a, b]))(t)
    assert np.allclose(Rotation.from_quat(ours).as_matrix(), theirs.as_matrix(), atol=1e-9)


def test_120_fps_at_24_keeps_every_fifth_frame_and_the_duration():
    source = _walk(120.0)
    out = resample(source, 24.0)
    assert out.fps == 24.0 and out.frames == round(source.frames / 5)
    assert out.frames / out.fps == pytest.approx(source.frames / source.fps, abs=0.5 / 24)
    # The output times fall on every fifth source frame: those poses, unchanged.
    assert np.allclose(out.positions, source.positions[::5][:out.frames], atol=1e-9)


def test_upsampling_interpolates_between_frames():
    source = _walk(30.0)
    out = resample(source, 60.0)
    assert out.frames == 2 * source.frames
    assert np.allclose(out.root_positions[1],
                       (source.root_positions[0] + source.root_positions[1]) / 2)
    # Odd frames lie between their neighbours' source frames (slerp halfway, per joint).
    dots = np.abs(np.sum(out.rotations[1] * source.rotations[0], axis=-1))
    back = np.abs(np.sum(out.rotations[1] * source.rotations[1], axis=-1))
    assert np.allclose(dots, back, atol=1e-9)


def test_a_nearly_equal_rate_relabels_without_interpolating():
    source = Motion(_walk(30.0).skeleton, _walk(30.0).rotations, _walk(30.0).root_positions,
                    29.99997)
    out = resample(source, 30.0)
    assert out.fps == 30.0 and np.array_equal(out.rotations, source.rotations)


def test_bad_rates_are_refused():
    for fps in (0, -1, float("nan")):
        with pytest.raises(InputError):
            resample(_walk(30.0), fps)
        with pytest.raises(InputError):
            common_rate(fps)
