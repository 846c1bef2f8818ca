"""Colour from the example sheet onto the registered mesh and into frames (SheetAnim 5.3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sheetanim.appearance._colour import (
    VertexColours,
    colour_from_sheet,
    line_mask,
    line_width_px,
    project_vertex_colours,
    render_colour_layer,
    smooth_vertex_colours,
)
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.examples.character_design import CharacterDesign
from sheetanim.io.joints_file import read_joints_file
from sheetanim.io.sheet_image import read_sheet_image
from sheetanim.motion._default_motions import default_motion
from sheetanim.motion._motion import Motion
from sheetanim.registration._register import register_sheet
from sheetanim.render._frame_geometry import iter_frame_geometry
from sheetanim.render._skinning import skin
from sheetanim.sheet._tracing import trace_views

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PALETTE = dict(CharacterDesign.preset("hero").colours)


@pytest.fixture(scope="module")
def hero(renderer):
    image = read_sheet_image(EXAMPLES / "hero_sheet.png")
    views = trace_views(image)
    reg = register_sheet(views, read_joints_file(EXAMPLES / "hero_joints.json"),
                         renderer=renderer)
    layers = colour_from_sheet(image, views)
    return image, views, reg, layers


@pytest.fixture(scope="module")
def both(hero, renderer):
    _, _, reg, layers = hero
    return project_vertex_colours(reg.mesh, reg.poses, layers, renderer)


@pytest.fixture(scope="module")
def front_only(hero, renderer):
    _, _, reg, layers = hero
    return project_vertex_colours(reg.mesh, reg.poses, {"front": layers["front"]}, renderer)


def _region(rgb: np.ndarray) -> np.ndarray:
    """Index into PALETTE's regions of the nearest design colour."""
    names = list(PALETTE)
    table = np.array([PALETTE[n] for n in names], np.float64)
    d = np.linalg.norm(np.asarray(rgb, np.float64)[..., None, :] - table, axis=-1)
    return np.array(names)[np.argmin(d, axis=-1)]


def _rest(mesh) -> Motion:
    sk = mesh.skeleton
    return Motion(sk, sk.identity_rotations(1), sk.rest_positions[None, 0], 30.0)


def test_sheet_fills_have_no_ink_lines(hero):
    image, views, _, layers = hero
    for name, view in views.items():
        layer = layers[name]
        assert layer.shape == image.shape[:2] + (4,) and layer.dtype == np.uint8
        np.testing.assert_array_equal(layer[..., 3] > 0, view.full_mask)
        inside = layer[view.full_mask][:, :3]
        # The outline is ~(46, 40, 50); the darkest fill (hair) is (74, 48, 32).
        assert np.mean(inside.max(axis=1) < 62) < 0.002
        drawn_dark = np.mean(image[view.full_mask][:, :3].max(axis=1) < 62)
        assert drawn_dark > 0.05  # the sheet itself has plenty of line inside the mask
        d = np.linalg.norm(inside[:, None, :].astype(float)
                           - np.array(list(PALETTE.values()), float), axis=2).min(axis=1)
        assert np.mean(d < 40) > 0.99


def test_line_mask_keeps_dark_fills(hero):
    image, views, _, _ = hero
    view = views["front"]
    x0, y0, x1, y1 = view.box
    lines = line_mask(image[y0:y1, x0:x1, :3], view.height_px)
    crop = image[y0:y1, x0:x1, :3].astype(int)
    hair = (np.abs(crop - PALETTE["hair"]).max(axis=2) < 12) & view.mask
    assert hair.sum() > 500 and np.mean(lines[hair]) < 0.1


