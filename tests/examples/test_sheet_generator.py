"""Synthetic model sheets: determinism, proportions, inked outline vs masks, joints, layout."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.examples import (
    BUNDLED_EXAMPLE_FILES,
    PRESET_NAMES,
    CharacterDesign,
    bundled_example_sheet,
    generate_model_sheet,
)
from sheetanim.io.joints_file import read_joints_file
from sheetanim.render._skinning import skin
from sheetanim.skeleton import CANONICAL_JOINTS, END_JOINTS
from sheetanim.template import BodyShape

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SMALL = 360  # figure height for most tests: fast, still many pixels per limb
INK_LUMA = 80  # darker than any fill except near-black shoes/hair, which lie inside the mask


@pytest.fixture(scope="module")
def sheets(renderer):
    """Every preset at a small size, plus the template's own proportions as a reference."""
    out = {name: generate_model_sheet(CharacterDesign.preset(name), height_px=SMALL,
                                      renderer=renderer) for name in PRESET_NAMES}
    hero = CharacterDesign.preset("hero")
    plain = CharacterDesign("plain", BodyShape.default(), hero.colours, hero.front_angles)
    out["plain"] = generate_model_sheet(plain, height_px=SMALL, renderer=renderer)
    return out


def _joint(sheet, view, name):
    return sheet.joints[view].get(name)


def _figure_height(mask):
    rows = np.flatnonzero(mask.any(axis=1))
    return rows[-1] - rows[0] + 1


def _luma(image):
    return image.astype(np.float64) @ [0.299, 0.587, 0.114]


def _head_ratio(sheet):
    head, top = _joint(sheet, "front", "head"), _joint(sheet, "front", "head_top")
    return (head[1] - top[1]) / _figure_height(sheet.masks["front"])


def _thigh_width(sheet):
    """Width of the mask run through the middle of the left thigh, over figure height."""
    mid = (_joint(sheet, "front", "left_hip") + _joint(sheet, "front", "left_knee")) / 2
    x, y = int(mid[0]), int(mid[1])
    row = sheet.masks["front"][y]
    assert row[x]
    left = x - np.flatnonzero(~row[:x][::-1])[0]
    right = x + np.flatnonzero(~row[x:])[0]
    return (right - left) / _figure_height(sheet.masks["front"])


def test_same_seed_same_sheet_other_seed_other_strokes(renderer):
    design = CharacterDesign.preset("chibi")
    a = generate_model_sheet(design, height_px=240, seed=3, renderer=renderer)
    b = generate_model_sheet(design, height_px=240, seed=3, renderer=renderer)
    c = generate_model_sheet(design, height_px=240, seed=4, renderer=renderer)
    assert np.array_equal(a.image, b.image)
    assert np.abs(a.image.astype(int) - c.image.astype(int)).max() > 60  # strokes moved
    for view in ("front", "side"):  # the truth does not depend on the seed
        assert np.array_equal(a.masks[view], c.masks[view])
        assert np.array_equal(a.joints[view].positions, c.joints[view].positions)


def test_presets_have_cartoon_proportions(sheets):
    plain = sheets["plain"]
    assert _head_ratio(sheets["chibi"]) > 1.6 * _head_ratio(plain)
    assert _head_ratio(sheets["hero"]) > 1.1 * _head_ratio(plain)
    assert _head_ratio(sheets["lanky"]) < 0.85 * _head_ratio(plain)
    assert _thigh_width(sheets["heavy"]) > 1.3 * _thigh_width(plain)
    assert _thigh_width(sheets["lanky"]) < 0.75 * _thigh_width(plain)
    # Short chibi legs, long lanky ones (hip height over figure height).
    def leg(s):
        ground = np.flatnonzero(s.masks["front"].any(axis=1))[-1]
        return (ground - _joint(s, "front", "left_hip")[1]) / _figure_height(s.masks["front"])
    assert leg(sheets["chibi"]) < 0.8 * leg(plain)
    assert leg(sheets["lanky"]) > 1.05 * leg(plain)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_inked_outline_follows_the_mask(sheets, name):
    sheet = sheets[name]
    dark = _luma(sheet.image) < INK_LUMA
    tolerance = 3.5  # px: wobble, line width and corners the smoothed line cuts
    for view in ("front", "side"):
        mask = sheet.masks[view]
        x0, y0, x1, y1 = sheet.views[view]
        ink = np.zeros_like(mask)
        ink[y0:y1, x0:x1] = dark[y0:y1, x0:x1]
        outside = cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, 5)
        assert (ink & ~mask).sum() > 0.2 * mask.any(axis=1).sum()  # lines reach past the mask
        assert outside[ink & ~mask].max() <= tolerance, (view, outside[ink & ~mask].max())
        # Every boundary pixel of the mask has ink next to it: the outline is closed.
        boundary = mask & ~cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(
            bool)
        to_ink = cv2.distanceTransform((~ink).astype(np.uint8), cv2.DIST_L2, 5)
        assert to_ink[boundary].max() <= tolerance, (view, to_ink[boundary].max())


