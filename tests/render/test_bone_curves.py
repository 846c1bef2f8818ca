"""Per-bone silhouette and occluding-contour extraction from rendered buffers."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render._bone_curves import (
    OCCLUDING,
    SILHOUETTE,
    BoneCurve,
    FrameCurves,
    extract_bone_curves,
    occluded_edge_pixels,
    parts_apart,
)
from sheetanim.render._renderer import FrameBuffers
from sheetanim.render._skinning import skin
from tests.capsule_figure import arm_across_torso_pose, capsule_figure


def _boxes(front_bone: int, back_bone: int):
    """A 2 x 2 m slab at z = 0 and a 0.6 m cube centred on its right edge, 0.5 m nearer."""
    back = trimesh.creation.box(extents=(2.0, 2.0, 0.1))
    front = trimesh.creation.box(extents=(0.6, 0.6, 0.6))
    front.apply_translation((1.0, 0.0, 0.5))
    verts = np.vstack([back.vertices, front.vertices])
    faces = np.vstack([back.faces, front.faces + len(back.vertices)])
    bones = np.r_[np.full(len(back.faces), back_bone), np.full(len(front.faces), front_bone)]
    return verts, faces, bones


def _rect_distance(points, x0, y0, x1, y1):
    """Distance of points to the boundary of an axis-aligned rectangle."""
    x, y = points.T
    inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    to_edge = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y])
    dx = np.maximum.reduce([x0 - x, np.zeros_like(x), x - x1])
    dy = np.maximum.reduce([y0 - y, np.zeros_like(y), y - y1])
    return np.where(inside, to_edge, np.hypot(dx, dy))


def _bezier_samples(beziers, n=16):
    t = np.linspace(0.0, 1.0, n)[:, None]
    basis = np.hstack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t ** 2 * (1 - t), t ** 3])
    return np.einsum("sk,bkd->bsd", basis, beziers).reshape(-1, 2)


def test_sphere_silhouette_is_a_circle_of_known_radius(renderer):
    s = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, 512, 512)
    buf = renderer.render(s.vertices, s.faces, np.zeros(len(s.faces), int), cam)
    curves = extract_bone_curves(buf, spacing_px=2.0)
    assert len(curves) == 1
    (curve,) = curves
    assert curve.kind == SILHOUETTE and curve.closed and curve.bone == 0
    radius = np.linalg.norm(curve.points - 256.0, axis=1)
    np.testing.assert_allclose(radius, 512 / 2.5, atol=1.0)
    steps = np.linalg.norm(np.diff(np.vstack([curve.points, curve.points[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(steps, 2.0, rtol=0.05)
    # The Bezier fit stays within its tolerance (plus a little for sampling).
    fit = _bezier_samples(curve.beziers)
    assert curve.beziers.shape[1:] == (4, 2)
    assert np.abs(np.linalg.norm(fit - 256.0, axis=1) - 512 / 2.5).max() < 1.5


def test_parts_far_apart_in_the_skeleton_draw_their_line_however_close(renderer):
    """A tile 3 cm in front of the slab (under the 5 cm depth jump): only parts that never
    join along the surface (bones more than two steps apart) get an occluding contour."""
    verts, faces, bones = _boxes(front_bone=3, back_bone=0)
    verts = verts.copy()
    tile = slice(len(verts) // 2, None)  # the cube flattened to a 1 cm tile, front at 8 cm
    verts[tile, 2] = np.where(verts[tile, 2] > 0.5, 0.08, 0.07)
    cam = Camera.orthographic_view(np.zeros(3), 1.5, 0, 0, 300, 300)
    buffers = renderer.render(verts, faces, bones, cam)
    assert not extract_bone_curves(buffers).of_kind(OCCLUDING)
    chain = np.array([-1, 0, 1, 2])  # bone 3 three steps from bone 0: a forearm and the chest
    occluding = extract_bone_curves(buffers, parents=chain).of_kind(OCCLUDING)
    assert occluding and all(c.bone == 3 for c in occluding)
    assert abs(sum(c.length for c in occluding) - 120) < 10
    assert np.array_equal(parts_apart(chain)[3], [True, False, False, False])
    near = np.array([-1, 0, 0, 1])  # bone 3 a grandchild of bone 0: a seam, no line
    assert not extract_bone_curves(buffers, parents=near).of_kind(OCCLUDING)


def test_box_outline_has_known_corners(renderer):
    box = trimesh.creation.box(extents=(1.0, 0.6, 0.4))
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 400, 400)  # 200 px per metre
    buf = renderer.render(box.vertices, box.faces, np.full(len(box.faces), 4), cam)
    curves = extract_bone_curves(buf)
    assert [(c.bone, c.kind, c.closed) for c in curves] == [(4, SILHOUETTE, True)]
    pts = curves.curves[0].points
    assert _rect_distance(pts, 100, 140, 300, 260).max() < 1.0
    for corner in ([100, 140], [300, 140], [300, 260], [100, 260]):
        assert np.linalg.norm(pts - corner, axis=1).min() < 1.5


def test_front_shape_gets_an_occluding_contour_over_the_back_shape(renderer):
    verts, faces, bones = _boxes(front_bone=5, back_bone=2)
    cam = Camera.orthographic_view(np.zeros(3), 1.5, 0, 0, 300, 300)  # 100 px per metre
    curves = extract_bone_curves(renderer.render(verts, faces, bones, cam))
    occluding = curves.of_kind(OCCLUDING)
    assert occluding and all(c.bone == 5 for c in occluding)
    pts = np.concatenate([c.points for c in occluding])
    # Along the cube's outline (x 220..280, y 120..180), only where the slab lies behind.
    assert _rect_distance(pts, 220, 120, 280, 180).max() < 1.0
    assert pts[:, 0].max() < 251.5
    assert abs(sum(c.length for c in occluding) - 120) < 10
    # The slab's silhouette stops where the cube hides it.
    slab = np.concatenate([c.points for c in curves.curves if c.bone == 2])
    hidden = (slab[:, 0] > 221) & (np.abs(slab[:, 1] - 150) < 29)
    assert not hidden.any()
    assert {c.bone for c in curves.of_kind(SILHOUETTE)} == {2, 5}


def test_same_bone_fold_found_only_with_self_occlusion(renderer):
    verts, faces, bones = _boxes(front_bone=2, back_bone=2)
    cam = Camera.orthographic_view(np.zeros(3), 1.5, 0, 0, 300, 300)
    buf = renderer.render(verts, faces, bones, cam)
    folds = extract_bone_curves(buf).of_kind(OCCLUDING)
    assert folds and all(c.bone == 2 for c in folds)
    pts = np.concatenate([c.points for c in folds])
    assert _rect_distance(pts, 220, 120, 280, 180).max() < 1.5
    assert abs(sum(c.length for c in folds) - 120) < 12
    assert not extract_bone_curves(buf, self_occlusion=False).of_kind(OCCLUDING)
    back = occluded_edge_pixels(buf, 0.05)
    assert back.any() and not (back & ~buf.mask).any()


def test_continuous_seam_between_bones_is_not_drawn(renderer):
    s = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    bones = np.where(s.triangles_center[:, 0] > 0, 3, 1)
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, 256, 256)
    curves = extract_bone_curves(renderer.render(s.vertices, s.faces, bones, cam))
    assert sorted((c.bone, c.kind, c.closed) for c in curves) == [
        (1, SILHOUETTE, False), (3, SILHOUETTE, False)]
    # Each half-circle runs from the top of the disc to the bottom.
    for c in curves:
        assert abs(np.ptp(c.points[:, 1]) - 256 / 1.25) < 4


def test_huge_depth_jump_finds_no_occlusion(renderer):
    verts, faces, bones = _boxes(front_bone=5, back_bone=2)
    cam = Camera.orthographic_view(np.zeros(3), 1.5, 0, 0, 200, 200)
    curves = extract_bone_curves(renderer.render(verts, faces, bones, cam), depth_jump=5.0)
    assert curves.curves and not curves.of_kind(OCCLUDING)


# --------------------------------------------------------------------- a posed figure

def _template():
    from sheetanim.template import load_template

    return load_template()


@pytest.fixture(scope="module", params=["capsules", "template"])
def figure(request):
    return capsule_figure() if request.param == "capsules" else _template()


def _mask_boundary(mask):
    return mask & ~ndimage.binary_erosion(mask, border_value=0)


def _dense(curves):
    """Points every ~0.25 px along every polyline, with the bone of each."""
    out, bones = [], []
    for c in curves:
        p = np.vstack([c.points, c.points[:1]]) if c.closed else c.points
        t = np.linspace(0.0, 1.0, 9)[:-1, None, None]
        dense = (p[:-1][None] * (1 - t) + p[1:][None] * t).reshape(-1, 2)
        out.append(np.vstack([dense, p[-1:]]))
        bones.append(np.full(len(out[-1]), c.bone))
    return np.concatenate(out), np.concatenate(bones)


@pytest.mark.parametrize("view", [(0, 0), (35, 15), (90, 0), (200, -10)])
def test_figure_curves_cover_silhouette_and_stay_on_their_bones(renderer, figure, view):
    pose = arm_across_torso_pose(figure.skeleton)
    verts = skin(figure, pose, figure.skeleton.rest_positions[0])
    cam = Camera.framing(verts, view[0], view[1], 512, 512, margin=0.05)
    buf = renderer.render(verts, figure.faces, figure.face_bones, cam)
    curves = extract_bone_curves(buf)
    # At least 98% of the mask's boundary pixels lie within 1.5 px of a silhouette curve.
    rows, cols = np.nonzero(_mask_boundary(buf.mask))
    silhouette, _ = _dense(curves.of_kind(SILHOUETTE))
    dist, _ = cKDTree(silhouette).query(np.column_stack([cols + 0.5, rows + 0.5]))
    assert np.mean(dist <= 1.5) >= 0.98
    # Every curve point lies within 1.5 px of its own bone's region.
    for bone, group in curves.by_bone().items():
        outside = ndimage.distance_transform_edt(buf.bone_ids != bone)
        pts = np.concatenate([c.points for c in group])
        px = np.clip(np.floor(pts).astype(int), 0, [buf.width - 1, buf.height - 1])
        assert outside[px[:, 1], px[:, 0]].max() <= 1.5, figure.skeleton.names[bone]
    for curve in curves:
        assert np.all(np.isfinite(curve.beziers))


def test_arm_across_torso_gives_occluding_contours_over_the_chest(renderer, figure):
    sk = figure.skeleton
    pose = arm_across_torso_pose(sk)
    verts = skin(figure, pose, sk.rest_positions[0])
    cam = Camera.framing(verts, 0, 0, 512, 512, margin=0.05)
    buf = renderer.render(verts, figure.faces, figure.face_bones, cam)
    curves = extract_bone_curves(buf)
    arm = {sk.index(n) for n in ("left_shoulder", "left_elbow", "left_wrist")}
    occluding = [c for c in curves.of_kind(OCCLUDING) if c.bone in arm]
    assert sum(c.length for c in occluding) > 40
    # The forearm's occluding edge is drawn over the torso: just beyond it lies the chest.
    torso = np.isin(buf.bone_ids, [sk.index(n) for n in ("spine", "chest", "left_clavicle",
                                                       "right_clavicle", "neck")])
    forearm = [c for c in occluding if c.bone == sk.index("left_elbow")]
    assert forearm
    pts, _ = _dense(forearm)
    near_torso = ndimage.binary_dilation(torso, iterations=2)
    px = np.floor(pts).astype(int)
    assert np.mean(near_torso[px[:, 1], px[:, 0]]) > 0.8
    # In the rest pose (arms out) nothing of the arm lies over the torso.
    rest = skin(figure, sk.identity_rotations(), sk.rest_positions[0])
    rest_buf = renderer.render(rest, figure.faces, figure.face_bones,
                               Camera.framing(rest, 0, 0, 512, 512, margin=0.05))
    rest_curves = extract_bone_curves(rest_buf).of_kind(OCCLUDING)
    assert not [c for c in rest_curves if c.bone in arm]


# --------------------------------------------------------------------- data types

def test_frame_curves_helpers():
    a = BoneCurve(1, SILHOUETTE, np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), True)
    b = BoneCurve(2, OCCLUDING, np.array([[5.0, 5.0], [6.0, 5.0]]), False)
    c = BoneCurve(1, OCCLUDING, np.array([[3.0, 3.0], [4.0, 4.0]]), False)
    frame = FrameCurves((a, b, c), 10, 8)
    assert set(frame.by_bone()) == {1, 2} and frame.by_bone()[1] == (a, c)
    assert frame.all_points().shape == (7, 2)
    np.testing.assert_array_equal(frame.all_bones(), [1, 1, 1, 2, 2, 1, 1])
    assert frame.of_kind(OCCLUDING) == (b, c)
    assert a.length == pytest.approx(2 + np.sqrt(2))
    np.testing.assert_allclose(b.beziers[0, [0, 3]], b.points)


def test_empty_frame_has_no_curves():
    buf = FrameBuffers(np.full((20, 30), np.inf, np.float32), np.full((20, 30), -1, np.int16))
    curves = extract_bone_curves(buf)
    assert len(curves) == 0 and (curves.width, curves.height) == (30, 20)
    assert curves.all_points().shape == (0, 2)


def test_bad_arguments_raise_input_error():
    buf = FrameBuffers(np.ones((4, 4), np.float32), np.zeros((4, 4), np.int16))
    with pytest.raises(InputError, match="depth_jump"):
        extract_bone_curves(buf, depth_jump=0.0)
    with pytest.raises(InputError, match="buffers"):
        extract_bone_curves(np.zeros((4, 4)))
    with pytest.raises(InputError, match="kind"):
        BoneCurve(0, "crease", np.zeros((2, 2)), False)
    with pytest.raises(InputError, match="points"):
        BoneCurve(0, SILHOUETTE, np.zeros((1, 2)), False)
