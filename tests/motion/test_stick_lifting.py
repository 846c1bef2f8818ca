import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.errors import InputError
from sheetanim.motion import (
    LAYERS,
    LiftedPose,
    StickFigure,
    drawing_scale,
    lift_stick_figure,
    lift_stick_figures,
    true_lengths,
)
from sheetanim.motion._stick_ranges import (
    effective_limits,
    euler_xyz,
    local_angles,
    quick_world_rotations,
    range_excess,
    within_range,
)
from sheetanim.skeleton import canonical_skeleton
from tests.stick_figures import (
    PIXELS_PER_METRE,
    drawn,
    posed_points,
    turned,
    walk_points,
)
from tests.stick_figures import true_lengths as lengths_of

# Thigh forward, knee bent, arms down and bent: seen a little from the side.
_STEP = {"left_hip": (-40, 0, 0), "left_knee": (70, 0, 0), "right_hip": (-10, 0, 0),
         "right_knee": (20, 0, 0), "left_shoulder": (0, 0, -70), "right_shoulder": (0, 0, 70),
         "left_elbow": (0, -30, 0), "right_elbow": (0, 30, 0)}


def _lift(points, **options):
    figure = drawn(points, thickness=options.pop("thickness", False))
    return figure, lift_stick_figure(figure, bone_lengths=lengths_of(points),
                                     pixels_per_metre=PIXELS_PER_METRE, **options)


def test_a_known_pose_round_trips_with_thickness_cues():
    points = walk_points(7, azimuth=130.0)
    figure, pose = _lift(points, thickness=True)
    assert isinstance(pose, LiftedPose) and pose.names == figure.names
    np.testing.assert_allclose(pose.positions, points, atol=1e-6)
    assert pose.corrections == () and pose.ambiguous == ()
    assert pose.settled_by[0] == "root"
    assert set(pose.settled_by[1:]) <= {"thickness", "drawing"}
    np.testing.assert_allclose(pose.origin, figure.points[0])
    assert pose.pixels_per_metre == PIXELS_PER_METRE


def test_ranges_of_motion_settle_a_bent_knee():
    points = posed_points(_STEP, azimuth=20.0)
    figure, pose = _lift(points, layers=("ranges",))
    ankle, knee = figure.index("left_ankle"), figure.index("left_knee")
    assert points[ankle, 2] - points[knee, 2] < -0.2  # the shin goes back, away
    assert pose.positions[ankle, 2] - pose.positions[knee, 2] == pytest.approx(
        points[ankle, 2] - points[knee, 2])
    assert pose.settled_by[ankle] == "ranges"
    # The knee drawn the other way round is a knee bent forward: refused by the ranges.
    mirrored = points * [1, 1, -1]
    excess = _excess(figure, mirrored)
    assert excess[canonical_skeleton().index("left_hip")] > np.radians(30)


def _excess(figure, points):
    skeleton = canonical_skeleton()
    world = quick_world_rotations(skeleton, {n: points[i][None] for i, n in
                                             enumerate(figure.names)})
    lower, upper = effective_limits(skeleton, figure.names)
    return range_excess(local_angles(skeleton, world), lower, upper)[0]


def test_without_any_layer_foreshortened_bones_are_ambiguous():
    points = walk_points(3, azimuth=60.0)
    _, pose = _lift(points, layers=())
    assert pose.ambiguous and set(pose.ambiguous) <= set(pose.names)


def test_coherence_with_the_previous_key_settles_what_ranges_cannot():
    # An arm swung forward or back by the same angle draws the same, within every range.
    forward = posed_points({**_STEP, "left_shoulder": (0, -35, -80)}, azimuth=10.0)
    figure = drawn(forward)
    wrist = figure.index("left_elbow")
    truth = forward[wrist, 2] - forward[figure.parents[wrist], 2]
    previous = LiftedPose(figure.names, forward, (), (), forward, ("root",) * 16,
                          figure.points[0], PIXELS_PER_METRE)
    _, pose = _lift(forward, previous=previous)
    assert pose.positions[wrist, 2] - pose.positions[figure.parents[wrist], 2] == \
        pytest.approx(truth)
    flipped = forward * [1, 1, -1]
    mirrored = LiftedPose(figure.names, flipped, (), (), flipped, ("root",) * 16,
                          figure.points[0], PIXELS_PER_METRE)
    _, other = _lift(forward, previous=mirrored, layers=("coherence",))
    assert other.positions[wrist, 2] - other.positions[figure.parents[wrist], 2] == \
        pytest.approx(-truth)