def test_outline_within_three_pixels_at_full_size(renderer):
    sheet = generate_model_sheet(CharacterDesign.preset("heavy"), height_px=800,
                                 renderer=renderer)
    dark = _luma(sheet.image) < INK_LUMA
    for view in ("front", "side"):
        mask = sheet.masks[view]
        x0, y0, x1, y1 = sheet.views[view]
        ink = np.zeros_like(mask)
        ink[y0:y1, x0:x1] = dark[y0:y1, x0:x1]
        outside = cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, 5)[ink & ~mask]
        assert np.percentile(outside, 99) <= 3.0 and outside.max() <= 3.6


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_joints_lie_inside_their_view(sheets, name):
    sheet = sheets[name]
    for view in ("front", "side"):
        mask = sheet.masks[view]
        outside = cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, 5)
        positions = sheet.joints[view].positions
        assert positions.shape == (len(CANONICAL_JOINTS), 2) and np.all(np.isfinite(positions))
        for name_, (x, y) in zip(CANONICAL_JOINTS, positions, strict=True):
            d = outside[int(y), int(x)]
            limit = 0.02 * SMALL if name_ in END_JOINTS else 0.0
            assert d <= limit, (view, name_, d)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_boxes_separate_and_hold_their_figure(sheets, name):
    sheet = sheets[name]
    fx1, sx0 = sheet.views["front"][2], sheet.views["side"][0]
    assert fx1 <= sx0  # front on the left, no overlap
    w, h = sheet.size
    assert sheet.image.shape == (h, w, 3)
    for view in ("front", "side"):
        x0, y0, x1, y1 = sheet.views[view]
        mask = sheet.masks[view]
        assert mask.shape == (h, w) and mask.sum() > 1000
        assert mask[y0:y1, x0:x1].sum() == mask.sum()
        # Paper all around the figure inside its box.
        assert not mask[y0, x0:x1].any() and not mask[y1 - 1, x0:x1].any()
    front_h = _figure_height(sheet.masks["front"])
    assert abs(front_h - SMALL) <= 1


@pytest.mark.parametrize("name", ["hero", "lanky"])
def test_cameras_and_poses_reproduce_the_masks(sheets, name):
    sheet = sheets[name]
    for view in ("front", "side"):
        pose = sheet.poses[view]
        assert pose.camera is sheet.cameras[view]
        vertices = skin(sheet.mesh, pose.rotations, pose.root_position)
        px = sheet.cameras[view].project(vertices)
        outside = cv2.distanceTransform((~sheet.masks[view]).astype(np.uint8), cv2.DIST_L2, 5)
        inside = outside[np.clip(px[:, 1].astype(int), 0, sheet.size[1] - 1),
                         np.clip(px[:, 0].astype(int), 0, sheet.size[0] - 1)]
        assert inside.max() <= 1.5
        joints = sheet.cameras[view].project(pose.joint_positions)
        assert np.allclose(joints, sheet.joints[view].positions)
        assert vertices[:, 1].min() == pytest.approx(0.0, abs=1e-9)  # standing on the ground


def _bone_dy(sheet):
    """(J,) vertical pixel extent of every bone in each view (same scale, level cameras)."""
    parents = sheet.mesh.skeleton.parents[1:]
    return {v: np.diff(sheet.joints[v].positions[:, 1][np.stack([parents,
                                                                 np.arange(1, len(parents) + 1)])],
                       axis=0)[0] for v in ("front", "side")}


