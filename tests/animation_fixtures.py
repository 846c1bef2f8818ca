"""The bundled example registered once per test module, as a project in memory."""

from __future__ import annotations

from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def registered_example(renderer):
    """``(project, sheet_image)`` for examples/hero_sheet.png, registered."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.project import Project
    from sheetanim.registration._register import register_sheet
    from sheetanim.sheet._tracing import trace_views

    sheet = EXAMPLES / "hero_sheet.png"
    image = read_sheet_image(sheet)
    views = trace_views(image, source=str(sheet))
    joints = read_joints_file(EXAMPLES / "hero_joints.json")
    reg = register_sheet(views, joints, renderer=renderer)
    project = Project("hero", dict(views), dict(joints), registration=reg.to_record(),
                      registered_mesh=reg.mesh)
    return project, image


def walk_job(example, frames=(0, 8), chunk=3, size=128, camera=None, **kwargs):
    """The default walk's job for ``example`` (conftest): 128 px, an orbit from the front
    to the side, chunks of 3 frames."""
    from sheetanim.animation._setup import job_from_project
    from sheetanim.motion._default_motions import default_motion
    from sheetanim.render._camera_paths import CameraPath

    project, image, renderer = example
    walk = default_motion("walk", project.registered_mesh.skeleton)
    return job_from_project(project, walk, size=(size, size), frames=frames,
                            camera=camera or CameraPath.orbit(0, 90), sheet_image=image,
                            renderer=renderer, chunk_frames=chunk, **kwargs)


def motion_file(folder, name="walk", fps=120.0):
    """A synthetic BVH of a bundled motion at ``fps`` in ``folder`` (no shared data needed)."""
    from sheetanim.io.bvh import write_bvh
    from sheetanim.motion import default_motion, motion_to_bvh

    path = folder / f"{name}_{fps:g}.bvh"
    write_bvh(path, motion_to_bvh(default_motion(name, fps=fps)))
    return path


def two_image_sheet(folder: Path) -> tuple[Path, Path, Path]:
    """The bundled sheet cut in two images of different sizes, written in ``folder``.

    ``front.png`` as drawn, ``side.png`` at half its size and ``joints.json`` for both; their
    paths.
    """
    import json

    import cv2

    from sheetanim.io.images import write_png
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.sheet import trace_views

    sheet = read_sheet_image(EXAMPLES / "hero_sheet.png")
    split = int(trace_views(sheet)["side"].box[0])
    side = sheet[:, split:]
    write_png(folder / "front.png", sheet[:, :split])
    write_png(folder / "side.png", cv2.resize(side, (side.shape[1] // 2, side.shape[0] // 2),
                                              interpolation=cv2.INTER_AREA))
    joints = json.loads((EXAMPLES / "hero_joints.json").read_text())
    joints["side"] = {n: [(x - split) / 2, y / 2] for n, (x, y) in joints["side"].items()}
    (folder / "joints.json").write_text(json.dumps(joints))
    return folder / "front.png", folder / "side.png", folder / "joints.json"


def registered_folder(parent: Path) -> Path:
    """The bundled example as a registered project folder under ``parent``, by the commands."""
    from sheetanim.cli import main

    folder = parent / "hero.sheetanim"
    if main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(folder), "--joints",
             str(EXAMPLES / "hero_joints.json")]) != 0 or main(["register", str(folder)]) != 0:
        raise RuntimeError("the bundled example did not initialise and register")
    return folder
