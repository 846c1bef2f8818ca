"""Offscreen depth + bone-id rendering, checked against the camera's own projection."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import trimesh
from scipy import ndimage

from sheetanim.camera import Camera
from sheetanim.errors import InputError, SheetanimError
from sheetanim.render._renderer import FrameBuffers, FrameRenderer, RenderUnavailableError


@pytest.fixture(scope="module")
def sphere():
    s = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    bones = np.where(s.triangles_center[:, 0] > 0, 3, 1)
    return s.vertices, s.faces, bones


def test_sphere_mask_depth_and_ids(renderer, sphere):
    v, f, bones = sphere
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, 400, 400)
    buf = renderer.render(v, f, bones, cam)
    assert buf.depth.dtype == np.float32 and buf.bone_ids.dtype == np.int16
    assert buf.depth.shape == (400, 400)
    radius_px = 400 / 2.5
    assert abs(buf.mask.sum() / (np.pi * radius_px ** 2) - 1) < 0.01
    np.testing.assert_allclose(buf.depth[200, 200], 4.0, atol=1e-3)
    assert np.all(np.isinf(buf.depth[~buf.mask])) and np.all(buf.bone_ids[~buf.mask] == -1)
    assert np.all(np.isfinite(buf.depth[buf.mask]))
    # Ids are exactly the face bones (never blended), +X half on the image right.
    assert set(np.unique(buf.bone_ids)) == {-1, 1, 3}
    assert buf.bone_ids[200, 100] == 1 and buf.bone_ids[200, 300] == 3


@pytest.mark.parametrize("camera", [
    Camera.orthographic_view(np.zeros(3), 1.3, 30, 20, 320, 240),
    Camera.perspective_view(np.zeros(3), 4.0, -60, 35, 256, 300, yfov_deg=45),
])
def test_projection_agrees_with_buffers(renderer, sphere, camera):
    v, f, bones = sphere
    buf = renderer.render(v, f, bones, camera)
    px = camera.project(v)
    cols, rows = np.floor(px).astype(int).T
    inside = (cols >= 0) & (cols < camera.width) & (rows >= 0) & (rows < camera.height)
    assert inside.all()
    # Every vertex lies in (or on the 1-pixel rim of) the rendered mask.
    near_mask = ndimage.binary_dilation(buf.mask, iterations=1)
    assert near_mask[rows, cols].all()
    # Where a vertex faces the camera its pixel's depth is its own view depth.
    eye = camera.pose[:3, 3]
    to_eye = eye - v if camera.yfov is not None else camera.pose[:3, 2][None, :]
    to_eye = to_eye / np.linalg.norm(to_eye, axis=-1, keepdims=True)
    facing = np.einsum("ij,ij->i", v, np.broadcast_to(to_eye, v.shape)) > 0.7
    expected = camera.view_depth(v[facing])
    measured = buf.depth[rows[facing], cols[facing]]
    np.testing.assert_allclose(measured, expected, atol=0.01)


def test_nearest_surface_wins_and_sizes_switch(renderer):
    near = trimesh.creation.box(extents=(1.0, 1.0, 0.1))
    near.apply_translation((0.0, 0.0, 0.5))
    far = trimesh.creation.box(extents=(2.0, 2.0, 0.1))
    verts = np.vstack([far.vertices, near.vertices])
    faces = np.vstack([far.faces, near.faces + len(far.vertices)])
    bones = np.r_[np.zeros(len(far.faces), int), np.full(len(near.faces), 7)]
    for size in (64, 101, 64):  # odd width checks row packing; repeat reuses a framebuffer
        cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, size, size)
        buf = renderer.render(verts, faces, bones, cam)
        c = size // 2
        assert buf.bone_ids[c, c] == 7
        np.testing.assert_allclose(buf.depth[c, c], 5.0 - 0.55, atol=1e-5)
        corner = int(size * 0.15)
        assert buf.bone_ids[corner, corner] == 0
        np.testing.assert_allclose(buf.depth[corner, corner], 5.0 - 0.05, atol=1e-5)


def test_moving_vertices_between_frames(renderer, sphere):
    v, f, bones = sphere
    cam = Camera.orthographic_view(np.zeros(3), 2.0, 0, 0, 128, 128)
    a = renderer.render(v, f, bones, cam)
    b = renderer.render(v + [1.0, 0.0, 0.0], f, bones, cam)
    shift = ndimage.center_of_mass(b.mask)[1] - ndimage.center_of_mass(a.mask)[1]
    assert abs(shift - 32.0) < 0.5  # 1 m at 32 px per metre
    assert not np.shares_memory(a.depth, b.depth)


def test_empty_mesh_renders_background(renderer):
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 16, 16)
    buf = renderer.render(np.zeros((0, 3)), np.zeros((0, 3), int), np.zeros(0, int), cam)
    assert not buf.mask.any()


def test_bad_input_and_closed_renderer(sphere):
    v, f, bones = sphere
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 16, 16)
    try:
        r = FrameRenderer()
    except RenderUnavailableError as exc:
        pytest.skip(str(exc))
    with r:
        with pytest.raises(InputError, match="face_bones"):
            r.render(v, f, bones[:-1], cam)
        with pytest.raises(InputError, match="faces"):
            r.render(v, f + len(v), bones, cam)
        with pytest.raises(InputError, match="camera"):
            r.render(v, f, bones, None)
    with pytest.raises(SheetanimError, match="closed"):
        r.render(v, f, bones, cam)
    r.close()


def _run_python(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **env}, timeout=120)


def test_importing_does_not_load_gl():
    out = _run_python("import sys, sheetanim, sheetanim.render._renderer, "
                      "sheetanim.render._bone_curves\n"
                      "print(any(m.startswith(('OpenGL', 'pyrender')) for m in sys.modules))")
    assert out.stdout.strip() == "False", out.stderr


def test_no_egl_raises_a_helpful_error():
    # An EGL vendor list that names no driver leaves libglvnd with no EGL implementation.
    out = _run_python(
        "from sheetanim.render._renderer import FrameRenderer, RenderUnavailableError\n"
        "try:\n    FrameRenderer()\nexcept RenderUnavailableError as e:\n    print(e)\n",
        __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent/egl_vendor.json",
        PYOPENGL_PLATFORM="egl")
    assert "PYOPENGL_PLATFORM" in out.stdout and "libegl1" in out.stdout, out.stderr


def test_mesh_partly_outside_the_image(renderer, sphere):
    v, f, bones = sphere
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, 200, 100)  # 40 px per metre
    buf = renderer.render(v + [2.5, 0.0, 0.0], f, bones, cam)  # centre at the right edge
    assert abs(buf.mask.sum() / (0.5 * np.pi * 40 ** 2) - 1) < 0.03
    assert buf.mask[:, -1].sum() > 75 and not buf.mask[:, :150].any()


def test_perspective_camera_inside_a_box_sees_the_walls(renderer):
    room = trimesh.creation.box(extents=(4.0, 4.0, 4.0))  # camera inside: vertices behind it
    cam = Camera.perspective_view(np.zeros(3), 0.5, 0, 0, 64, 48, yfov_deg=60, znear=0.05)
    buf = renderer.render(room.vertices, room.faces, np.zeros(len(room.faces), int), cam)
    assert buf.mask.all()
    np.testing.assert_allclose(buf.depth[24, 32], 2.5, atol=1e-4)  # far wall at z = -2


# ----------------------------------------------------------------- colours and face ids


def test_vertex_colours_fill_exactly_the_mask_with_the_same_depth_test(renderer, sphere):
    v, f, bones = sphere
    colours = np.zeros((len(v), 4), np.float32)
    colours[:, 3] = 1.0
    colours[:, 0] = v[:, 0] > 0  # +X half red, the rest blue
    colours[:, 2] = v[:, 0] <= 0
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, 320, 240)
    rgba = renderer.render_colours(v, f, colours, cam)
    buf = renderer.render(v, f, bones, cam)
    assert rgba.dtype == np.uint8 and rgba.shape == (240, 320, 4)
    np.testing.assert_array_equal(rgba[..., 3] > 0, buf.mask)
    assert np.all(rgba[~buf.mask] == 0)
    assert tuple(rgba[120, 90]) == (0, 0, 255, 255) and tuple(rgba[120, 230]) == (255, 0, 0, 255)
    # Interpolated: a band of blended pixels only along x = 0.
    blended = (rgba[..., 0] > 10) & (rgba[..., 2] > 10)
    cols = np.flatnonzero(blended.any(axis=0))
    assert cols.size and abs(cols.mean() - 160) < 2 and np.ptp(cols) < 12
    # Nearest surface wins: the back half in another colour never shows from the front.
    back = colours.copy()
    back[v[:, 2] < -0.2] = (0, 1, 0, 1)
    assert renderer.render_colours(v, f, back, cam)[..., 1].max() < 10


def test_face_ids_name_the_face_under_each_pixel(renderer, sphere):
    v, f, bones = sphere
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 40, 15, 200, 200)
    ids = renderer.render_face_ids(v, f, cam)
    assert ids.dtype == np.int32
    np.testing.assert_array_equal(ids >= 0, renderer.render(v, f, bones, cam).mask)
    rows, cols = np.nonzero(ids >= 0)
    pick = np.linspace(0, len(rows) - 1, 200).astype(int)
    centres = np.column_stack([cols[pick] + 0.5, rows[pick] + 0.5])
    corners = cam.project(v[f[ids[rows[pick], cols[pick]]]].reshape(-1, 3)).reshape(-1, 3, 2)
    # The pixel centre lies in (or on the edge of) its face's projected triangle.
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]

    def cross(o, p, q):
        return (p[:, 0] - o[:, 0]) * (q[:, 1] - o[:, 1]) - (p[:, 1] - o[:, 1]) * (q[:, 0] - o[:, 0])

    s1, s2, s3 = cross(a, b, centres), cross(b, c, centres), cross(c, a, centres)
    inside = ((s1 >= -1e-3) & (s2 >= -1e-3) & (s3 >= -1e-3)) | (
        (s1 <= 1e-3) & (s2 <= 1e-3) & (s3 <= 1e-3))
    assert inside.all()
    # The face seen is the front one: its centre faces the camera.
    normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    seen = np.unique(ids[ids >= 0])
    assert np.all(normals[seen] @ cam.pose[:3, 2] > -1e-6)


def test_colour_pass_alternates_with_the_bone_pass(renderer, sphere):
    v, f, bones = sphere
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, 128, 128)
    first = renderer.render(v, f, bones, cam)
    colours = np.tile(np.float32([0.2, 0.4, 0.6, 1.0]), (len(v), 1))
    for _ in range(2):
        rgba = renderer.render_colours(v + [0.1, 0, 0], f, colours, cam)
        again = renderer.render(v, f, bones, cam)
        np.testing.assert_array_equal(again.depth, first.depth)
        np.testing.assert_array_equal(again.bone_ids, first.bone_ids)
    assert tuple(rgba[64, 70]) == (51, 102, 153, 255)


def test_colour_pass_bad_input(renderer, sphere):
    v, f, _ = sphere
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 0, 0, 64, 64)
    with pytest.raises(InputError):
        renderer.render_colours(v, f, np.ones((len(v), 3), np.float32), cam)
    with pytest.raises(InputError):
        renderer.render_colours(v, f, np.full((len(v), 4), np.nan, np.float32), cam)
    with pytest.raises(InputError):
        renderer.render_face_ids(v, f + len(v), cam)
    empty = renderer.render_face_ids(np.zeros((0, 3)), np.zeros((0, 3), int), cam)
    assert np.all(empty == -1)


def test_bone_pass_with_vertex_colours_equals_the_two_passes(renderer, sphere):
    v, f, bones = sphere
    rng = np.random.default_rng(1)
    colours = rng.random((len(v), 4)).astype(np.float32)
    colours[:, 3] = 1.0
    for cam in (Camera.orthographic_view(np.zeros(3), 1.25, 30, 10, 200, 150),
                Camera.orthographic_view(np.zeros(3), 0.8, -60, 0, 96, 96)):
        painted = renderer.render(v, f, bones, cam, vertex_colours=colours)
        plain = renderer.render(v, f, bones, cam)
        assert plain.colour is None and painted.colour.shape == (cam.height, cam.width, 4)
        np.testing.assert_array_equal(painted.depth, plain.depth)
        np.testing.assert_array_equal(painted.bone_ids, plain.bone_ids)
        np.testing.assert_array_equal(painted.colour,
                                      renderer.render_colours(v, f, colours, cam))
        assert not painted.colour.flags.writeable
    with pytest.raises(InputError, match="RGBA per vertex"):
        renderer.render(v, f, bones, cam, vertex_colours=colours[:, :3])
    with pytest.raises(InputError, match="colour"):
        FrameBuffers(plain.depth, plain.bone_ids, np.zeros((2, 2, 4), np.uint8))


def test_culling_faces_that_point_away_changes_nothing(renderer, sphere):
    from sheetanim.render._buffers import outward_winding

    v, f, bones = sphere
    cam = Camera.orthographic_view(np.zeros(3), 1.25, 30, 20, 160, 120)
    back = np.flatnonzero(v[f].mean(axis=1) @ cam.pose[:3, 2] < -0.9)[:1]
    open_faces = np.delete(f, back, axis=0)  # a hole at the back: drawn without culling
    assert outward_winding(open_faces, v) == 0
    both_sides = renderer.render(v, open_faces, np.delete(bones, back), cam)
    for faces in (f, f[:, ::-1]):  # outward and inward wound: either is culled correctly
        culled = renderer.render(v, faces, bones, cam)
        np.testing.assert_array_equal(culled.bone_ids, both_sides.bone_ids)
        np.testing.assert_allclose(culled.depth, both_sides.depth, atol=1e-5)


def test_a_renderer_starts_without_pyrender():
    # pyrender's package loads its viewer, pyglet and trimesh: seconds of every render's start.
    out = _run_python("import sys\nfrom sheetanim.render import FrameRenderer\n"
                      "FrameRenderer().close()\n"
                      "print(sorted({m.split('.')[0] for m in sys.modules} & "
                      "{'pyrender', 'pyglet', 'trimesh'}))", PYOPENGL_PLATFORM="egl")
    assert out.stdout.strip() == "[]", out.stderr
