import numpy as np
import pytest

from sheetanim.bone_curves import BoneCurve, FrameCurves
from sheetanim.errors import InputError
from sheetanim.flicker import carried_strokes, flicker_between, mean_flicker, stroke_alpha
from sheetanim.rigid_fit import rotation_matrix
from sheetanim.stroke_raster import render_strokes
from sheetanim.strokes import Stroke
from sheetanim.temporal_smoothing import FramePose

SIZE = (120, 100)


def _pose(pixels, bones):
    j = int(bones.max()) + 1
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (j, 1))
    return FramePose(0, quats, np.tile(np.eye(3), (j, 1, 1)), np.asarray(pixels, float),
                     np.asarray(bones))


def _scene():
    """Two bones: a square region per bone, a stroke along each square's top edge."""
    bone_ids = np.full(SIZE[::-1], -1, np.int16)
    bone_ids[30:60, 20:50] = 0
    bone_ids[30:60, 60:90] = 1
    ys, xs = np.mgrid[30:60:3, 20:90:3]
    pixels = np.column_stack([xs.ravel() + 0.5, ys.ravel() + 0.5])
    bones = (pixels[:, 0] >= 55).astype(np.int64)
    strokes = [Stroke.from_points([[22, 29.5], [48, 29.5]], 2.0),
               Stroke.from_points([[62, 29.5], [88, 29.5]], 2.0)]
    curves = FrameCurves((BoneCurve(0, "silhouette", [[20, 30], [50, 30]], False),
                          BoneCurve(1, "silhouette", [[60, 30], [90, 30]], False)), *SIZE)
    return bone_ids, pixels, bones, strokes, curves


def test_strokes_moving_with_their_bones_do_not_flicker():
    bone_ids, pixels, bones, strokes, curves = _scene()
    rot = rotation_matrix(np.radians(6.0))
    shift = np.array([3.3, -1.7])
    moved_pixels = pixels.copy()
    right = bones == 1
    centre = pixels[right].mean(axis=0)
    moved_pixels[right] = (pixels[right] - centre) @ rot.T + centre + shift
    after_strokes = [strokes[0], Stroke.from_points(
        (strokes[1].points - centre) @ rot.T + centre + shift, 2.0)]
    before, after = _pose(pixels, bones), _pose(moved_pixels, bones)
    a = render_strokes(strokes, SIZE)
    b = render_strokes(after_strokes, SIZE)
    assert flicker_between(a, b, bone_ids, before, after, curves=curves) < 0.02
    # Without the body's motion the same change is flicker.
    assert flicker_between(a, b, bone_ids, before, before, curves=curves) > 0.1


def test_redrawn_strokes_flicker_and_identical_frames_do_not():
    bone_ids, pixels, bones, strokes, curves = _scene()
    pose = _pose(pixels, bones)
    a = render_strokes(strokes, SIZE)
    assert flicker_between(a, a, bone_ids, pose, pose) == pytest.approx(0.0, abs=1e-6)
    elsewhere = render_strokes([Stroke.from_points([[22, 70], [48, 70]], 2.0)], SIZE)
    assert flicker_between(a, elsewhere, bone_ids, pose, pose) == pytest.approx(1.0)
    # Half the strokes replaced by strokes 4 px away: about half flickers.
    half = render_strokes([strokes[0], Stroke.from_points([[62, 25.5], [88, 25.5]], 2.0)],
                          SIZE)
    assert 0.35 < flicker_between(a, half, bone_ids, pose, pose, curves=curves) < 0.65
    empty = np.zeros_like(a)
    assert flicker_between(empty, empty, bone_ids, pose, pose) == 0.0


def test_carried_strokes_keep_their_coverage_and_the_mean_streams():
    bone_ids, pixels, bones, strokes, curves = _scene()
    pose = _pose(pixels, bones)
    alpha = stroke_alpha(render_strokes(strokes, SIZE))
    shifted = _pose(pixels + [5.0, 0.0], bones)
    carried = carried_strokes(alpha, bone_ids, pose, shifted, curves)
    assert carried.sum() == pytest.approx(alpha.sum(), rel=0.02)
    assert np.allclose(carried[:, 5:], alpha[:, :-5], atol=1e-3)
    layer = render_strokes(strokes, SIZE)
    assert mean_flicker([(layer, bone_ids, pose)] * 3) == pytest.approx(0.0, abs=1e-6)
    assert mean_flicker([(layer, bone_ids, pose)]) == 0.0


def test_bad_input():
    bone_ids, pixels, bones, strokes, _ = _scene()
    pose = _pose(pixels, bones)
    layer = render_strokes(strokes, SIZE)
    with pytest.raises(InputError):
        flicker_between(layer, layer[:50], bone_ids, pose, pose)
    with pytest.raises(InputError):
        flicker_between(layer, layer, bone_ids[:50], pose, pose)
    with pytest.raises(InputError):
        stroke_alpha(np.zeros((4, 4, 3), np.uint8))
