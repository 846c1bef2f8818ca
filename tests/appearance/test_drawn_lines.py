"""The drawing's own interior lines carried on the surface, and contours between parts.

The bundled example with a stripe painted across the shirt of its front view: the stripe is
an interior line, carried in the sheet pose, in a 30-degree turn and hidden when the body
turns its back; a forearm held across the chest has a line between it and the torso.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sheetanim.animation._frames import AnimationJob, iter_animation_frames
from sheetanim.animation._setup import registered_poses
from sheetanim.appearance._details import BoundDetails, place_details
from sheetanim.appearance._drawn_lines import (
    bind_drawn_lines,
    interior_lines,
    join_details,
    keep_samples,
)
from sheetanim.camera import Camera
from sheetanim.motion._motion import Motion
from sheetanim.render._camera_paths import CameraPath
from sheetanim.render._frame_geometry import iter_frame_geometry
from sheetanim.render._skinning import skin

STRIPE_COLOUR = (40, 20, 90)


def _stripe(project) -> tuple[np.ndarray, np.ndarray]:
    """(2, 2) ends of a horizontal stripe across the front view's chest, source pixels.

    A third of the way from the shoulders to the hips, from the torso's left outline to its
    right one (the drawn outline at that row).
    """
    joints = project.joints["front"]
    names = list(joints.names)
    neck = joints.positions[names.index("neck")]
    pelvis = joints.positions[names.index("pelvis")]
    y = int(round(neck[1] + 0.45 * (pelvis[1] - neck[1])))
    view = project.views["front"]
    x0, y0 = (int(v) for v in view.box[:2])
    row = view.mask[y - y0]
    centre = int(round(neck[0])) - x0
    left = centre - np.argmin(row[centre::-1])
    right = centre + np.argmin(row[centre:])
    return np.array([[x0 + left, y], [x0 + right, y]], np.float64), np.array([y])


def _striped(project, image) -> tuple[np.ndarray, np.ndarray]:
    ends, _ = _stripe(project)
    striped = image.copy()
    cv2.line(striped, *(tuple(int(v) for v in p) for p in ends), (*STRIPE_COLOUR, 255)[
        :image.shape[2]], 4)
    return striped, ends


def _on_stripe(strokes, ends, tolerance=3.0):
    """Samples of ``strokes`` (source pixels) within ``tolerance`` of the stripe's segment."""
    points = np.concatenate([s.points for s in strokes]) if strokes else np.zeros((0, 2))
    a, b = ends
    t = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    distance = np.linalg.norm(points - (a + t[:, None] * (b - a)), axis=1)
    return points[distance <= tolerance]


@pytest.fixture(scope="module")
def stripe(example):
    project, image, renderer = example
    striped, ends = _striped(project, image)
    lines = {"front": interior_lines(striped, project.views["front"])}
    bound = bind_drawn_lines(lines, registered_poses(project), project.registered_mesh,
                             renderer)
    plain = bind_drawn_lines({"front": interior_lines(image, project.views["front"])},
                             registered_poses(project), project.registered_mesh, renderer)
    return ends, lines["front"], bound, plain


def test_the_stripe_is_an_interior_line_and_the_outline_is_not(example, stripe):
    project, image, _ = example
    ends, lines, _, _ = stripe
    found = _on_stripe(lines, ends)
    length = np.linalg.norm(ends[1] - ends[0])
    # Along most of the stripe, short of the outline at its two ends.
    assert np.ptp(found[:, 0]) >= 0.7 * length
    drawn = [s for s in lines if len(_on_stripe([s], ends)) >= 0.8 * len(s.points)]
    colour = np.median([s.colour[:3] for s in drawn], axis=0)
    np.testing.assert_allclose(colour, np.array(STRIPE_COLOUR) / 255.0, atol=0.12)
    assert np.median([s.width for s in drawn]) == pytest.approx(4.0, abs=2.0)
    # No interior line runs within the outline's band: the outline is synthesized.
    view = project.views["front"]
    inside = cv2.distanceTransform(np.pad(view.mask, 1).astype(np.uint8), cv2.DIST_L2,
                                   5)[1:-1, 1:-1]
    x0, y0 = (int(v) for v in view.box[:2])
    points = np.concatenate([s.points for s in lines]).astype(int) - (x0, y0)
    assert np.all(inside[points[:, 1], points[:, 0]] > 3.0)
    # The drawing's own inner lines (eyes, hairline, collar, sleeve ends, waist) are there.
    assert len(interior_lines(image, view)) >= 8