def _ringed_figure(line_px: int) -> tuple[np.ndarray, np.ndarray]:
    """A 400 px tall paper figure outlined in blue felt pen ``line_px`` wide on grey paper,
    with a green patch painted inside; (image (H, W, 3) uint8, figure mask (H, W) bool)."""
    import cv2

    image = np.full((440, 300, 3), (150, 146, 140), np.uint8)
    mask = np.zeros((440, 300), np.uint8)
    cv2.ellipse(mask, (150, 220), (110, 200), 0, 0, 360, 1, -1)
    cv2.ellipse(image, (150, 220), (110 - line_px // 2, 200 - line_px // 2), 0, 0, 360,
                (55, 43, 107), line_px)
    image[200:260, 120:180] = (60, 170, 70)
    return image, mask > 0


def test_felt_pen_outlines_wider_than_the_default_are_found_as_lines():
    for line_px, narrowest, widest in ((3, 5, 7), (12, 13, 19)):
        image, inside = _ringed_figure(line_px)
        width = line_width_px(image, 400, inside)
        assert width % 2 == 1 and narrowest <= width <= widest, (line_px, width)
    image, inside = _ringed_figure(12)
    with pytest.raises(InputError, match="mask"):
        line_width_px(image, 400, inside[:10])


def test_a_felt_pen_outline_does_not_colour_the_fill():
    for line_px in (3, 12):
        image, _ = _ringed_figure(line_px)
        views = trace_views(image)
        layer = colour_from_sheet(image, views)["front"]
        fill = layer[layer[..., 3] > 0][:, :3].astype(int)
        blue = fill[:, 2] - fill[:, 0] > 25
        green = fill[:, 1] - fill[:, 0] > 60
        assert blue.mean() < 0.01, (line_px, blue.mean())
        assert 0.03 < green.mean() < 0.06  # the painted patch stays (3600 px of ~69000)


def test_an_amateur_felt_pen_drawing_keeps_its_outline_out_of_the_fill(shared_data):
    """AnimatedDrawings char1: blue felt-pen outlines ~16 px wide on a 594 px figure (the
    default closing is 7 px); only the scribbled crown is blue paint."""
    folder = shared_data / "drawings" / "animateddrawings" / "char1"
    image = read_sheet_image(folder / "texture.png")
    views = trace_views(image)
    view = views["front"]
    x0, y0, x1, y1 = view.box
    assert line_width_px(image[y0:y1, x0:x1], view.height_px, view.mask) >= 21
    layer = colour_from_sheet(image, views)["front"]
    fill = layer[layer[..., 3] > 0][:, :3].astype(int)
    assert np.mean(fill[:, 2] - fill[:, 0] > 25) < 0.15  # 0.09; 0.42 with the default closing


@pytest.mark.parametrize("bone, region", [
    ("chest", "shirt"), ("spine", "shirt"), ("left_hip", "trousers"), ("right_knee", "trousers"),
    ("left_elbow", "skin"), ("right_wrist", "skin"), ("neck", "skin"), ("left_ankle", "shoes"),
])
def test_vertex_colours_stay_on_their_parts(hero, both, front_only, bone, region):
    mesh = hero[2].mesh
    vertices = mesh.vertex_bones == mesh.skeleton.index(bone)
    for colours in (both, front_only):
        regions = _region(colours.colours[vertices, :3] * 255)
        assert np.mean(regions == region) > 0.9, (bone, np.unique(regions, return_counts=True))


def test_head_has_hair_on_top_and_behind_and_skin_in_front(hero, both):
    mesh = hero[2].mesh
    sk = mesh.skeleton
    head = mesh.vertex_bones == sk.index("head")
    v = mesh.vertices
    regions = _region(both.colours[:, :3] * 255)
    top = head & (v[:, 1] > np.percentile(v[head, 1], 85))
    face = head & (v[:, 2] > np.percentile(v[head, 2], 90)) & (v[:, 1] < np.median(v[head, 1]))
    assert np.mean(regions[top] == "hair") > 0.9
    assert np.mean(regions[face] == "skin") > 0.9


def test_front_paint_shows_on_the_side_and_back_in_a_turn(hero, front_only, renderer):
    mesh = hero[2].mesh
    sk = mesh.skeleton
    assert not front_only.seen.all()
    rest = _rest(mesh)
    posed = skin(mesh, rest.rotations[0], rest.root_positions[0])
    expected = {"chest": "shirt", "left_hip": "trousers", "left_knee": "trousers"}
    for azimuth in (90, 180, 225):
        cam = Camera.framing(posed, azimuth, 0, 320, 320)
        geometry = next(iter_frame_geometry(mesh, rest, cam, renderer=renderer))
        layer = render_colour_layer(geometry, mesh, front_only, renderer)
        np.testing.assert_array_equal(layer[..., 3] > 0, geometry.buffers.mask)
        for bone, region in expected.items():
            pixels = geometry.buffers.bone_ids == sk.index(bone)
            assert pixels.sum() > 50
            share = np.mean(_region(layer[pixels][:, :3]) == region)
            assert share > 0.9, (azimuth, bone, share)


def test_back_vertices_are_unseen_from_the_front_and_filled(hero, both, front_only):
    mesh = hero[2].mesh
    normals_back = mesh.vertices[:, 2] < np.percentile(mesh.vertices[:, 2], 10)
    assert np.mean(front_only.seen[normals_back]) < 0.2
    assert both.seen.mean() > front_only.seen.mean()
    assert np.all(front_only.colours[:, 3] == 1.0)


def test_unpainted_layers_leave_the_mesh_uncoloured(hero, renderer):
    _, _, reg, layers = hero
    blank = np.zeros_like(layers["front"])
    colours = project_vertex_colours(reg.mesh, reg.poses, {"front": blank}, renderer)
    assert not colours.seen.any() and np.all(colours.colours == 0)
    # Painting only the shirt: every vertex still gets a painted colour (nearest part).
    shirt = layers["front"].copy()
    red = np.abs(shirt[..., :3].astype(int) - PALETTE["shirt"]).max(axis=2) < 30
    shirt[~red, 3] = 0
    painted = project_vertex_colours(reg.mesh, reg.poses, {"front": shirt}, renderer)
    assert 0 < painted.seen.mean() < 0.5
    assert np.mean(_region(painted.colours[:, :3] * 255) == "shirt") > 0.99


def test_walk_frame_colour_layer(hero, both, renderer):
    mesh = hero[2].mesh
    walk = default_motion("walk", mesh.skeleton)
    posed = skin(mesh, walk.rotations[8], walk.root_positions[8])
    cam = Camera.framing(posed, 30, 5, 256, 256)
    geometry = next(iter_frame_geometry(mesh, walk, cam, frames=[8], renderer=renderer))
    layer = render_colour_layer(geometry, mesh, both, renderer)
    mask = geometry.buffers.mask
    np.testing.assert_array_equal(layer[..., 3] > 0, mask)
    assert not layer[~mask].any()
    sk = mesh.skeleton
    for bone, region in (("chest", "shirt"), ("right_hip", "trousers")):
        pixels = geometry.buffers.bone_ids == sk.index(bone)
        assert np.mean(_region(layer[pixels][:, :3]) == region) > 0.9
    # The fill rendered in the geometry pass itself gives the same layer.
    painted = next(iter_frame_geometry(mesh, walk, cam, frames=[8], renderer=renderer,
                                       vertex_colours=both.colours.astype(np.float32)))
    np.testing.assert_array_equal(painted.buffers.colour, layer)


def test_smoothing_pass_removes_vertex_noise_and_keeps_part_borders(hero, both):
    mesh = hero[2].mesh
    noisy = both.colours.copy()
    noisy[:, :3] += np.random.default_rng(3).normal(0.0, 6.0 / 255, (len(noisy), 3))
    noisy = VertexColours(np.clip(noisy, 0, 1), both.seen)
    smooth = smooth_vertex_colours(noisy, mesh)
    regions = _region(both.colours[:, :3] * 255)
    for name in ("shirt", "trousers", "skin"):
        part = regions == name
        before = np.std(noisy.colours[part, :3] - both.colours[part, :3])
        after = np.std(smooth.colours[part, :3] - both.colours[part, :3])
        assert after < before / 2, (name, before, after)
    # Borders stay: vertices keep their part (a plain average would blur shirt into skin).
    assert np.mean(_region(smooth.colours[:, :3] * 255) == regions) > 0.99
    np.testing.assert_array_equal(smooth.colours[:, 3], both.colours[:, 3])
    np.testing.assert_array_equal(smooth.seen, both.seen)
    assert smooth_vertex_colours(noisy, mesh, iterations=0) is noisy
    with pytest.raises(InputError, match="iterations"):
        smooth_vertex_colours(noisy, mesh, iterations=-1)
    with pytest.raises(InputError, match="sigma"):
        smooth_vertex_colours(noisy, mesh, colour_sigma=0.0)
    with pytest.raises(InputError, match="vertices"):
        smooth_vertex_colours(VertexColours(noisy.colours[:10], noisy.seen[:10]), mesh)


def test_bad_input(hero, both, renderer):
    image, views, reg, layers = hero
    with pytest.raises(InputError):
        colour_from_sheet(image[:100], views)
    with pytest.raises(InputError):
        colour_from_sheet(image.astype(np.float32), views)
    with pytest.raises(InputError):
        project_vertex_colours(reg.mesh, reg.poses, {"front": layers["front"][:10]}, renderer)
    with pytest.raises(InputError):
        project_vertex_colours(reg.mesh, {"front": reg.poses["front"]}, layers, renderer)
    with pytest.raises(InputError):
        VertexColours(np.full((3, 4), 2.0), np.ones(3, bool))


@pytest.mark.parametrize("bone", ["left_elbow", "right_elbow", "left_wrist", "right_wrist"])
def test_forearms_take_no_paint_from_the_parts_they_cross(hero, both, bone):
    """In the side view the arm lies over the trousers; its border band must not sample them."""
    mesh = hero[2].mesh
    vertices = mesh.vertex_bones == mesh.skeleton.index(bone)
    regions = _region(both.colours[vertices, :3] * 255)
    assert np.mean(regions == "skin") > 0.99, np.unique(regions, return_counts=True)
