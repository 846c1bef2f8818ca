"""The round trip: a sheet view's registered pose seen through that view's own camera.

One frame made by the same pipeline as every other (registered mesh, colour, synthesized
strokes, details), never from the sheet's pixels, in the view's box: it lies over the drawn
view pixel for pixel, so holding it over the drawing shows what registration and the
frame stages lost (``sheetanim render P --pose sheet --camera front``,
:mod:`sheetanim.appearance` fidelity measures).
"""

from __future__ import annotations

import numpy as np

from sheetanim.animation._frames import AnimationJob
from sheetanim.animation._setup import job_from_project, registered_poses
from sheetanim.errors import InputError
from sheetanim.motion import Motion
from sheetanim.project import Project
from sheetanim.render import CameraPath, FrameRenderer

#: Frame rate of the one-frame motion (nothing plays it; videos need one).
SHEET_POSE_FPS = 24.0


def sheet_pose_motion(project: Project, view: str) -> Motion:
    """A one-frame motion holding ``view``'s registered pose, on the registered skeleton."""
    poses = registered_poses(project)
    if view not in poses:
        raise InputError(f"expected a registered view among {sorted(poses)}, got {view!r}",
                         argument="--camera")
    pose = poses[view]
    return Motion(project.registered_mesh.skeleton, np.asarray(pose.rotations)[None],
                  np.asarray(pose.root_position)[None], SHEET_POSE_FPS)


def sheet_pose_job(project: Project, view: str, *, renderer: FrameRenderer,
                   **options) -> AnimationJob:
    """The job of one frame: ``view``'s registered pose through its own registered camera.

    The camera is cropped to the view's box: frames are the box's size and frame pixel
    ``(x, y)`` is sheet pixel ``(x0 + x, y0 + y)``.

    Parameters
    ----------
    project : Project
        Registered.
    view : str
        ``'front'`` or ``'side'``.
    renderer : FrameRenderer
    **options
        Passed to :func:`~sheetanim.animation.job_from_project` (``style``,
        ``sheet_image``, ``colour``, ``details``, ``lines``, ``smoothing``).
    """
    motion = sheet_pose_motion(project, view)
    camera = registered_poses(project)[view].camera.cropped(project.views[view].box)
    return job_from_project(project, motion, size=(camera.width, camera.height),
                            camera=CameraPath.still(camera), renderer=renderer, **options)
