"""The drawing as the surface's texture: fill images, projection, and a boundary kept sharp."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sheetanim.animation._frames import iter_animation_frames
from sheetanim.animation._setup import job_from_project, registered_poses
from sheetanim.appearance._colour import (
    colour_from_sheet,
    project_vertex_colours,
    smooth_vertex_colours,
)
from sheetanim.appearance._texture import fill_image
from sheetanim.motion._motion import Motion
from sheetanim.render._camera_paths import CameraPath

RED, GREEN = (200, 40, 40), (40, 170, 60)


def _split_shirt(image, view):
    """The sheet with the front view's shirt green left of its middle, red right of it."""
    out = image.copy()
    x0, y0, x1, y1 = (int(v) for v in view.box)
    rgb = out[y0:y1, x0:x1, :3].astype(int)
    shirt = view.mask & (rgb[..., 0] > 150) & (rgb[..., 1] < 90) & (rgb[..., 2] < 90)
    cols = np.flatnonzero(shirt.any(axis=0))
    middle = int(np.median(np.nonzero(shirt)[1]))
    assert len(cols) > 50  # the example's red shirt
    left = shirt.copy()
    left[:, middle:] = False
    crop = out[y0:y1, x0:x1]
    crop[shirt, :3] = RED
    crop[left, :3] = GREEN
    return out


def _transition_px(colour, rows):
    """Median over rows of the pixels between the green and the red run of a row."""
    widths = []
    for row in rows:
        rgb = colour[row, :, :3].astype(int)
        green = np.flatnonzero(np.abs(rgb - GREEN).max(axis=1) < 25)
        red = np.flatnonzero(np.abs(rgb - RED).max(axis=1) < 25)
        if len(green) > 10 and len(red) > 10 and green.max() < red.min():
            widths.append(red.min() - green.max() - 1)
    assert len(widths) >= 10
    return float(np.median(widths))


def test_a_sharp_fill_boundary_stays_sharp_in_a_turned_frame(example):
    project, image, renderer = example
    sheet = _split_shirt(image, project.views["front"])
    pose = registered_poses(project)["front"]
    still = Motion(project.registered_mesh.skeleton, np.asarray(pose.rotations)[None],
                   np.asarray(pose.root_position)[None], 24.0)
    job = job_from_project(project, still, size=(512, 512), camera=CameraPath.fixed(30),
                           sheet_image=sheet, smoothing=None, renderer=renderer, lines=False,
                           colour=True)
    assert job.texture is not None and job.colours is None
    layers = next(iter_animation_frames(job, range(1), renderer=renderer))
    shirt_rows = np.flatnonzero((np.abs(layers.colour[..., :3].astype(int) - RED).max(axis=2)
                                 < 25).sum(axis=1) > 20)
    rows = shirt_rows[len(shirt_rows) // 4: 3 * len(shirt_rows) // 4]
    textured = _transition_px(layers.colour, rows)
    # The same frame coloured per vertex, as before the texture: the boundary spreads over
    # the faces across it.
    colours = smooth_vertex_colours(project_vertex_colours(
        project.registered_mesh, registered_poses(project),
        colour_from_sheet(sheet, project.views), renderer), project.registered_mesh)
    per_vertex = next(iter_animation_frames(replace(job, texture=None, colours=colours),
                                            range(1), renderer=renderer))
    blurred = _transition_px(per_vertex.colour, rows)
    assert textured <= 2.0 < blurred, (textured, blurred)


def test_fill_images_keep_fills_and_lose_lines(example):
    project, image, _ = example
    view = project.views["front"]
    fill = fill_image(image, view)
    x0, y0, x1, y1 = (int(v) for v in view.box)
    assert fill.shape == (y1 - y0, x1 - x0, 3)
    drawn = image[y0:y1, x0:x1, :3].astype(int)
    dark = (drawn.max(axis=2) < 60) & view.mask
    assert dark.sum() > 1000  # the outline and inner lines
    # Lines are gone (filled from the fills beside them), outside is the nearest fill.
    assert (fill[dark].max(axis=1) < 60).mean() < 0.05
    assert (fill[~view.mask].max(axis=1) > 250).mean() < 0.05
