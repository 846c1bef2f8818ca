"""One framing for a whole shot: the camera path's scale and centre fitted to every frame.

A camera fitted to the first frame cuts off what later frames raise or throw out (an arm
raised over the head, a jump, a step forward). :func:`fit_frame_range` looks at every frame
of the range through that frame's own viewpoint (an orbit's or a key's azimuth, elevation
and zoom) and fixes the path's ``metres_per_pixel`` so that all of them fit with the path's
margin:

* ``follow=False`` (a **shot**, the animator's locked camera): one look-at point for the
  range, the middle of everything the frames show, so the character moves within the frame.
* ``follow=True``: the camera follows each frame's centroid horizontally at one height, so
  the scale only has to contain each frame around its own centroid.

The fit is exact for orthographic paths; a perspective path is fitted on the plane through
the look-at point (the margin absorbs what comes nearer the lens).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

import numpy as np

from sheetanim.camera import view_direction
from sheetanim.errors import InputError
from sheetanim.render._camera_paths import CameraPath

_UP = np.array([0.0, 1.0, 0.0])


def _view_axes(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """(3, 3) float64: the image's right, up and backward directions in world space."""
    back = view_direction(azimuth_deg, elevation_deg)
    right = np.cross(_UP, back)
    right /= np.linalg.norm(right)  # elevations stay within +-89 degrees: never vertical
    return np.stack([right, np.cross(back, right), back])


def fit_frame_range(path: CameraPath, frames_points: Iterable[np.ndarray], width: int,
                    height: int) -> CameraPath:
    """``path`` with its pixel scale and centre fixed so that every frame fits.

    Parameters
    ----------
    path : CameraPath
        A ``'fixed'``, ``'orbit'`` or ``'keyframed'`` path; its ``follow`` chooses between one
        look-at point for the range (False) and following each frame's centroid (True). A
        path that already fixes its ``metres_per_pixel``, and a ``'still'`` one, come back as
        they are.
    frames_points : iterable of (N, 3) float64
        The character in every frame of the range, in order (the skinned vertices).
    width, height : int
        Image size, pixels.

    Returns
    -------
    CameraPath
        With ``metres_per_pixel`` and ``centre_height`` (and for ``follow=False`` the
        ``centre``) set.
    """
    if path.metres_per_pixel is not None:
        return path
    frames = [np.asarray(p, np.float64) for p in frames_points]
    if not frames or any(p.ndim != 2 or p.shape[1] != 3 or not len(p) for p in frames) or \
            not all(np.all(np.isfinite(p)) for p in frames):
        raise InputError("expected one finite (N >= 1, 3) point set per frame",
                         argument="frames_points")
    views = [path.viewpoint(n, len(frames)) for n in range(len(frames))]
    allp = np.concatenate(frames)
    mid_height = float((allp[:, 1].max() + allp[:, 1].min()) / 2.0)
    if path.follow:
        centres = [np.array([c[0], mid_height, c[2]]) for c in (p.mean(axis=0) for p in frames)]
    else:
        centre = _shot_centre(frames, views, allp)
        mid_height = float(centre[1])
        centres = [centre] * len(frames)
    half_w = half_h = 1e-6
    for points, centre, (azimuth, elevation, zoom) in zip(frames, centres, views, strict=True):
        offsets = (points - centre) @ _view_axes(azimuth, elevation)[:2].T
        half_w = max(half_w, float(np.abs(offsets[:, 0]).max()) * zoom)
        half_h = max(half_h, float(np.abs(offsets[:, 1]).max()) * zoom)
    metres_per_pixel = max(2.0 * half_w / width, 2.0 * half_h / height) / (1.0 - path.margin)
    fitted = replace(path, metres_per_pixel=float(metres_per_pixel), centre_height=mid_height)
    if path.follow:
        return fitted
    return replace(fitted, centre=tuple(float(v) for v in centres[0]))


def _shot_centre(frames: list[np.ndarray], views: list[tuple[float, float, float]],
                 allp: np.ndarray) -> np.ndarray:
    """(3,) float64: the look-at point of a locked camera over ``frames``.

    One viewpoint: the middle of the frames' projected extent (so the margin is even on
    every side). A moving viewpoint: the middle of the frames' world bounding box.
    """
    if len({(a, e) for a, e, _ in views}) > 1:
        return (allp.min(axis=0) + allp.max(axis=0)) / 2.0
    axes = _view_axes(views[0][0], views[0][1])
    projected = allp @ axes.T
    middle = (projected.min(axis=0) + projected.max(axis=0)) / 2.0
    return middle @ axes  # the axes are orthonormal: back to world coordinates
