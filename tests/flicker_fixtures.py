"""The default walk of the bundled example rendered for flicker measurements."""

from __future__ import annotations

import numpy as np


def walk_frames(project, renderer, *, size=512, **job_options):
    """``(frames, fidelities, reused_share, strokes_seconds)`` of the default walk seen from
    30 degrees, one smoothing run over the whole motion; frames are
    :class:`sheetanim.strokes._flicker.FlickerFrame`."""
    from sheetanim.animation._frames import iter_animation_frames
    from sheetanim.animation._setup import job_from_project
    from sheetanim.motion._default_motions import default_motion
    from sheetanim.render._camera_paths import CameraPath
    from sheetanim.strokes._flicker import FlickerFrame
    from sheetanim.strokes._metrics import fidelity
    from sheetanim.strokes._temporal_smoothing import FramePose

    walk = default_motion("walk", project.registered_mesh.skeleton)
    job = job_from_project(project, walk, size=(size, size), camera=CameraPath.fixed(30.0),
                           colour=False, renderer=renderer, chunk_frames=walk.frames,
                           **job_options)
    frames, fids, reused, drawn = [], [], 0, 0
    timings: dict[str, float] = {}
    for layers in iter_animation_frames(job, range(walk.frames), renderer=renderer,
                                        timings=timings):
        g = layers.geometry
        fids.append(fidelity(layers.strokes, g.curves))
        pose = FramePose.from_frame(g.frame, walk.rotations[g.frame],
                                    walk.global_rotations[g.frame], g.vertices,
                                    job.mesh.vertex_bones, g.camera)
        frames.append(FlickerFrame(layers.lines, g.curves, pose))
        if g.frame:
            reused += layers.reused_bones
            drawn += layers.drawn_bones
    return frames, np.asarray(fids), reused / max(drawn, 1), timings["strokes"]
