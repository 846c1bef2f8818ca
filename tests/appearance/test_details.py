"""Details drawn on the example sheet: they move with the surface and hide when occluded."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.appearance._details import (
    FramePose,
    bind_details,
    place_details,
    unproject,
)
from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.io.joints_file import read_joints_file
from sheetanim.io.sheet_image import read_sheet_image
from sheetanim.motion._default_motions import default_motion
from sheetanim.motion._motion import Motion
from sheetanim.registration._register import register_sheet
from sheetanim.render._frame_geometry import iter_frame_geometry
from sheetanim.render._skinning import skin
from sheetanim.sheet._tracing import trace_views
from sheetanim.strokes._stroke import Stroke

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def reg(renderer):
    image = read_sheet_image(EXAMPLES / "hero_sheet.png")
    return register_sheet(trace_views(image), read_joints_file(EXAMPLES / "hero_joints.json"),
                          renderer=renderer)


def _glasses(pose) -> Stroke:
    """A zig-zag across the eyes of the front view: between the head joint and the crown."""
    sk_names = pose.skeleton.names
    head = pose.joint_pixels[sk_names.index("head")]
    top = pose.joint_pixels[sk_names.index("head_top")]
    y = head[1] + 0.42 * (top[1] - head[1])
    half = 0.18 * (head[1] - top[1])
    xs = np.linspace(head[0] - half, head[0] + half, 5)
    ys = y + np.array([0.0, -3.0, 0.0, -3.0, 0.0])
    return Stroke.from_points(np.column_stack([xs, ys]), width=3.0, colour=(0.1, 0.1, 0.5, 1.0))


@pytest.fixture(scope="module")
def bound(reg, renderer):
    pose = reg.poses["front"]
    return bind_details([_glasses(pose)], "front", pose, reg.mesh, renderer)


def _rest(mesh, rotations=None) -> Motion:
    sk = mesh.skeleton
    rot = sk.identity_rotations() if rotations is None else rotations
    return Motion(sk, rot[None], sk.rest_positions[None, 0], 30.0)


def _head_camera(mesh, motion, azimuth, size=256):
    posed = skin(mesh, motion.rotations[0], motion.root_positions[0])
    head = posed[mesh.vertex_bones == mesh.skeleton.index("head")]
    return Camera.framing(head, azimuth, 0, size, size, margin=0.5)


def _visible_samples(bound, mesh, motion, camera, renderer, frame=0):
    geometry = next(iter_frame_geometry(mesh, motion, camera, frames=[frame],
                                        renderer=renderer))
    strokes = place_details(bound, geometry, mesh)
    return strokes, sum(len(s.points) for s in strokes), geometry


def test_binding_samples_the_strokes_on_the_face(reg, bound):
    glasses = _glasses(reg.poses["front"])
    assert len(bound) >= glasses.length  # one sample per pixel or closer
    assert np.abs(bound.offsets).max() < 0.005  # drawn on the figure: on the surface
    head_faces = reg.mesh.face_bones[bound.faces] == reg.mesh.skeleton.index("head")
    assert head_faces.all()
    np.testing.assert_allclose(bound.barycentric.sum(axis=1), 1.0)


def test_detail_on_the_face_hides_when_the_head_turns_away(reg, bound, renderer):
    mesh = reg.mesh
    rest = _rest(mesh)
    counts = {}
    for azimuth in (0, 40, 150, 180, 220):
        _, counts[azimuth], _ = _visible_samples(bound, mesh, rest,
                                                  _head_camera(mesh, rest, azimuth), renderer)
    assert counts[0] > 0.95 * len(bound) and counts[40] > 0.6 * len(bound)
    assert counts[150] == counts[180] == counts[220] == 0


def test_detail_follows_the_face_in_a_walk_frame(reg, bound, renderer):
    mesh = reg.mesh
    walk = default_motion("walk", mesh.skeleton)
    posed = skin(mesh, walk.rotations[12], walk.root_positions[12])
    cam = Camera.framing(posed, 20, 0, 384, 384)
    geometry = next(iter_frame_geometry(mesh, walk, cam, frames=[12], renderer=renderer))
    strokes = place_details(bound, geometry, mesh)
    points = np.concatenate([s.points for s in strokes])
    assert len(points) > 0.9 * len(bound)
    head = geometry.buffers.bone_ids == mesh.skeleton.index("head")
    cols, rows = np.floor(points).astype(int).T
    assert np.mean(head[rows, cols]) > 0.95
    # The eyes' height on the head: about 42% of the way from the head joint to the crown.
    joints = walk.positions[12]
    head_px, top_px = cam.project(joints[[mesh.skeleton.index(n) for n in ("head", "head_top")]])
    along = (points[:, 1].mean() - head_px[1]) / (top_px[1] - head_px[1])
    assert 0.3 < along < 0.55
    # The width scales with the frame's pixels per metre.
    ratio = (cam.height / (2 * cam.ymag)) / bound.pixels_per_metre
    assert strokes[0].width == pytest.approx(3.0 * ratio)


def _arm_across_the_face(mesh, eye_height):
    """Right upper arm forward, forearm across the face at eye height, in front of it."""
    sk = mesh.skeleton
    rot = sk.identity_rotations()
    names = ("right_shoulder", "right_elbow", "right_wrist")
    s, e, w = (sk.rest_positions[sk.index(n)] for n in names)
    # Upper arm steeply up and a little forward; the forearm then rises across the face
    # while moving forward, so it passes a few centimetres in front of the eyes.
    up = np.array([0.05, eye_height - 0.02 - s[1], 0.12])
    elbow_at = s + up / np.linalg.norm(up) * np.linalg.norm(e - s)
    wrist_dir = np.array([1.0, 0.12, 0.5])
    upper, _ = Rotation.align_vectors([elbow_at - s], [e - s])
    fore, _ = Rotation.align_vectors([wrist_dir], [upper.apply(w - e)])
    rot[sk.index("right_shoulder")] = upper.as_quat()
    rot[sk.index("right_elbow")] = (upper.inv() * fore * upper).as_quat()
    return rot


def test_detail_hides_behind_an_arm_passing_in_front(reg, bound, renderer):
    mesh = reg.mesh
    anchors = np.einsum("nk,nka->na", bound.barycentric,
                        mesh.vertices[mesh.faces[bound.faces]])
    eye_height = float(anchors[:, 1].mean())
    arm = _rest(mesh, _arm_across_the_face(mesh, eye_height))
    cam = _head_camera(mesh, arm, 0)
    strokes, count, geometry = _visible_samples(bound, mesh, arm, cam, renderer)
    bones = geometry.buffers.bone_ids
    sk = mesh.skeleton
    forearm = (bones == sk.index("right_elbow")) | (bones == sk.index("right_wrist"))
    # Where the detail would be drawn without occlusion, the arm now covers it.
    rest_strokes, rest_count, _ = _visible_samples(bound, mesh, _rest(mesh), cam, renderer)
    rest_points = np.concatenate([s.points for s in rest_strokes])
    c, r = np.floor(rest_points).astype(int).T
    covered = forearm[r, c]
    assert covered.mean() > 0.3
    assert count <= rest_count - 0.8 * covered.sum()
    # What is still drawn lies on the head, never on the arm; the stroke split into pieces.
    for s in strokes:
        c, r = np.floor(s.points).astype(int).T
        assert np.mean(bones[r, c] == sk.index("head")) > 0.9


def test_detail_drawn_on_a_generated_frame(reg, renderer):
    mesh = reg.mesh
    walk = default_motion("walk", mesh.skeleton)
    posed = skin(mesh, walk.rotations[5], walk.root_positions[5])
    cam = Camera.framing(posed, 60, 0, 320, 320, yfov_deg=30)
    # A pocket on the chest, drawn in the frame's pixels, a little off the figure at one end.
    chest = walk.positions[5, mesh.skeleton.index("chest")]
    centre = cam.project(chest[None])[0]
    pocket = Stroke.from_points(centre + [[-6.0, 4.0], [6.0, 4.0], [6.0, 14.0]])
    pose = FramePose(walk.rotations[5], walk.root_positions[5], cam)
    bound = bind_details([pocket], "frame 5", pose, mesh, renderer)
    geometry = next(iter_frame_geometry(mesh, walk, cam, frames=[5], renderer=renderer))
    (again,) = place_details(bound, geometry, mesh)
    # Placed in the frame it was drawn on, the detail comes back where it was drawn.
    assert np.abs(again.points[0] - pocket.points[0]).max() < 0.05
    assert np.abs(again.points[-1] - pocket.points[-1]).max() < 0.05
    assert len(again.points) >= pocket.length
    # A later frame moves it with the chest.
    later = next(iter_frame_geometry(mesh, walk, cam, frames=[9], renderer=renderer))
    (moved,) = place_details(bound, later, mesh)
    shift = cam.project(walk.positions[9, mesh.skeleton.index("chest")][None])[0] - centre
    assert np.linalg.norm(moved.points.mean(0) - again.points.mean(0) - shift) < 3.0


def test_unproject_inverts_project():
    points = np.random.default_rng(1).normal(size=(20, 3))
    for cam in (Camera.orthographic_view(np.zeros(3), 2.0, 30, 10, 200, 150),
                Camera.perspective_view(np.zeros(3), 6.0, -50, 20, 200, 150)):
        back = unproject(cam, cam.project(points), cam.view_depth(points))
        np.testing.assert_allclose(back, points, atol=1e-9)


def test_bad_input(reg, bound, renderer):
    with pytest.raises(InputError):
        bind_details(["not a stroke"], "front", reg.poses["front"], reg.mesh, renderer)
    with pytest.raises(InputError):
        bind_details([], "front", object(), reg.mesh, renderer)
    mesh = reg.mesh
    walk = default_motion("walk", mesh.skeleton)
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0, 0, 64, 64)
    geometry = next(iter_frame_geometry(mesh, walk, cam, frames=[0], renderer=renderer))
    with pytest.raises(InputError):
        place_details(bound, replace(geometry, vertices=geometry.vertices[:10]), mesh)
