"""The binding check and rebinding after shape fitting (issue 18 items 1 and 2)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from sheetanim.registration._binding import check_binding, rebind
from sheetanim.registration._register import register_sheet
from sheetanim.registration._silhouette_matching import outer_outline
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import SheetView, ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS
from sheetanim.template import BodyShape, load_template

#: The humanoid 3D characters of the shared data (the robot is not a human build).
CHARACTERS = ("kaykit_knight", "kaykit_mage", "kaykit_barbarian")
#: AnimatedDrawings' humanoid front views.
DRAWINGS = ("char1", "char2", "char3", "char4")
# Where the canonical head joint sits between the neck and the head top (the face centre,
# as sheetanim.sheet places it).
_HEAD_ALONG = 0.45


def character_joints(record: dict, view: str) -> ViewJoints:
    """Canonical joints of one view of a ``views_joints.json`` (KayKit bone names), in the
    view's crop pixels: each canonical joint is a bone's head (hands and toes: a tail)."""
    bones = record["views"][view]["joints_px"]

    def head(name):
        return np.array(bones[name]["head_crop"], dtype=np.float64)

    def tail(name):
        return np.array(bones[name]["tail_crop"], dtype=np.float64)

    joints = {"pelvis": head("hips"), "spine": head("spine"), "chest": head("chest"),
              "neck": head("head"),
              "head": head("head") + _HEAD_ALONG * (tail("head") - head("head"))}
    for side, key in (("left", "l"), ("right", "r")):
        joints.update({f"{side}_shoulder": head(f"upperarm.{key}"),
                       f"{side}_elbow": head(f"lowerarm.{key}"),
                       f"{side}_wrist": head(f"wrist.{key}"), f"{side}_hand": tail(f"hand.{key}"),
                       f"{side}_hip": head(f"upperleg.{key}"),
                       f"{side}_knee": head(f"lowerleg.{key}"),
                       f"{side}_ankle": head(f"foot.{key}"), f"{side}_toe": tail(f"toes.{key}")})
    positions = np.array([joints.get(n, (np.nan, np.nan)) for n in CANONICAL_JOINTS])
    return ViewJoints(view, CANONICAL_JOINTS, positions)


def mask_view(name: str, mask: np.ndarray, source: str) -> SheetView:
    """A view whose silhouette is ``mask`` (its largest component), filling the image."""
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8))
    mask = labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    h, w = mask.shape
    return SheetView(name, (w, h), (0, 0, w, h), mask, outer_outline(mask), source=source)


def character_sheet(folder) -> tuple[dict[str, SheetView], dict[str, ViewJoints]]:
    """Front and side views of a rendered 3D character: the crops' alpha as silhouettes
    (the model's true outline) and its true joints."""
    stem = folder.name.split("_", 1)[1]
    record = json.loads((folder / "rendered" / "views_joints.json").read_text())
    views, joints = {}, {}
    for view in ("front", "side"):
        path = folder / "rendered" / f"{stem}_{view}_crop_rgba.png"
        rgba = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        views[view] = mask_view(view, rgba[..., 3] > 127, str(path))
        joints[view] = character_joints(record, view)
    return views, joints


def drawing_sheet(folder) -> tuple[dict[str, SheetView], dict[str, ViewJoints]]:
    """The front view of an AnimatedDrawings drawing: its mask and its char_cfg joints."""
    from sheetanim.io.joints_file import read_joints_file

    mask = cv2.imread(str(folder / "mask.png"), cv2.IMREAD_GRAYSCALE) > 127
    view = mask_view("front", mask, str(folder / "mask.png"))
    return {"front": view}, {"front": read_joints_file(folder / "char_cfg.yaml",
                                                        fix_swaps=True)["front"]}


def arm_into_torso(mesh: RiggedMesh, side: str = "right") -> RiggedMesh:
    """``mesh`` with the upper arm's and forearm's vertices folded into the chest."""
    sk = mesh.skeleton
    arm = np.isin(mesh.vertex_bones, [sk.index(f"{side}_shoulder"), sk.index(f"{side}_elbow")])
    chest = sk.rest_positions[sk.index("chest")]
    vertices = mesh.vertices.copy()
    # Shrunk towards the chest joint to a tenth of their spread: inside the torso.
    vertices[arm] = chest + 0.1 * (vertices[arm] - vertices[arm].mean(axis=0))
    return mesh.with_vertices(vertices)


def test_the_template_is_bound():
    check = check_binding(load_template(), BodyShape.default())
    assert check.passed, check.warnings
    assert check.outside.max() <= 0.05 and check.misbound.max() <= 0.05
    assert check.span.min() >= 0.8


def test_an_arm_moved_into_the_torso_fails_with_a_warning_naming_it():
    template = load_template()
    check = check_binding(arm_into_torso(template), BodyShape.default())
    assert not check.passed
    assert set(check.bad_bones) == {"right_shoulder", "right_elbow"}
    assert any("right upper arm (right_shoulder)" in w for w in check.warnings)
    assert all(len(w.splitlines()) == 1 for w in check.warnings)
    record = check.to_record()
    assert record["passed"] is False and record["parts"]["right_elbow"]["misbound"] > 0.9


def test_rebinding_gives_moved_vertices_to_the_bone_they_lie_on():
    template = load_template()
    moved = arm_into_torso(template)
    rebound = rebind(moved, BodyShape.default(), reference=template)
    sk = template.skeleton
    arm = np.isin(template.vertex_bones, [sk.index("right_shoulder"), sk.index("right_elbow")])
    trunk = [sk.index(n) for n in ("spine", "chest", "neck", "right_clavicle", "left_clavicle")]
    assert np.mean(np.isin(rebound.vertex_bones[arm], trunk)) >= 0.9
    # Vertices that stayed on their bones keep the template's weights.
    far = ~np.isin(template.vertex_bones, [sk.index(n) for n in (
        "right_clavicle", "right_shoulder", "right_elbow", "chest", "spine", "neck")])
    np.testing.assert_allclose(rebound.weights[far], template.weights[far], atol=1e-6)
    assert rebind(template, BodyShape.default(), reference=template) is template


def test_the_bundled_example_is_bound(example):
    project, _, _ = example
    record = project.registration["binding"]
    assert record["passed"], record["bad"]
    assert not [w for w in project.registration["warnings"] if w.startswith("binding")]


@pytest.mark.parametrize("name", CHARACTERS)
def test_rendered_3d_characters_are_bound(shared_data, renderer, name):
    views, joints = character_sheet(shared_data / "characters3d" / name)
    reg = register_sheet(views, joints, renderer=renderer)
    print(name, {k: round(v, 3) for k, v in reg.iou.items()}, f"{reg.seconds:.2f} s",
          reg.binding.bad_bones)
    assert reg.binding.passed, reg.binding.warnings


@pytest.mark.parametrize("name", DRAWINGS)
def test_amateur_drawings_are_bound(shared_data, renderer, name):
    views, joints = drawing_sheet(shared_data / "drawings" / "animateddrawings" / name)
    reg = register_sheet(views, joints, renderer=renderer)
    print(name, {k: round(v, 3) for k, v in reg.iou.items()}, f"{reg.seconds:.2f} s",
          reg.binding.bad_bones)
    assert reg.binding.passed, reg.binding.warnings
