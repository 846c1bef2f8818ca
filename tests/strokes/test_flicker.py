import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.render._bone_curves import BoneCurve, FrameCurves
from sheetanim.strokes._flicker import (
    FlickerFrame,
    compare_frames,
    flicker_between,
    local_motion,
    mean_flicker,
    stroke_alpha,
    summarize_flicker,
)
from sheetanim.strokes._raster import render_strokes
from sheetanim.strokes._rigid_fit import rotation_matrix
from sheetanim.strokes._stroke import Stroke
from sheetanim.strokes._temporal_smoothing import FramePose

SIZE = (120, 100)


def _pose(pixels, bones):
    j = int(bones.max()) + 1
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (j, 1))
    return FramePose(0, quats, np.tile(np.eye(3), (j, 1, 1)), np.asarray(pixels, float),
                     np.asarray(bones))


def _curves(top0=((20, 30), (50, 30)), top1=((60, 30), (90, 30))):
    return FrameCurves((BoneCurve(0, "silhouette", top0, False),
                        BoneCurve(1, "silhouette", top1, False)), *SIZE)


def _scene():
    """Two bones: a square of vertices per bone, a stroke along each square's top edge."""
    ys, xs = np.mgrid[30:60:3, 20:90:3]
    pixels = np.column_stack([xs.ravel() + 0.5, ys.ravel() + 0.5])
    bones = (pixels[:, 0] >= 55).astype(np.int64)
    strokes = [Stroke.from_points([[22, 29.5], [48, 29.5]], 2.0),
               Stroke.from_points([[62, 29.5], [88, 29.5]], 2.0)]
    return pixels, bones, strokes, _curves()


def _frame(strokes, curves, pose):
    return FlickerFrame(render_strokes(strokes, SIZE), curves, pose)


def test_local_motion_follows_a_rigid_and_a_bending_body():
    pixels, bones, _, _ = _scene()
    rot, shift = rotation_matrix(np.radians(6.0)), np.array([3.3, -1.7])
    moved = pixels @ rot.T + shift
    affine = local_motion(_pose(pixels, bones), _pose(moved, bones), [[40.0, 30.0]], [0])
    # (The ridge that keeps thin neighbourhoods stable pulls a little towards the identity.)
    assert np.allclose(affine[0, :, :2], rot, atol=0.01)
    assert np.allclose(affine[0] @ [40.0, 30.0, 1.0], rot @ [40, 30] + shift, atol=0.05)
    # A bend: the right half turns about its left edge; points near the bend follow their own
    # side, which a single rigid motion of the bone could not do.
    bent = pixels.copy()
    right = pixels[:, 0] > 55
    bent[right] = (pixels[right] - [55, 45]) @ rot.T + [55, 45]
    affine = local_motion(_pose(pixels, bones * 0), _pose(bent, bones * 0),
                          [[30.0, 45.0], [85.0, 45.0]], [0, 0])
    assert np.allclose(affine[0, :, :2], np.eye(2), atol=0.05)
    assert np.allclose(affine[1, :, :2], rot, atol=0.05)


def test_strokes_moving_with_their_bones_do_not_flicker():
    pixels, bones, strokes, curves = _scene()
    rot = rotation_matrix(np.radians(6.0))
    shift = np.array([3.3, -1.7])
    right = bones == 1
    centre = pixels[right].mean(axis=0)
    moved_pixels = pixels.copy()
    moved_pixels[right] = (pixels[right] - centre) @ rot.T + centre + shift

    def move(points):
        return (np.asarray(points, float) - centre) @ rot.T + centre + shift

    after_strokes = [strokes[0], Stroke.from_points(move(strokes[1].points), 2.0)]
    after_curves = _curves(top1=move([[60, 30], [90, 30]]))
    before, after = _pose(pixels, bones), _pose(moved_pixels, bones)
    a, b = _frame(strokes, curves, before), _frame(after_strokes, after_curves, after)
    assert flicker_between(a, b) < 0.02
    # Without the body's motion the same change is flicker.
    still = _frame(after_strokes, curves, before)
    assert flicker_between(a, still) > 0.1