def test_side_view_in_another_pose_disagrees_in_2d(renderer):
    design = CharacterDesign.preset("hero")
    same = generate_model_sheet(design, height_px=SMALL, side_pose="front", renderer=renderer)
    stride = generate_model_sheet(design, height_px=SMALL, renderer=renderer)
    gesture = generate_model_sheet(design, height_px=SMALL, side_pose="gesture",
                                   renderer=renderer)
    dy = _bone_dy(same)
    assert np.abs(dy["front"] - dy["side"]).max() < 0.5  # one pose: equal vertical extents
    for sheet in (stride, gesture):
        dy = _bone_dy(sheet)
        assert np.abs(dy["front"] - dy["side"]).max() > 0.04 * SMALL
        assert np.array_equal(sheet.masks["front"], same.masks["front"])
    thigh = CANONICAL_JOINTS.index("left_knee") - 1
    assert abs(_bone_dy(stride)["side"][thigh]) < 0.95 * abs(_bone_dy(same)["side"][thigh])


def test_side_facing(renderer):
    design = CharacterDesign.preset("chibi")
    for facing, sign in (("left", -1), ("right", 1)):
        sheet = generate_model_sheet(design, height_px=200, side_facing=facing,
                                     renderer=renderer)
        toe, ankle = _joint(sheet, "side", "left_toe"), _joint(sheet, "side", "left_ankle")
        assert np.sign(toe[0] - ankle[0]) == sign
        assert sheet.side_facing == facing


def test_flat_colours_by_region(sheets):
    sheet = sheets["hero"]
    colours = sheet.design.colours
    checks = {"shirt": ("chest", "spine"), "trousers": ("left_hip", "left_knee"),
              "skin": ("left_elbow", "left_wrist")}
    for region, (a, b) in checks.items():
        x, y = (_joint(sheet, "front", a) + _joint(sheet, "front", b)) / 2
        patch = sheet.image[int(y) - 1:int(y) + 2, int(x) - 1:int(x) + 2].reshape(-1, 3)
        # Fill multiplied into off-white paper: a little darker than the flat colour.
        assert np.abs(patch.mean(axis=0) - np.array(colours[region]) * 0.96).max() < 14, region
    x0, y0, _x1, _y1 = sheet.views["front"]
    paper = sheet.image[y0 + 2, x0 + 2].astype(int)
    assert 225 < paper.min() and paper.max() < 255  # off-white paper


def test_bundled_example_matches_fresh_generation(renderer):
    sheet = bundled_example_sheet(renderer)
    committed = iio.imread(EXAMPLES / BUNDLED_EXAMPLE_FILES["sheet"])
    assert committed.shape == sheet.image.shape
    diff = np.abs(committed.astype(int) - sheet.image.astype(int))
    assert diff.mean() < 0.5 and (diff.max(axis=2) > 40).mean() < 0.002
    joints = json.loads((EXAMPLES / BUNDLED_EXAMPLE_FILES["joints"]).read_text())
    assert joints == sheet.joints_document
    read = read_joints_file(EXAMPLES / BUNDLED_EXAMPLE_FILES["joints"])  # what init reads
    for view in ("front", "side"):
        assert np.array_equal(read[view].positions, np.round(sheet.joints[view].positions, 3))
    assert set(joints) == {"front", "side"} and set(joints["front"]) == set(CANONICAL_JOINTS)
    for view in ("front", "side"):
        mask = iio.imread(EXAMPLES / BUNDLED_EXAMPLE_FILES[f"{view}_mask"]) > 127
        assert (mask != sheet.masks[view]).mean() < 0.001
    h, w = sheet.image.shape[:2]
    assert 900 <= h <= 1100 and 1400 <= w <= 1800
    total = sum((EXAMPLES / f).stat().st_size for f in BUNDLED_EXAMPLE_FILES.values())
    assert total < 700_000


def test_bad_input_is_named():
    with pytest.raises(InputError, match="preset"):
        CharacterDesign.preset("dragon")
    hero = CharacterDesign.preset("hero")
    with pytest.raises(InputError) as err:
        CharacterDesign("x", hero.shape, {"skin": (1, 2, 3)})
    assert err.value.argument == "colours"
    with pytest.raises(InputError):
        CharacterDesign("x", hero.shape, hero.colours, front_angles={"tail": (0, 0, 0)})
    with pytest.raises(InputError) as err:
        generate_model_sheet(hero, side_pose="cartwheel")
    assert err.value.argument == "side_pose"
    with pytest.raises(InputError):
        generate_model_sheet(hero, height_px=20)
    with pytest.raises(InputError):
        generate_model_sheet(hero, side_facing="up")
