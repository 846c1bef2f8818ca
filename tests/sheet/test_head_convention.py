"""The sheet's head joint (face centre) posed as the template's (skull's base)."""

from __future__ import annotations

import numpy as np

from sheetanim.sheet._head_convention import SKULL_BASE_ABOVE_NECK, template_head_joints
from sheetanim.sheet._views import ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS


def _joints(**given):
    positions = np.full((len(CANONICAL_JOINTS), 2), np.nan)
    for name, p in given.items():
        positions[CANONICAL_JOINTS.index(name)] = p
    return ViewJoints("front", CANONICAL_JOINTS, positions)


def test_the_skull_base_sits_just_above_the_drawn_neck():
    sheet = _joints(head_top=(100, 40), head=(100, 100), neck=(100, 150), chest=(100, 260),
                    pelvis=(100, 400))
    out = template_head_joints(sheet)
    head = out.get("head")
    np.testing.assert_allclose(head, (100, 150 - SKULL_BASE_ABOVE_NECK * 110))
    assert 100 < head[1] < 150  # below the face centre, above the drawn neck
    for name in ("head_top", "neck", "chest", "pelvis"):
        np.testing.assert_array_equal(out.get(name), sheet.get(name))
    # Without the joints the conversion needs, nothing moves.
    bare = _joints(head=(100, 100), pelvis=(100, 400))
    assert template_head_joints(bare) is bare


def test_the_registered_head_ends_at_the_drawn_neck(shared_data, renderer):
    """AnimatedDrawings char1: a big round head on a short neck. Posed on the face centre
    the template's head ended a tenth of the figure's height above the drawn neck."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.registration import blended_transforms, register_sheet
    from sheetanim.sheet import trace_views

    folder = shared_data / "drawings" / "animateddrawings" / "char1"
    image = read_sheet_image(folder / "texture.png")
    views = trace_views(image, views=("front",), source=str(folder / "texture.png"))
    reg = register_sheet(views, read_joints_file(folder / "char_cfg.yaml"), renderer=renderer)
    pose, mesh = reg.poses["front"], reg.mesh
    linear, translation = blended_transforms(mesh, pose)
    posed = np.einsum("vab,vb->va", linear, mesh.vertices) + translation
    ids = renderer.render(posed, mesh.faces, mesh.face_bones, pose.camera).bone_ids
    head_rows = np.flatnonzero((ids == mesh.skeleton.index("head")).any(axis=1))
    drawn_neck = reg.joints["front"].get("neck")[1]
    assert abs(head_rows.max() - drawn_neck) <= 0.04 * views["front"].height_px
    # The sheet keeps its own convention: its head joint is still the face centre.
    assert reg.joints["front"].get("head")[1] < pose.joint_pixels[mesh.skeleton.index("head")][1]
