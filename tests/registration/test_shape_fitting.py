"""Shape fitting: IoU of the registered mesh on synthetic sheets and real front-only drawings."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.registration._shape_fitting import (
    ShapeFit,
    fit_shape,
    render_silhouette,
    silhouette_iou,
)
from sheetanim.registration._silhouette_matching import outer_outline
from sheetanim.registration._view_pose import ViewPose
from sheetanim.render._skinning import skin
from sheetanim.sheet._views import SheetView
from sheetanim.template import BodyShape, load_template, reshape

A_POSE = {"left_shoulder": ("z", -55.0), "right_shoulder": ("z", 55.0),
          "left_hip": ("z", 6.0), "right_hip": ("z", -6.0)}


@pytest.fixture(scope="module")
def template():
    return load_template()


def posed_rotations(skeleton, spec) -> np.ndarray:
    rot = skeleton.identity_rotations()
    for name, (axes, deg) in spec.items():
        rot[skeleton.index(name)] = Rotation.from_euler(axes, deg, degrees=True).as_quat()
    return rot


def drawn_views(mesh, renderer, spec=A_POSE, size=500) -> dict:
    """Front and side 'drawings' of ``mesh``: its rendered silhouettes and true poses."""
    rot = posed_rotations(mesh.skeleton, spec)
    root = np.array([0.0, 0.95, 0.0])
    posed = skin(mesh, rot, root)
    lo, hi = posed.min(axis=0), posed.max(axis=0)
    views = {}
    for name, azimuth in (("front", 0.0), ("side", 90.0)):
        cam = Camera.orthographic_view((lo + hi) / 2, 0.55 * (hi[1] - lo[1]), azimuth,
                                       width=size, height=size)
        mask = renderer.render(posed, mesh.faces, mesh.face_bones, cam).mask
        sheet = SheetView(name, (size, size), (0, 0, size, size), mask, outer_outline(mask))
        views[name] = (sheet, ViewPose(name, mesh.skeleton, rot, root, cam))
    return views


def bumpy(mesh):
    """A belly bump and a wide jaw: off the parametric family, so refinement has work."""
    v = mesh.vertices.copy()
    r = np.linalg.norm(v - [0.0, 1.1, 0.12], axis=1)
    v[:, 2] += 0.05 * np.exp(-(r / 0.1) ** 2)
    r = np.linalg.norm(v - [0.0, 1.6, 0.0], axis=1)
    v[:, 0] *= 1 + 0.25 * np.exp(-(r / 0.1) ** 2)
    return mesh.with_vertices(v)


def test_fit_reaches_drawn_shape_off_the_parametric_family(template, renderer):
    base = BodyShape.default()
    truth = bumpy(reshape(template, base, base.scaled("left_shoulder", front=1.6, side=1.6)))
    views = drawn_views(truth, renderer)
    start = fit_shape(template, views, renderer=renderer, iterations=0)
    fit = fit_shape(template, views, renderer=renderer, iterations=3)
    print("synthetic bump:", start.iou, "->", fit.iou, f"{fit.seconds:.2f} s")
    assert isinstance(fit, ShapeFit)
    assert min(fit.iou.values()) >= 0.97
    assert fit.iou["side"] > start.iou["side"]
    assert fit.flipped_faces == 0
    # Rest pose kept: the drawing's skeleton in its T-pose, joints where reshape put them.
    np.testing.assert_allclose(fit.mesh.skeleton.bone_lengths, truth.skeleton.bone_lengths,
                               atol=1e-6)
    np.testing.assert_array_equal(fit.mesh.faces, template.faces)
    # The fitted front girth of the thick upper arm is about the drawn 1.6 times.
    j = template.skeleton.index("left_shoulder")
    ratio = fit.body_shape.front_radii[j] / base.front_radii[j]
    assert np.all(np.abs(ratio - 1.6) < 0.25)


def test_iou_and_silhouette_agree(template, renderer):
    views = drawn_views(template, renderer)
    sheet, pose = views["front"]
    assert silhouette_iou(template, sheet, pose, renderer) == pytest.approx(1.0)
    mask = render_silhouette(template, pose, renderer)
    assert mask.shape == (500, 500)
    np.testing.assert_array_equal(mask, sheet.full_mask)


def test_bad_views_are_refused(template, renderer):
    views = drawn_views(template, renderer)
    with pytest.raises(InputError, match="views"):
        fit_shape(template, {"back": views["front"]}, renderer=renderer)
    with pytest.raises(InputError, match="holds the"):
        fit_shape(template, {"side": views["front"]}, renderer=renderer)
    with pytest.raises(InputError, match="iterations"):
        fit_shape(template, views, renderer=renderer, iterations=-1)
    sheet, pose = views["front"]
    small = ViewPose("front", pose.skeleton, pose.rotations, pose.root_position,
                     pose.camera.with_size(100, 100))
    with pytest.raises(InputError, match="source image"):
        fit_shape(template, {"front": (sheet, small)}, renderer=renderer)


def _generated_views(preset: str, side_pose: str, renderer):
    generator = pytest.importorskip("sheetanim.examples.sheet_generator")
    from sheetanim.examples.character_design import CharacterDesign

    sheet = generator.generate_model_sheet(CharacterDesign.preset(preset), height_px=500,
                                           side_pose=side_pose, renderer=renderer)
    return {name: (view, sheet.poses[name]) for name, view in sheet.true_views.items()}


@pytest.mark.parametrize("preset", ["hero", "chibi", "heavy"])
def test_generated_sheets_register(template, renderer, preset):
    fit = fit_shape(template, _generated_views(preset, "front", renderer), renderer=renderer)
    print(preset, fit.iou, fit.flipped_faces, f"{fit.seconds:.2f} s")
    assert min(fit.iou.values()) >= 0.95
    assert fit.flipped_faces <= 5


def test_side_view_in_another_pose(template, renderer):
    fit = fit_shape(template, _generated_views("lanky", "stride", renderer), renderer=renderer)
    print("lanky stride", fit.iou, fit.flipped_faces, f"{fit.seconds:.2f} s")
    assert fit.iou["side"] >= 0.9 and fit.iou["front"] >= 0.95


@pytest.mark.parametrize("name", ["char1", "char2", "char3", "char4"])
def test_front_only_drawings(template, renderer, shared_data, name):
    """AnimatedDrawings' masks with their joints, posed by pose matching (its refinement puts
    the hips and clavicles on the drawing) and shaped; the mesh lands on the pose's skeleton."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.registration._pose_matching import match_pose
    from sheetanim.sheet._joint_placement import place_joints

    folder = shared_data / "drawings" / "animateddrawings" / name
    mask = cv2.imread(str(folder / "mask.png"), cv2.IMREAD_GRAYSCALE) > 127
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8))
    mask = labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    h, w = mask.shape
    sheet = SheetView("front", (w, h), (0, 0, w, h), mask, outer_outline(mask))
    known = read_joints_file(folder / "char_cfg.yaml", fix_swaps=True)["front"]
    pose = match_pose(place_joints(sheet, known=known), None,
                      image_sizes={"front": (w, h)}).views["front"]
    start = fit_shape(template, {"front": (sheet, pose)}, renderer=renderer, iterations=0)
    fit = fit_shape(template, {"front": (sheet, pose)}, renderer=renderer)
    print(name, f"parametric {start.iou['front']:.3f} fitted {fit.iou['front']:.3f}",
          f"flipped {fit.flipped_faces}", f"{fit.seconds:.2f} s")
    np.testing.assert_allclose(fit.mesh.skeleton.rest_positions, pose.skeleton.rest_positions,
                               atol=1e-12)
    # The parametric start already stands on the drawing: arms on the drawn arms.
    assert start.iou["front"] >= 0.7
    assert fit.iou["front"] >= 0.92
    assert fit.flipped_faces <= 10