def _geometry(project, renderer, azimuth=None, rotations=None, size=512):
    """The front view's pose (or ``rotations``) through its own camera, or turned."""
    mesh = project.registered_mesh
    pose = registered_poses(project)["front"]
    rot = np.asarray(pose.rotations if rotations is None else rotations)
    motion = Motion(mesh.skeleton, rot[None], np.asarray(pose.root_position)[None], 24.0)
    if azimuth is None:
        camera = pose.camera
    else:
        posed = skin(mesh, rot, pose.root_position)
        camera = Camera.framing(posed, azimuth, 0, size, size, margin=0.1)
    return next(iter_frame_geometry(mesh, motion, camera, frames=[0], renderer=renderer))


def _stripe_samples(bound, plain, geometry, mesh):
    """Visible samples of the stripe's strokes (those not in the plain sheet's lines)."""
    stripe_only = keep_samples(bound, np.isin(bound.stroke_index, _new_strokes(bound, plain)))
    return sum(len(s.points) for s in place_details(stripe_only, geometry, mesh)), \
        len(stripe_only)


def _new_strokes(bound, plain):
    """Strokes of ``bound`` whose samples lie on faces no stroke of ``plain`` is bound to."""
    new = []
    for s in range(len(bound.widths)):
        faces = bound.faces[bound.stroke_index == s]
        if np.isin(faces, plain.faces).mean() < 0.5:
            new.append(s)
    return np.asarray(new)


def test_the_stripe_shows_in_the_sheet_pose_and_a_turn_and_hides_behind(example, stripe):
    project, _, renderer = example
    mesh = project.registered_mesh
    ends, _, bound, plain = stripe
    sheet = _geometry(project, renderer)
    placed = place_details(bound, sheet, mesh)
    # In the sheet pose the carried stripe lies where it was drawn.
    assert len(_on_stripe(placed, ends)) >= 0.7 * np.linalg.norm(ends[1] - ends[0])
    shown, total = _stripe_samples(bound, plain, sheet, mesh)
    assert total > 0 and shown >= 0.9 * total
    turned, _ = _stripe_samples(bound, plain, _geometry(project, renderer, 30.0), mesh)
    assert turned >= 0.6 * total
    back, _ = _stripe_samples(bound, plain, _geometry(project, renderer, 180.0), mesh)
    assert back == 0


def _arm_across(project) -> np.ndarray:
    """(J, 4): the front pose with the right forearm held across the chest, in front of it."""
    mesh = project.registered_mesh
    sk = mesh.skeleton
    pose = registered_poses(project)["front"]
    rot = np.array(pose.rotations)
    world, _ = sk.forward_kinematics(rot, np.asarray(pose.root_position))
    for joint, child, direction in (("right_shoulder", "right_elbow", (0.0, -0.75, 0.65)),
                                    ("right_elbow", "right_wrist", (1.0, 0.25, 0.25))):
        j, c = sk.index(joint), sk.index(child)
        rest = sk.offsets[c] / np.linalg.norm(sk.offsets[c])
        turn, _ = Rotation.align_vectors([direction], [rest])
        wanted = turn.as_matrix()
        rot[j] = Rotation.from_matrix(world[sk.parents[j]].T @ wanted).as_quat()
        world[j] = wanted
    return rot


