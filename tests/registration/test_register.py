"""Registration end to end: generated sheets with ground truth, and real front-only drawings."""

import numpy as np
import pytest

from sheetanim.examples import generate_model_sheet
from sheetanim.examples.character_design import CharacterDesign
from sheetanim.io.joints_file import read_joints_file
from sheetanim.io.sheet_image import read_sheet_image
from sheetanim.registration._register import pose_from_record, register_sheet
from sheetanim.registration._shape_fitting import render_silhouette
from sheetanim.render._skinning import skin
from sheetanim.sheet._tracing import trace_views


def _generated(name, side_pose, renderer):
    sheet = generate_model_sheet(CharacterDesign.preset(name), height_px=500,
                                 side_pose=side_pose, renderer=renderer)
    return sheet, trace_views(sheet.image)


@pytest.mark.parametrize("name", ["chibi", "lanky", "heavy"])
def test_generated_sheets_register_with_high_iou(name, renderer):
    sheet, views = _generated(name, "front", renderer)
    reg = register_sheet(views, sheet.joints, renderer=renderer)
    assert not reg.separate_poses
    for view in ("front", "side"):
        assert reg.iou[view] >= 0.95, (view, reg.iou)
        assert reg.joint_error_px[view] < 0.01 * sheet.height_px
        # Against the generator's own silhouette (which the ink line surrounds) too.
        ours = render_silhouette(reg.mesh, reg.poses[view], renderer)
        truth = sheet.masks[view]
        assert (ours & truth).sum() / truth.sum() > 0.97  # the drawn body is covered


def test_side_view_in_another_pose_is_fitted_on_its_own(renderer):
    sheet, views = _generated("hero", "stride", renderer)
    reg = register_sheet(views, sheet.joints, renderer=renderer)
    assert reg.separate_poses
    assert min(reg.iou.values()) >= 0.9, reg.iou
    # Front and side poses really differ (the stride), but share one rest mesh.
    knee = reg.poses["front"].skeleton.index("right_knee")
    assert not np.allclose(reg.poses["front"].rotations[knee], reg.poses["side"].rotations[knee],
                           atol=1e-3)


def test_registered_mesh_stays_in_rest_pose_and_skins(renderer):
    sheet, views = _generated("chibi", "front", renderer)
    reg = register_sheet(views, sheet.joints, renderer=renderer)
    mesh = reg.mesh
    sk = mesh.skeleton
    # Rest pose: identity rotations reproduce the stored vertices; the T-pose arms lie along X.
    out = skin(mesh, sk.identity_rotations(), sk.rest_positions[0])
    np.testing.assert_allclose(out, mesh.vertices, atol=1e-9)
    arm = sk.rest_positions[sk.index("left_wrist")] - sk.rest_positions[sk.index("left_shoulder")]
    assert abs(arm[1]) < 0.05 * np.linalg.norm(arm)
    # The stored record rebuilds each view's pose exactly.
    record = reg.to_record()
    for view, pose in reg.poses.items():
        back = pose_from_record(view, record["poses"][view], mesh)
        np.testing.assert_allclose(back.joint_pixels, pose.joint_pixels, atol=1e-5)


@pytest.mark.parametrize("char", ["char1", "char2", "char3", "char4"])
def test_real_front_only_drawings_register(shared_data, char, renderer):
    folder = shared_data / "drawings" / "animateddrawings" / char
    image = read_sheet_image(folder / "texture.png")
    views = trace_views(image, views=("front",), source=str(folder / "texture.png"))
    reg = register_sheet(views, read_joints_file(folder / "char_cfg.yaml"), renderer=renderer)
    assert reg.iou["front"] >= 0.9, reg.iou
