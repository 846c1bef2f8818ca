"""Automatic joint placement and joint validation on synthetic masks and the shared drawings."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.sheet._joint_placement import (
    REQUIRED_SHEET_JOINTS,
    left_right_swaps,
    place_joints,
    swap_left_right,
    unsure_joints,
    validate_joints,
)
from sheetanim.sheet._views import SheetView, ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS

MAJOR = ("pelvis", "chest", "head", "left_shoulder", "right_shoulder", "left_elbow",
         "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee",
         "right_knee", "left_ankle", "right_ankle")


def _view(mask: np.ndarray, name: str = "front") -> SheetView:
    ys, xs = np.nonzero(mask)
    box = (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    contour = max(contours, key=cv2.contourArea)[:, 0].astype(float)
    return SheetView(name, (mask.shape[1], mask.shape[0]), box,
                     mask[box[1]:box[3], box[0]:box[2]], contour)


def _stick_figure() -> tuple[np.ndarray, dict[str, tuple[float, float]]]:
    """A thick-lined figure (arms out and down, legs apart) and where its joints are."""
    j = {"head": (200, 70), "neck": (200, 115), "chest": (200, 150), "pelvis": (200, 260),
         "left_shoulder": (235, 145), "left_elbow": (285, 185), "left_wrist": (325, 225),
         "right_shoulder": (165, 145), "right_elbow": (115, 185), "right_wrist": (75, 225),
         "left_hip": (222, 268), "left_knee": (240, 360), "left_ankle": (255, 450),
         "right_hip": (178, 268), "right_knee": (160, 360), "right_ankle": (145, 450)}
    img = np.zeros((500, 400), np.uint8)
    cv2.circle(img, j["head"], 40, 255, -1)
    cv2.ellipse(img, (200, 200), (45, 75), 0, 0, 360, 255, -1)
    for a, b in (("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
                 ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
                 ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
                 ("right_hip", "right_knee"), ("right_knee", "right_ankle")):
        cv2.line(img, j[a], j[b], 255, 22)
    for w, sign in (("left_wrist", 1), ("right_wrist", -1)):
        cv2.circle(img, (j[w][0] + sign * 12, j[w][1] + 12), 16, 255, -1)
    for a in ("left_ankle", "right_ankle"):
        cv2.ellipse(img, (j[a][0], j[a][1] + 14), (22, 14), 0, 0, 360, 255, -1)
    return img > 0, j


def test_synthetic_figure_auto_placement():
    mask, truth = _stick_figure()
    view = _view(mask)
    joints = place_joints(view)
    assert joints.names == CANONICAL_JOINTS
    assert not np.any(np.isnan(joints.positions))
    height = view.height_px
    errors = {n: np.linalg.norm(joints.get(n) - truth[n]) / height for n in MAJOR}
    assert np.mean(list(errors.values())) < 0.06, errors
    assert max(errors.values()) < 0.12, errors
    assert left_right_swaps(joints) == []
    assert validate_joints(joints, view) == []
    top = joints.get("head_top")
    assert abs(top[1] - 30) < 0.03 * height


def test_known_joints_are_kept_and_missing_ones_derived():
    mask, truth = _stick_figure()
    view = _view(mask)
    pos = np.full((len(CANONICAL_JOINTS), 2), np.nan)
    for name in REQUIRED_SHEET_JOINTS + ("chest",):
        pos[CANONICAL_JOINTS.index(name)] = truth[name]
    known = ViewJoints("front", CANONICAL_JOINTS, pos)
    joints = place_joints(view, known=known)
    for name in REQUIRED_SHEET_JOINTS:
        np.testing.assert_array_equal(joints.get(name), truth[name])
    chest, head = joints.get("chest"), joints.get("head")
    neck = joints.get("neck")
    assert chest[1] > neck[1] > head[1]
    # At the gap between the head disc (down to y 110) and the body (from y 125).
    assert 105 < neck[1] < 130
    assert joints.get("head_top")[1] < 35   # top of the head disc (y 30)
    for side, sign in (("left", 1), ("right", -1)):
        hand, wrist = joints.get(f"{side}_hand"), joints.get(f"{side}_wrist")
        assert sign * (hand[0] - wrist[0]) > 0 and hand[1] > wrist[1]
        toe, ankle = joints.get(f"{side}_toe"), joints.get(f"{side}_ankle")
        assert toe[1] > ankle[1]
        clavicle = joints.get(f"{side}_clavicle")
        assert sign * (clavicle[0] - 200) > 0 and abs(clavicle[0] - 200) < 15


def test_side_view_places_toes_forward():
    img = np.zeros((400, 200), np.uint8)
    cv2.circle(img, (100, 50), 30, 255, -1)
    cv2.rectangle(img, (80, 80), (120, 220), 255, -1)
    cv2.rectangle(img, (88, 220), (112, 370), 255, -1)
    cv2.rectangle(img, (60, 360), (112, 380), 255, -1)   # feet pointing image-left
    view = _view(img > 0, "side")
    joints = place_joints(view)
    for side in ("left", "right"):
        assert joints.get(f"{side}_toe")[0] < joints.get(f"{side}_ankle")[0] - 10


def test_validate_joints_outside_image_and_swaps():
    mask, _truth = _stick_figure()
    view = _view(mask)
    joints = place_joints(view)
    pos = joints.positions.copy()
    pos[CANONICAL_JOINTS.index("left_wrist")] = (450, 100)
    with pytest.raises(InputError, match=r"outside the 400x500 image.*left_wrist"):
        validate_joints(ViewJoints("front", CANONICAL_JOINTS, pos), view)
    swapped = swap_left_right(joints, ["knee", "ankle"])
    assert left_right_swaps(swapped) == ["knee", "ankle"]
    warnings = validate_joints(swapped, view)
    assert any("swapped for knee, ankle" in w for w in warnings)
    pos = joints.positions.copy()
    pos[CANONICAL_JOINTS.index("head")] = (20, 480)   # inside the image, far off the figure
    warnings = validate_joints(ViewJoints("front", CANONICAL_JOINTS, pos), view)
    assert any("outside the character: head" in w for w in warnings)
    pos[CANONICAL_JOINTS.index("pelvis")] = np.nan
    with pytest.raises(InputError, match="lacks required joints pelvis"):
        validate_joints(ViewJoints("front", CANONICAL_JOINTS, pos), view)
    with pytest.raises(InputError, match="empty mask"):
        place_joints(SheetView("front", (10, 10), (0, 0, 5, 5), np.zeros((5, 5), bool),
                               np.array([[0.0, 0], [1, 0], [1, 1]])))


def test_confidence_known_joints_and_arms_against_the_body():
    mask, truth = _stick_figure()
    view = _view(mask)
    placed = place_joints(view)
    assert placed.confidence.shape == (len(CANONICAL_JOINTS),)
    # Limbs and crotch are clear (its head floats free of the body: no neck to find).
    limbs = [n for n in REQUIRED_SHEET_JOINTS if n.startswith(("left_", "right_"))]
    assert not set(unsure_joints(placed)) & {*limbs, "pelvis"}
    pos = np.full((len(CANONICAL_JOINTS), 2), np.nan)
    pos[CANONICAL_JOINTS.index("left_wrist")] = truth["left_wrist"]
    known = place_joints(view, known=ViewJoints("front", CANONICAL_JOINTS, pos))
    assert known.confidence[CANONICAL_JOINTS.index("left_wrist")] == 1.0
    np.testing.assert_array_equal(known.get("left_wrist"), truth["left_wrist"])
    # Placed joints given back (a project reopened) keep their positions and confidences.
    again = place_joints(view, known=placed)
    np.testing.assert_array_equal(again.positions, placed.positions)
    np.testing.assert_array_equal(again.confidence, placed.confidence)
    # A figure with its arms drawn against the body: the arms are a guess, and say so.
    img = np.zeros((500, 300), np.uint8)
    cv2.circle(img, (150, 60), 40, 255, -1)
    cv2.ellipse(img, (150, 210), (60, 110), 0, 0, 360, 255, -1)
    cv2.rectangle(img, (105, 300), (140, 480), 255, -1)
    cv2.rectangle(img, (160, 300), (195, 480), 255, -1)
    unsure = unsure_joints(place_joints(_view(img > 0)))
    assert {"left_elbow", "right_elbow", "left_wrist", "right_wrist"} <= set(unsure)
    assert not {"left_knee", "right_knee", "left_ankle", "right_ankle"} & set(unsure)


# Generated figures of other builds (400 px figure): (preset, mean, worst) reached on the front
# view and on the side view placed with the front's joints. The pelvis and shoulders of the
# heavy build are the weakest (thick thighs and arms).
GENERATED = (("chibi", 0.05, 0.09), ("lanky", 0.03, 0.055), ("heavy", 0.065, 0.12),
             ("hero", 0.035, 0.08))


@pytest.mark.parametrize(("preset", "mean", "worst"), GENERATED)
def test_generated_builds(renderer, preset, mean, worst):
    from sheetanim.examples import generate_model_sheet
    from sheetanim.examples.character_design import CharacterDesign
    from tests.joint_truth import generated_cases

    sheet = generate_model_sheet(CharacterDesign.preset(preset), height_px=400,
                                 side_pose="front", renderer=renderer)
    front = None
    for case in generated_cases(preset, sheet.image, sheet.joints):
        placed = place_joints(case.view, front=front)
        front = placed if case.view.name == "front" else front
        errors = case.errors(placed)
        assert np.mean(list(errors.values())) <= mean, (case.view.name, errors)
        assert max(errors.values()) <= worst, (case.view.name, errors)
        assert left_right_swaps(placed) == []


@pytest.mark.parametrize("preset", ["hero", "lanky"])
def test_a_side_view_in_a_stride_tells_the_legs_and_arms_apart(renderer, preset):
    from sheetanim.examples import generate_model_sheet
    from sheetanim.examples.character_design import CharacterDesign
    from tests.joint_truth import generated_cases

    sheet = generate_model_sheet(CharacterDesign.preset(preset), height_px=400,
                                 side_pose="stride", renderer=renderer)
    front_case, side_case = generated_cases(preset, sheet.image, sheet.joints)
    placed = place_joints(side_case.view, front=place_joints(front_case.view))
    errors = side_case.errors(placed)
    assert np.mean(list(errors.values())) <= 0.045, errors
    assert max(errors.values()) <= 0.1, errors
    # Facing image-left: the left leg strides forward, the right arm swings forward.
    assert placed.get("left_ankle")[0] < placed.get("right_ankle")[0]
    assert placed.get("right_wrist")[0] < placed.get("left_wrist")[0]


# The shared data's humanoid sheets: (mean, worst) reached per (sheet, view), a little over the
# benchmark's numbers. The goal (mean <= 3%, worst <= 8%) is met where listed at or
# under it; char2 misses it by a tenth of a percent, char1 by 0.3% (its wrists, shoulders and
# hips: annotated where the hand, the arm and the thigh meet the body). Side views are placed
# with their front view's joints, as sheetanim init does. The robot is not a human build (thin
# rods with big hands: its shoulders and wrists are off).
SHARED = {("kaykit_knight", "front"): (0.025, 0.055), ("kaykit_knight", "side"): (0.02, 0.055),
          ("kaykit_mage", "front"): (0.025, 0.075), ("kaykit_mage", "side"): (0.03, 0.055),
          ("kaykit_barbarian", "front"): (0.03, 0.065),
          ("kaykit_barbarian", "side"): (0.02, 0.05),
          ("quaternius_robot", "front"): (0.08, 0.175), ("quaternius_robot", "side"): (0.045, 0.06),
          ("char1", "front"): (0.04, 0.07), ("char2", "front"): (0.035, 0.07),
          ("char3", "front"): (0.03, 0.065), ("char4", "front"): (0.025, 0.045)}


@pytest.mark.parametrize(("sheet", "view"), list(SHARED), ids="-".join)
def test_shared_sheets_auto_vs_truth(shared_data, sheet, view):
    from tests.joint_truth import shared_cases

    cases = {(c.sheet, c.view.name): c for c in shared_cases(shared_data) if c.sheet == sheet}
    front = place_joints(cases[(sheet, "front")].view)
    case = cases[(sheet, view)]
    placed = front if view == "front" else place_joints(case.view, front=front)
    errors = case.errors(placed)
    mean, worst = SHARED[(sheet, view)]
    assert np.mean(list(errors.values())) <= mean, errors
    assert max(errors.values()) <= worst, errors
    assert left_right_swaps(placed) == []


def test_the_bundled_example_meets_the_goal_front_and_nearly_side():
    from pathlib import Path

    from tests.joint_truth import example_cases

    front, side = example_cases(Path(__file__).resolve().parents[2])
    placed = place_joints(front.view)
    errors = front.errors(placed)
    assert np.mean(list(errors.values())) <= 0.03, errors
    assert max(errors.values()) <= 0.08, errors
    # Its side view is drawn mid-stride: 3.8% and 7.9% reached.
    errors = side.errors(place_joints(side.view, front=placed))
    assert np.mean(list(errors.values())) <= 0.045, errors
    assert max(errors.values()) <= 0.085, errors


@pytest.mark.parametrize("char", ["char1", "char2", "char3", "char4"])
def test_shared_drawings_auto_vs_annotated(shared_data, char):
    import imageio.v3 as iio

    from sheetanim.io.joints_file import read_joints_file

    folder = shared_data / "drawings" / "animateddrawings" / char
    view = _view(iio.imread(folder / "mask.png") > 127)
    annotated = read_joints_file(folder / "char_cfg.yaml")["front"]
    auto = place_joints(view)
    errors = np.array([np.linalg.norm(auto.get(n) - annotated.get(n)) for n in MAJOR])
    errors /= view.height_px
    # Children's drawings: a plausible skeleton, not the annotation (the arm chains are the
    # weakest; see the report). Mean over the major joints within ~10% of the height.
    assert errors.mean() < 0.11, dict(zip(MAJOR, errors.round(3), strict=True))
    assert left_right_swaps(auto) == []
    filled = place_joints(view, known=annotated)
    assert not np.any(np.isnan(filled.positions))
    assert validate_joints(filled, view) == [] or all("outside the character" in w
                                                      for w in validate_joints(filled, view))
