"""Pictures that let a person check a registration.

Silhouette and skeleton over the drawing, and the registered mesh's outline in each view.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import cv2
import numpy as np

from sheetanim.registration._register import pose_from_record
from sheetanim.registration._shape_fitting import render_silhouette
from sheetanim.registration._view_pose import ViewPose
from sheetanim.render import FrameRenderer
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import SheetView, ViewJoints

_LEFT, _RIGHT, _CENTRE = (40, 110, 230), (230, 60, 40), (40, 170, 60)  # RGB
_OUTLINE = (255, 0, 200)


def _side_colour(name: str) -> tuple[int, int, int]:
    return _LEFT if name.startswith("left_") else _RIGHT if name.startswith("right_") else _CENTRE


def registration_overlay(image: np.ndarray, view: SheetView, pose: ViewPose,
                         silhouette: np.ndarray, joints: ViewJoints | None = None,
                         margin: int = 20) -> np.ndarray:
    """Draw the registered silhouette outline and posed skeleton over one view.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8
        The view's source image.
    view : SheetView
    pose : ViewPose
        The registered pose and camera of this view.
    silhouette : (H, W) bool
        The registered mesh rendered into the source image frame.
    joints : ViewJoints, optional
        The joints registration used, drawn as hollow circles (the skeleton's own joints
        are filled dots), so misplaced joints stand out.
    margin : int
        Pixels kept around the view box.

    Returns
    -------
    (h, w, 3) uint8
        The view box (plus margin) of the image, faded, with the drawing's outline in grey,
        the registered silhouette in magenta, bones coloured by side (the character's left
        blue, right red, centre green).
    """
    rgb = np.ascontiguousarray(image[..., :3])
    if image.shape[-1] == 4:
        alpha = image[..., 3:4].astype(np.float32) / 255.0
        rgb = (rgb * alpha + 255 * (1 - alpha)).astype(np.uint8)
    canvas = (0.55 * rgb + 0.45 * 255).astype(np.uint8)
    h, w = canvas.shape[:2]
    scale = max(1, int(round(max(h, w) / 1000)))
    drawn = [np.round(view.contour).astype(np.int32).reshape(-1, 1, 2)]
    cv2.polylines(canvas, drawn, True, (120, 120, 120), scale, cv2.LINE_AA)
    outlines, _ = cv2.findContours(silhouette.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(canvas, outlines, -1, _OUTLINE, 2 * scale, cv2.LINE_AA)
    px = pose.joint_pixels
    names = pose.skeleton.names
    for j, parent in enumerate(pose.skeleton.parents):
        if parent >= 0:
            a, b = np.round(px[parent]).astype(int), np.round(px[j]).astype(int)
            cv2.line(canvas, tuple(a), tuple(b), _side_colour(names[j]), 2 * scale, cv2.LINE_AA)
    for j, name in enumerate(names):
        cv2.circle(canvas, tuple(np.round(px[j]).astype(int)), 3 * scale, _side_colour(name),
                   -1, cv2.LINE_AA)
        given = joints.get(name) if joints is not None else None
        if given is not None:
            cv2.circle(canvas, tuple(np.round(given).astype(int)), 6 * scale, (0, 0, 0),
                       scale, cv2.LINE_AA)
    x0, y0, x1, y1 = (int(v) for v in view.box)
    return canvas[max(0, y0 - margin):min(h, y1 + margin), max(0, x0 - margin):min(w, x1 + margin)]


def _silhouette_outlines(mask: np.ndarray) -> list[np.ndarray]:
    """Outer boundaries of a silhouette.

    Parameters
    ----------
    mask : (H, W) bool
        Silhouette in source-image pixels.

    Returns
    -------
    list of (n, 2) float64
        Closed polylines (the first point not repeated) through the boundary pixels' centres,
        source-image coordinates; boundaries of fewer than three points are left out.
    """
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    # Boundary pixels' centres sit at +0.5 in sheet coordinates.
    return [c.reshape(-1, 2).astype(np.float64) + 0.5 for c in contours if len(c) >= 3]


def registered_outlines(mesh: RiggedMesh, record: Mapping[str, Any], renderer: FrameRenderer,
                        views: Iterable[str] | None = None) -> dict[str, list[np.ndarray]]:
    """The registered mesh posed as in each view, rendered into the view's image and outlined.

    Parameters
    ----------
    mesh : RiggedMesh
        The registered mesh, rest pose.
    record : mapping
        The registration as ``to_record()`` of :func:`register_sheet`'s result stores it
        (its ``poses`` per view).
    renderer : FrameRenderer
        Renders the silhouettes (on the thread that owns its GL context).
    views : iterable of str, optional
        Views to outline, default every view the record poses; a view it does not pose is
        left out.

    Returns
    -------
    dict of str to list of (n, 2) float64
        Per view, the outer boundaries of the rendered silhouette: closed polylines (first
        point not repeated) through the boundary pixels' centres, source-image pixels;
        boundaries of fewer than three points left out.
    """
    poses = record.get("poses", {})
    names = poses if views is None else views
    return {name: _silhouette_outlines(render_silhouette(
                mesh, pose_from_record(name, poses[name], mesh), renderer))
            for name in names if poses.get(name) is not None}