def test_a_sequence_is_lifted_coherently_and_each_key_keeps_its_frame():
    keys = [walk_points(f, azimuth=30.0) for f in (0, 4, 8, 12)]
    figures = [drawn(k, frame=i) for i, k in enumerate(keys)]
    lifted = lift_stick_figures(figures, bone_lengths=[lengths_of(k) for k in keys],
                                pixels_per_metre=PIXELS_PER_METRE)
    assert [p.frame for p in lifted] == [0, 1, 2, 3]
    errors = [np.linalg.norm(p.positions - k, axis=1).mean() for p, k in zip(lifted, keys,
                                                                             strict=True)]
    assert np.median(errors) < 0.05
    with pytest.raises(InputError, match="one bone-length mapping or 4"):
        lift_stick_figures(figures, bone_lengths=[lengths_of(keys[0])])


def test_a_thickness_cue_against_the_ranges_is_swapped_and_the_original_kept():
    # An elbow bent 60 degrees backwards, its strokes saying so.
    points = posed_points({"left_shoulder": (0, 0, -60), "left_elbow": (0, 60, 0)})
    figure, pose = _lift(points, thickness=True)
    np.testing.assert_allclose(pose.uncorrected, points, atol=1e-9)
    assert [(c.joint, c.kind) for c in pose.corrections] == [("left_shoulder", "swap")]
    assert pose.corrections[0].degrees > 10
    assert _excess(figure, pose.positions).max() < np.radians(10)
    # Refused corrections: the pose as drawn.
    _, plain = _lift(points, thickness=True, correct=False)
    np.testing.assert_allclose(plain.positions, points, atol=1e-9)


def test_lengths_default_to_the_template_scaled_and_the_scale_to_the_drawing():
    points = walk_points()
    figure = drawn(points)
    template = true_lengths(figure, None)
    knee = figure.index("left_knee")
    assert template[knee] == pytest.approx(0.41, abs=0.01)  # hip to knee of the template
    halved = true_lengths(figure, {"left_knee": template[knee] / 2})
    np.testing.assert_allclose(halved, template / 2)
    # The least foreshortened bone lies in the picture: the scale is at most the true one.
    estimated = drawing_scale(figure, lengths_of_array(figure, points), None)
    assert estimated == pytest.approx(PIXELS_PER_METRE, rel=0.02)


def lengths_of_array(figure, points):
    return np.array([0.0] + [lengths_of(points)[n] for n in figure.names[1:]])


def test_an_overlong_bone_is_refused_naming_frame_and_joint():
    points = walk_points()
    figure = drawn(points, frame=5)
    lengths = lengths_of(points)
    lengths["right_elbow"] *= 0.6
    with pytest.raises(InputError, match="frame 5: joint right_elbow: its bone is drawn") as e:
        lift_stick_figure(figure, bone_lengths=lengths, pixels_per_metre=PIXELS_PER_METRE)
    assert "\n" not in str(e.value)
    with pytest.raises(InputError, match="frame 5: joint spine"):
        lift_stick_figure(figure, bone_lengths={"spine": 0.1})
    with pytest.raises(InputError, match="unknown layers"):
        lift_stick_figure(figure, layers=("magic",))
    assert set(LAYERS) == {"thickness", "ranges", "coherence"}


def test_euler_angles_match_scipy_and_take_the_triple_inside_the_range():
    rotations = Rotation.random(50, random_state=3)
    angles = euler_xyz(rotations.as_matrix())
    np.testing.assert_allclose(Rotation.from_euler("XYZ", angles).as_matrix(),
                               rotations.as_matrix(), atol=1e-9)
    # An elbow flexed 150 degrees about its middle axis.
    elbow = euler_xyz(Rotation.from_euler("XYZ", [0, -150, 0], degrees=True).as_matrix())
    skeleton = canonical_skeleton()
    j = skeleton.index("left_elbow")
    inside = within_range(elbow, skeleton.lower_limits[j], skeleton.upper_limits[j])
    np.testing.assert_allclose(np.degrees(inside), [0, -150, 0], atol=1e-6)


def test_the_camera_frame_is_x_right_y_up_z_toward_the_viewer():
    # A forearm pointing at the camera: its wrist comes nearer (z up) and is drawn short.
    points = posed_points({"left_shoulder": (0, 0, -80), "left_elbow": (0, -80, 0)})
    figure, pose = _lift(points, thickness=True)
    wrist = figure.index("left_wrist")
    assert pose.positions[wrist, 2] > pose.positions[figure.index("left_elbow"), 2] + 0.2
    assert pose.position("head")[1] > 0.5 and pose.position("left_shoulder")[0] > 0.1
    assert figure.points[figure.index("head"), 1] < figure.points[0, 1]  # y down in pixels
    assert turned(points, 0.0).shape == (16, 3)
    with pytest.raises(InputError, match="no joint left_toe"):
        pose.position("left_toe")
    with pytest.raises(InputError, match="expected a StickFigure"):
        lift_stick_figure(StickFigure)
