"""Contact sheets: a grid of frames of a motion, drawn as the template's bone curves.

Used by ``sheetanim motion --preview`` so a user sees at a glance whether a motion file was
understood (a walk walks, nobody upside down).
"""

from __future__ import annotations

import cv2
import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.motion import Motion
from sheetanim.render._bone_curves import extract_bone_curves
from sheetanim.render._curve_drawing import bone_colours, draw_bone_curves
from sheetanim.render._renderer import FrameRenderer
from sheetanim.render._skinning import skin
from sheetanim.rigged_mesh import RiggedMesh


def contact_sheet_frames(frames: int, count: int) -> np.ndarray:
    """(k,) int64: ``count`` frame indices spread evenly over ``frames`` (all if fewer)."""
    if frames < 1 or count < 1:
        raise InputError("expected at least one frame and one cell", argument="frames/count")
    return np.unique(np.linspace(0, frames - 1, min(count, frames)).round().astype(np.int64))


def motion_contact_sheet(
    mesh: RiggedMesh,
    motion: Motion,
    *,
    count: int = 12,
    columns: int = 4,
    cell: int = 256,
    azimuth_deg: float = 45.0,
    elevation_deg: float = 10.0,
    renderer: FrameRenderer | None = None,
) -> np.ndarray:
    """Render evenly spaced frames of ``motion`` on ``mesh`` into one labelled grid.

    Every cell uses the same scale and follows the character's pelvis horizontally, so poses
    compare directly and a walk stays in frame; the ground line is drawn in grey.

    Parameters
    ----------
    mesh : RiggedMesh
        Mesh on the motion's skeleton.
    motion : Motion
    count, columns, cell : int
        Number of frames shown, cells per row and cell size in pixels.
    azimuth_deg, elevation_deg : float
        Viewpoint (azimuth 0 sees the character's front).
    renderer : FrameRenderer, optional
        A renderer to reuse; one is made (and closed) when omitted.

    Returns
    -------
    (rows * cell, columns * cell, 3) uint8
        RGB image on white.
    """
    if len(mesh.skeleton) != len(motion.skeleton):
        raise InputError("the mesh and the motion must share one skeleton", argument="motion")
    if columns < 1 or cell < 32:
        raise InputError("expected columns >= 1 and cells of at least 32 px", argument="cell")
    picks = contact_sheet_frames(motion.frames, count)
    verts = skin(mesh, motion.rotations[picks], motion.root_positions[picks])
    # One scale for all cells: the tallest extent of any shown pose about its pelvis.
    pelvis = motion.root_positions[picks]
    rel = verts - pelvis[:, None]
    extent = 1.1 * max(float(np.abs(rel[..., 1]).max()), float(np.abs(rel[..., [0, 2]]).max()))
    rows = -(-len(picks) // columns)
    sheet = np.full((rows * cell, columns * cell, 3), 255, np.uint8)
    colours = bone_colours(len(mesh.skeleton))
    own = renderer is None
    renderer = FrameRenderer() if own else renderer
    try:
        for i, (frame, v) in enumerate(zip(picks, verts, strict=True)):
            centre = np.array([pelvis[i, 0], pelvis[i, 1], pelvis[i, 2]])
            cam = Camera.orthographic_view(centre, extent, azimuth_deg, elevation_deg, cell, cell)
            buffers = renderer.render(v, mesh.faces, mesh.face_bones, cam)
            image = np.full((cell, cell, 3), 255, np.uint8)
            ground = np.array([[centre[0] - 5, 0, centre[2]], [centre[0] + 5, 0, centre[2]],
                               [centre[0], 0, centre[2] - 5], [centre[0], 0, centre[2] + 5]])
            g = np.round(cam.project(ground)).astype(int)
            for a, b in ((0, 1), (2, 3)):
                cv2.line(image, tuple(g[a]), tuple(g[b]), (200, 200, 200), 1, cv2.LINE_AA)
            curves = extract_bone_curves(buffers)
            image = draw_bone_curves(curves, colours=colours, thickness=1, background=image)
            cv2.putText(image, f"{frame}", (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (60, 60, 60),
                        1, cv2.LINE_AA)
            r, c = divmod(i, columns)
            sheet[r * cell:(r + 1) * cell, c * cell:(c + 1) * cell] = image
    finally:
        if own:
            renderer.close()
    return sheet
