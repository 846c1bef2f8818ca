"""Animation jobs: per-frame layers, redraws on frames, and resumable parallel export."""

from sheetanim.animation._batch import BatchReport, ShotReport, check_shots, render_batch
from sheetanim.animation._export import (
    ExportOptions,
    export_animation,
    formats_from_text,
    parse_frame_range,
)
from sheetanim.animation._frames import (
    AnimationJob,
    FrameCancelled,
    FrameLayers,
    iter_animation_frames,
    layers_from_geometry,
)
from sheetanim.animation._redraws import bind_frame_detail, bind_frame_redraw
from sheetanim.animation._render_project import (
    project_job,
    project_motion,
    render_project,
    retimed_drawings,
)
from sheetanim.animation._setup import job_from_project, registered_poses, view_images
from sheetanim.animation._sheet_pose import sheet_pose_job, sheet_pose_motion
from sheetanim.animation._workers import RenderWorkers
from sheetanim.io.frame_writers import over_background

__all__ = [
    "AnimationJob", "BatchReport", "bind_frame_detail", "bind_frame_redraw", "check_shots",
    "export_animation", "ExportOptions", "formats_from_text", "FrameCancelled", "FrameLayers",
    "iter_animation_frames", "job_from_project", "layers_from_geometry", "over_background",
    "parse_frame_range", "project_job", "project_motion", "registered_poses", "render_batch",
    "render_project", "RenderWorkers", "retimed_drawings", "sheet_pose_job", "sheet_pose_motion",
    "ShotReport", "view_images",
]
