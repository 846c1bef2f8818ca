"""Camera paths: parsing --camera, orbit and key timing, constant pixel scale, following."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.camera import view_direction
from sheetanim.errors import InputError
from sheetanim.motion._default_motions import default_motion
from sheetanim.render._camera_paths import (
    CameraKey,
    CameraPath,
    camera_for_frame,
    frame_cameras,
    parse_camera_spec,
)
from sheetanim.render._skinning import skin
from sheetanim.template import load_template


@pytest.fixture(scope="module")
def walk_vertices():
    mesh = load_template()
    walk = default_motion("walk", mesh.skeleton)
    return skin(mesh, walk.rotations[::4], walk.root_positions[::4])


def _azimuth(camera) -> float:
    back = camera.pose[:3, 2]  # camera +Z points from the scene toward the camera
    return float(np.degrees(np.arctan2(back[0], back[2])))


@pytest.mark.parametrize("text, kind, azimuth, elevation", [
    ("front", "fixed", 0.0, 0.0), ("side", "fixed", 90.0, 0.0), ("back", "fixed", 180.0, 0.0),
    ("45", "fixed", 45.0, 0.0), ("-30@12.5", "fixed", -30.0, 12.5), ("SIDE@20", "fixed", 90, 20),
    ("orbit", "orbit", 0.0, 0.0), ("orbit:90:-90@10", "orbit", 90.0, 10.0),
])
def test_parse_camera_spec(text, kind, azimuth, elevation):
    path = parse_camera_spec(text)
    assert path.kind == kind and path.azimuth_deg == azimuth and path.elevation_deg == elevation
    if text == "orbit":
        assert path.azimuth_end_deg == 360.0
    if text.startswith("orbit:"):
        assert path.azimuth_end_deg == -90.0


@pytest.mark.parametrize("text", ["", "top", "orbit:1", "orbit:a:b", "45@", "45@100", "nan",
                                  "front@x", "orbit:0:1:2"])
def test_bad_camera_spec_names_the_option(text):
    with pytest.raises(InputError) as err:
        parse_camera_spec(text)
    assert err.value.argument == "--camera"


def test_orbit_runs_from_start_to_end_at_constant_scale(walk_vertices):
    path = CameraPath.orbit(0, 360).fitted(walk_vertices[0], 256)
    total = len(walk_vertices)
    azimuths, heights = [], []
    for n, v in enumerate(walk_vertices):
        cam = camera_for_frame(path, n, total, v, 256, 256)
        azimuths.append(_azimuth(cam) % 360)
        # Pixel height of a 1 m vertical segment at the character: the same every frame.
        top = cam.project(np.array([v.mean(axis=0) + [0, 0.5, 0], v.mean(axis=0) - [0, 0.5, 0]]))
        heights.append(np.linalg.norm(top[0] - top[1]))
        px = cam.project(v)
        assert px.min() > -1 and px.max() < 257  # the character stays in the image
    assert azimuths[0] == pytest.approx(0.0, abs=1e-6)
    assert azimuths[-1] == pytest.approx(0.0, abs=1e-6) or azimuths[-1] == pytest.approx(360.0)
    assert azimuths[len(azimuths) // 2] == pytest.approx(360.0 * (total // 2) / (total - 1))
    np.testing.assert_allclose(heights, heights[0], rtol=1e-9)


def test_follow_keeps_the_walker_centred_and_fixed_does_not(walk_vertices):
    first, last = walk_vertices[0], walk_vertices[-1]
    assert np.linalg.norm(last.mean(0) - first.mean(0)) > 0.3  # the walk travels
    follow = CameraPath.fixed(90).fitted(first, 256)
    cam = camera_for_frame(follow, 5, 9, last, 256, 256)
    assert cam.project(last.mean(0)[None])[0][0] == pytest.approx(128.0, abs=1e-6)
    still = CameraPath.fixed(90, follow=False, centre=tuple(first.mean(0))).fitted(first, 256)
    cam = camera_for_frame(still, 5, 9, last, 256, 256)
    assert abs(cam.project(last.mean(0)[None])[0][0] - 128.0) > 20


def test_perspective_matches_the_orthographic_scale_at_the_centre(walk_vertices):
    v = walk_vertices[0]
    ortho = CameraPath.fixed(30, metres_per_pixel=0.01)
    persp = CameraPath.fixed(30, metres_per_pixel=0.01, projection="perspective", yfov_deg=20)
    c = v.mean(0)
    segment = np.array([c - [0, 0.25, 0], c + [0, 0.25, 0]])
    for path in (ortho, persp):
        cam = camera_for_frame(path, 0, 1, v, 320, 240)
        assert cam.is_orthographic == (path is ortho)
        px = cam.project(segment)
        assert np.linalg.norm(px[0] - px[1]) == pytest.approx(50.0, rel=1e-6)
        assert np.all(np.isfinite(cam.project(v))) and cam.view_depth(v).min() > cam.znear


def test_keyframed_path_hits_its_keys_smoothly_and_zooms(walk_vertices):
    keys = [CameraKey(0, 350), CameraKey(10, 10, 20, zoom=2.0), CameraKey(20, 90)]
    path = CameraPath.keyframed(keys, metres_per_pixel=0.01)
    az = [path.viewpoint(f, 21)[0] for f in range(21)]
    assert az[0] == pytest.approx(350.0) and az[10] % 360 == pytest.approx(10.0)
    assert az[20] % 360 == pytest.approx(90.0)
    assert np.all(np.diff(az) > 0) and max(np.diff(az[:11])) < 4  # 350 -> 10 turns 20 degrees
    assert path.viewpoint(10, 21)[1:] == pytest.approx((20.0, 2.0))
    cam = camera_for_frame(path, 10, 21, walk_vertices[0], 256, 256)
    np.testing.assert_allclose(cam.pose[:3, 2], view_direction(10, 20), atol=1e-9)
    assert cam.ymag == pytest.approx(0.01 * 128 / 2.0)


def test_frame_cameras_plugs_into_frame_geometry(walk_vertices):
    from sheetanim.render._frame_geometry import iter_frame_geometry

    mesh = load_template()
    walk = default_motion("walk", mesh.skeleton)
    frames = [3, 4, 5]
    first = skin(mesh, walk.rotations[3], walk.root_positions[3])
    camera = frame_cameras(CameraPath.orbit(0, 90), frames, 128, 128, first)
    seen = [_azimuth(g.camera) for g in iter_frame_geometry(mesh, walk, camera, frames=frames)]
    np.testing.assert_allclose(seen, [0.0, 45.0, 90.0], atol=1e-6)


def test_bad_paths_raise():
    with pytest.raises(InputError):
        CameraPath(kind="spiral")
    with pytest.raises(InputError):
        CameraPath.keyframed([])
    with pytest.raises(InputError):
        CameraPath.fixed(0, 95)
    with pytest.raises(InputError):
        camera_for_frame(CameraPath.fixed(), 0, 1, np.zeros((0, 3)), 64, 64)