def test_an_arm_across_the_chest_has_a_line_between_it_and_the_torso(example):
    project, _, renderer = example
    mesh = project.registered_mesh
    geometry = _geometry(project, renderer, rotations=_arm_across(project))
    ids = np.asarray(geometry.buffers.bone_ids)
    sk = mesh.skeleton
    forearm = ids == sk.index("right_elbow")
    torso = np.isin(ids, [sk.index(n) for n in ("spine", "chest", "pelvis")])
    # Torso pixels touching the forearm: the border of the arm over the body.
    border = torso & cv2.dilate(forearm.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert border.sum() >= 40
    motion = Motion(sk, _arm_across(project)[None],
                    np.asarray(registered_poses(project)["front"].root_position)[None], 24.0)
    camera = geometry.camera
    job = AnimationJob(mesh, motion, CameraPath.still(camera), (camera.width, camera.height),
                       (0, 1), smoothing=None)
    frame = next(iter_animation_frames(job, range(1), renderer=renderer))
    ink = frame.lines[..., 3] >= 128
    near = cv2.dilate(ink.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    assert near[border].mean() >= 0.8


def test_keep_samples_splits_strokes_where_samples_drop_out():
    n = 10
    bound = BoundDetails("front", np.r_[np.zeros(n, int), np.ones(4, int)], np.arange(n + 4),
                         np.full((n + 4, 3), 1 / 3), np.zeros((n + 4, 3)), np.ones(n + 4),
                         [2.0, 3.0], [(0, 0, 0, 1), (1, 0, 0, 1)], 100.0)
    keep = np.ones(n + 4, bool)
    keep[[4, 5]] = False  # the first stroke broken in the middle
    keep[n + 1:] = False  # the second left with one sample: dropped
    kept = keep_samples(bound, keep)
    assert list(kept.stroke_index) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert list(kept.widths) == [2.0, 2.0] and len(kept.colours) == 2
    joined = join_details([kept, bound])
    assert len(joined.widths) == 4 and len(joined) == len(kept) + len(bound)
    assert join_details([]) is None


def _flat_figure(mark) -> tuple[np.ndarray, object]:
    """A flat-filled figure with no outline (a toon render) and ``mark(image)`` drawn on it."""
    from sheetanim.sheet._tracing import trace_views

    image = np.full((400, 300, 3), 255, np.uint8)
    cv2.ellipse(image, (150, 200), (90, 170), 0, 0, 360, (90, 140, 200), -1)
    mark(image)
    return image, trace_views(image)["front"]


def test_a_toon_render_carries_its_solid_eyes_and_no_shading_edges(shared_data):
    """The KayKit knight's front view: flat toon shading, no inked outline, solid black eyes
    (which the texture takes out of its fills as lines): the eyes are carried."""
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.sheet._tracing import trace_views

    path = shared_data / "characters3d" / "kaykit_knight" / "rendered" / \
        "knight_model_sheet_front_side.png"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    image = read_sheet_image(path)
    half = image.shape[1] // 2
    view = trace_views(image, views=("front",), boxes={"front": (0, 0, half, image.shape[0])},
                       source=str(path))["front"]
    lines = interior_lines(image, view)
    # The eyes: the two largest near-black blobs of the view.
    black = (image[..., :3].max(axis=2) < 40).astype(np.uint8)
    black[:, half:] = 0
    _, _, stats, centres = cv2.connectedComponentsWithStats(black, 8)
    eyes = centres[1 + np.argsort(stats[1:, cv2.CC_STAT_AREA])[-2:]]
    points = np.concatenate([s.points for s in lines])
    for eye in eyes:
        near = [s for s in lines if np.linalg.norm(s.points - eye, axis=1).min() < 8.0]
        assert near and max(s.width for s in near) >= 15.0
    # Few strokes: the shading edges of a line-less drawing are not lines.
    assert len(lines) <= 20 and len(points) < 600


def _flat_figure(mark) -> tuple[np.ndarray, object]:
    """A flat-filled figure with no outline (a toon render) and ``mark(image)`` drawn on it."""
    from sheetanim.sheet._tracing import trace_views

    image = np.full((400, 300, 3), 255, np.uint8)
    cv2.ellipse(image, (150, 200), (90, 170), 0, 0, 360, (90, 140, 200), -1)
    mark(image)
    return image, trace_views(image)["front"]


def test_thin_strokes_on_a_figure_without_an_inked_outline_are_not_carried():
    image, view = _flat_figure(lambda im: cv2.line(im, (110, 250), (190, 250), (40, 40, 40), 2))
    assert interior_lines(image, view) == ()
    # The same stroke on the figure outlined in ink is one of its lines.
    image, view = _flat_figure(lambda im: (
        cv2.line(im, (110, 250), (190, 250), (40, 40, 40), 2),
        cv2.ellipse(im, (150, 200), (90, 170), 0, 0, 360, (40, 40, 40), 2)))
    lines = interior_lines(image, view)
    assert lines and all(abs(s.points[:, 1].mean() - 250) < 2 for s in lines)
