"""The bundled example registered once per test module, as a project in memory."""

from __future__ import annotations

from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def registered_example(renderer):
    """``(project, sheet_image)`` for examples/hero_sheet.png, registered."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.project import Project
    from sheetanim.registration import register_sheet
    from sheetanim.sheet_tracing import trace_views

    sheet = EXAMPLES / "hero_sheet.png"
    image = read_sheet_image(sheet)
    views = trace_views(image, source=str(sheet))
    joints = read_joints_file(EXAMPLES / "hero_joints.json")
    reg = register_sheet(views, joints, renderer=renderer)
    project = Project("hero", dict(views), dict(joints), registration=reg.to_record(),
                      registered_mesh=reg.mesh)
    return project, image
