import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.motion import STICK_JOINTS, StickFigure, stick_parent_names
from tests.stick_figures import drawn, walk_points


def _joints():
    figure = drawn(walk_points())
    return {n: tuple(p) for n, p in zip(figure.names, figure.points, strict=True)}


def test_names_are_sorted_canonically_and_bones_run_from_the_nearest_drawn_ancestor():
    joints = _joints()
    shuffled = dict(reversed(list(joints.items())))
    figure = StickFigure.from_mapping(shuffled, {"left_wrist": 2}, frame=4)
    assert figure.names == STICK_JOINTS and figure.frame == 4
    assert figure.thickness[figure.index("left_wrist")] == 2 and figure.thickness.sum() == 2
    assert figure.names[figure.parents[figure.index("chest")]] == "pelvis"  # no spine drawn
    assert figure.names[figure.parents[figure.index("left_shoulder")]] == "chest"
    wrist, elbow = figure.index("left_wrist"), figure.index("left_elbow")
    assert figure.drawn_lengths[wrist] == pytest.approx(
        np.linalg.norm(figure.points[wrist] - figure.points[elbow]))
    assert not figure.points.flags.writeable
    assert stick_parent_names(("pelvis", "spine", "chest")) == (None, "pelvis", "spine")


def test_joints_of_different_bones_may_cross():
    joints = _joints()
    joints["right_wrist"] = joints["left_wrist"]
    StickFigure.from_mapping(joints)


@pytest.mark.parametrize(("change", "message"), [
    (lambda j: j.pop("left_knee"), "frame 3: joint left_knee is missing"),
    (lambda j: j.__setitem__("left_elbow", (np.nan, 1.0)),
     "frame 3: joint left_elbow is not at a finite point"),
    (lambda j: j.__setitem__("right_knee", j["right_hip"]),
     "frame 3: joints right_hip and right_knee lie on one point"),
    (lambda j: j.__setitem__("tail", (1.0, 2.0)), "frame 3: unknown joint 'tail'"),
    (lambda j: j.__setitem__("neck", (1.0, "a")), "frame 3: joint neck: expected"),
])
def test_bad_figures_get_one_line_naming_frame_and_joint(change, message):
    joints = _joints()
    change(joints)
    with pytest.raises(InputError, match=message) as caught:
        StickFigure.from_mapping(joints, frame=3)
    assert "\n" not in str(caught.value)


def test_bad_thickness_is_refused():
    joints = _joints()
    with pytest.raises(InputError, match="frame 0: joint head has a negative stroke count"):
        StickFigure.from_mapping(joints, {"head": -1})
    with pytest.raises(InputError, match="thickness given for joint left_toe"):
        StickFigure.from_mapping(joints, {"left_toe": 1})