def test_redrawn_strokes_flicker_and_identical_frames_do_not():
    pixels, bones, strokes, curves = _scene()
    pose = _pose(pixels, bones)
    a = _frame(strokes, curves, pose)
    assert flicker_between(a, a) == pytest.approx(0.0, abs=1e-6)
    elsewhere = _frame([Stroke.from_points([[22, 70], [48, 70]], 2.0)], curves, pose)
    assert flicker_between(a, elsewhere) == pytest.approx(1.0)
    # Half the strokes replaced by strokes 4 px away: about half flickers.
    half = _frame([strokes[0], Stroke.from_points([[62, 25.5], [88, 25.5]], 2.0)], curves,
                  pose)
    assert 0.35 < flicker_between(a, half) < 0.65
    empty = _frame([], curves, pose)
    assert flicker_between(empty, empty) == 0.0


def test_a_changed_outline_excuses_its_strokes():
    """Where the body's outline itself changed shape (no motion carries the old one onto the
    new), strokes had to change and are not counted."""
    pixels, bones, strokes, curves = _scene()
    pose = _pose(pixels, bones)
    # Bone 1's outline (and its stroke) now runs 5 px lower although no vertex moved.
    lower = _curves(top1=[[60, 35], [90, 35]])
    later = [strokes[0], Stroke.from_points([[62, 34.5], [88, 34.5]], 2.0)]
    result = compare_frames(_frame(strokes, curves, pose), _frame(later, lower, pose))
    assert result.value == pytest.approx(0.0, abs=1e-3)
    assert 0.4 < result.counted_share < 0.6


def test_the_mean_streams_and_summarizes():
    pixels, bones, strokes, curves = _scene()
    frame = _frame(strokes, curves, _pose(pixels, bones))
    assert mean_flicker([frame] * 3) == pytest.approx(0.0, abs=1e-6)
    assert mean_flicker([frame]) == 0.0
    summary = summarize_flicker([frame] * 3)
    assert summary.pairs == 2 and summary.counted_share == pytest.approx(1.0)


def test_bad_input():
    pixels, bones, strokes, curves = _scene()
    pose = _pose(pixels, bones)
    frame = _frame(strokes, curves, pose)
    small = FlickerFrame(render_strokes(strokes, (60, 50)), curves, pose)
    with pytest.raises(InputError):
        flicker_between(frame, small)
    with pytest.raises(InputError):
        FlickerFrame(frame.lines, "curves", pose)
    with pytest.raises(InputError):
        summarize_flicker([(frame.lines, pose)])
    with pytest.raises(InputError):
        stroke_alpha(np.zeros((4, 4, 3), np.uint8))


@pytest.fixture(scope="module")
def example():
    from sheetanim.render._renderer import FrameRenderer
    from tests.animation_fixtures import registered_example

    with FrameRenderer() as renderer:
        project, _ = registered_example(renderer)
        yield project, renderer


def test_a_plain_redraw_of_the_outline_does_not_flicker_and_new_strokes_do(example):
    """On the default walk the boundary curves drawn as plain lines (no stroke choice, so no
    flicker of their own) score near 0: the measure follows the body. Strokes synthesized
    anew every frame score clearly higher."""
    from tests.flicker_fixtures import walk_frames

    project, renderer = example
    plain, _, _, _ = walk_frames(project, renderer, lines=False)
    synthesized, _, _, _ = walk_frames(project, renderer, smoothing=None)
    plain_summary, synthesized_summary = summarize_flicker(plain), summarize_flicker(synthesized)
    print(plain_summary, synthesized_summary)
    assert plain_summary.mean < 0.001
    assert synthesized_summary.mean > 10 * plain_summary.mean
    # Nearly all of the drawing is counted: the outline is carried almost everywhere.
    assert plain_summary.counted_share > 0.9 and synthesized_summary.counted_share > 0.9
