import numpy as np
import pytest

from sheetanim.animation import iter_animation_frames, job_from_project
from sheetanim.errors import InputError
from sheetanim.motion import Motion, retarget
from sheetanim.render import CameraPath, camera_for_frame, skin


def _raised_arm(skeleton, frames=24):
    """The T-pose raising the left arm straight over the head in the middle frames (+z at
    the shoulder lifts it), the figure stepping 0.4 m to its left: a synthetic dab."""
    from scipy.spatial.transform import Rotation

    rotations = np.zeros((frames, len(skeleton), 4))
    rotations[..., 3] = 1.0
    angle = 100.0 * np.sin(np.linspace(0.0, np.pi, frames))
    rotations[:, skeleton.index("left_shoulder")] = Rotation.from_euler(
        "z", angle[:, None], degrees=True).as_quat()
    root = np.zeros((frames, 3))
    root[:, 0] = np.linspace(0.0, 0.4, frames)
    motion = Motion(skeleton, rotations, root, 30.0)
    top = motion.positions[:, skeleton.index("left_wrist"), 1]
    assert top[frames // 2] > motion.positions[0, skeleton.index("head_top"), 1] > top[0]
    return motion


def _margins(job):
    """Per frame of the job, the smallest distance of a projected vertex to the image edge."""
    width, height = job.size
    out = []
    for f in range(*job.frame_range):
        vertices = skin(job.mesh, job.motion.rotations[f], job.motion.root_positions[f])
        px = job.camera_at(f, vertices).project(vertices)
        out.append(min(px[:, 0].min(), width - px[:, 0].max(), px[:, 1].min(),
                       height - px[:, 1].max()))
    return np.array(out)


def _job(example, motion, frames=None, **options):
    project, image, renderer = example
    return job_from_project(project, motion, size=(96, 96), frames=frames,
                            camera=CameraPath.fixed(0.0), sheet_image=image, lines=False,
                            renderer=renderer, **options)


@pytest.mark.parametrize("framing", ["shot", "follow"])
def test_no_frame_of_a_raised_arm_touches_the_edge(example, framing):
    motion = _raised_arm(example[0].registered_mesh.skeleton)
    job = _job(example, motion, framing=framing)
    margins = _margins(job)
    assert margins.min() >= 2.0, margins
    # The camera fitted to the first frame alone (the old framing) cuts the hand off.
    first = CameraPath.fixed(0.0).fitted(
        skin(job.mesh, motion.rotations[0], motion.root_positions[0]), 96)
    middle = len(margins) // 2
    vertices = skin(job.mesh, motion.rotations[middle], motion.root_positions[middle])
    assert camera_for_frame(first, middle, len(margins), vertices, 96, 96).project(
        vertices)[:, 1].min() < 0
    # And the rendered frame at the top of the raise is clear of the edge.
    renderer = example[2]
    layers = next(iter_animation_frames(job, range(middle, middle + 1), renderer=renderer))
    alpha = layers.composite[..., 3]
    assert alpha.any() and not (alpha[0].any() or alpha[-1].any() or alpha[:, 0].any()
                                or alpha[:, -1].any())


def test_unknown_framing_is_refused(example):
    with pytest.raises(InputError, match="framing"):
        _job(example, _raised_arm(example[0].registered_mesh.skeleton, 4), framing="tight")


def test_dab_stays_inside_the_front_camera(example, shared_data):
    from sheetanim.io.bvh import read_bvh

    dab = read_bvh(shared_data / "bvh" / "animateddrawings" / "fair1_dab.bvh")
    motion = retarget(dab, example[0].registered_mesh.skeleton).motion
    margins = _margins(_job(example, motion))
    assert margins.min() >= 2.0, (int(np.argmin(margins)), margins.min())


def test_two_images_of_different_sizes_colour_each_view_from_its_own(renderer, tmp_path):
    from sheetanim.animation import view_images
    from sheetanim.appearance import fill_image
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.motion._default_motions import default_motion
    from sheetanim.project import Project
    from sheetanim.registration import register_sheet
    from sheetanim.sheet import trace_sheet_images
    from tests.animation_fixtures import two_image_sheet

    front, side, joints = two_image_sheet(tmp_path)
    traced = trace_sheet_images(front, side, joints=joints)
    reg = register_sheet(traced.views, traced.joints, renderer=renderer)
    project = Project("pair", dict(traced.views), dict(traced.joints),
                      source_images=dict(traced.source_images),
                      registration=reg.to_record(), registered_mesh=reg.mesh)

    images = view_images(project)
    assert images["side"].shape == read_sheet_image(side).shape != images["front"].shape
    walk = default_motion("walk", project.registered_mesh.skeleton)
    job = job_from_project(project, walk, size=(96, 96), frames=(0, 1), sheet_image=images,
                           lines=False, renderer=renderer)
    for k, name in enumerate(("front", "side")):
        np.testing.assert_array_equal(job.texture.images[k],
                                      fill_image(images[name], project.views[name]))
    # One image for both views, as before: the side view was not traced from it.
    with pytest.raises(InputError, match="side view was traced from a"):
        job_from_project(project, walk, size=(96, 96), frames=(0, 1),
                         sheet_image=images["front"], lines=False, renderer=renderer)


def test_a_large_outline_is_sampled_at_a_spacing_that_follows_it(example):
    from dataclasses import replace

    from sheetanim.animation._setup import MAX_CONTOUR_SAMPLES, sheet_style, style_spacing
    from sheetanim.strokes import DEFAULT_SPACING_PX

    square = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [0.0, 1000.0]])
    assert style_spacing(square) == pytest.approx(4000.0 / MAX_CONTOUR_SAMPLES)
    assert style_spacing(square / 10) == DEFAULT_SPACING_PX  # small: the default
    # The bundled example's outline is under the cap: captured as it always was.
    project, _, _ = example
    style = sheet_style(project, "long")
    assert style.spacing == DEFAULT_SPACING_PX
    # At twice the sheet's resolution, no more contour samples than the cap (not twice).
    front = project.views["front"]
    doubled = replace(project, views={**project.views,
                                      "front": replace(front, contour=front.contour * 2.0)})
    large = sheet_style(doubled, "long")
    assert large.spacing > DEFAULT_SPACING_PX
    assert len(large.contour) <= MAX_CONTOUR_SAMPLES + 2 < 2 * len(style.contour) - 50
