"""Pinhole and orthographic cameras that say where world points land in a rendered frame.

Conventions follow OpenGL: a camera's pose maps camera coordinates to world coordinates and
the camera looks down its own -Z axis with +Y up. Pixel coordinates put the origin at the
top-left corner of the top-left pixel, x to the right and y down, so pixel ``(col, row)``
covers ``[col, col + 1) x [row, row + 1)`` and its centre is ``(col + 0.5, row + 0.5)``;
:mod:`sheetanim.render._renderer` rasterises with exactly this mapping, so :meth:`Camera.project`
and
:meth:`Camera.view_depth` agree with its buffers.

Viewpoints are named the way an animator names model-sheet views of the canonical character
(Y up, facing +Z, its left at +X): azimuth 0 looks at the front (from +Z toward -Z), azimuth
90 looks at the character's left side (from +X), elevation lifts the camera above the
character and tilts it down.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array


def _look_at_pose(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Camera-to-world matrix for a camera at ``eye`` looking at ``target``."""
    back = eye - target
    back = back / np.linalg.norm(back)
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-9:  # looking straight up or down: any horizontal right works
        right = np.cross(np.array([0.0, 0.0, 1.0]), back)
    right = right / np.linalg.norm(right)
    true_up = np.cross(back, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, true_up, back, eye
    return pose


def view_direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """(3,) float64: unit vector from the target toward a camera at this azimuth/elevation."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.sin(az) * np.cos(el), np.sin(el), np.cos(az) * np.cos(el)])


def _check_size(width: int, height: int) -> tuple[int, int]:
    for name, value in (("width", width), ("height", height)):
        if int(value) != value or not 1 <= value <= 16384:
            raise InputError(f"expected a whole number of pixels in 1..16384, got {value!r}",
                             argument=name)
    return int(width), int(height)


def _check_points(points: np.ndarray, argument: str = "points") -> np.ndarray:
    return array_of_shape(points, ("N", 3), argument, finite=True, what="points")


@dataclass(frozen=True, eq=False)
class Camera:
    """A camera for one rendered image size.

    Parameters
    ----------
    pose : (4, 4) float64
        Camera-to-world rigid transform (OpenGL: the camera looks down its -Z, +Y is up).
    width, height : int
        Image size in pixels.
    znear, zfar : float
        Clipping distances along the view axis, metres, ``0 < znear < zfar`` (orthographic
        cameras may use ``znear <= 0``).
    xmag, ymag : float, optional
        Orthographic half-width and half-height of the view volume, metres.
    yfov : float, optional
        Perspective vertical field of view, radians. Exactly one of ``yfov`` and
        ``xmag``/``ymag`` is given.
    """

    pose: np.ndarray
    width: int
    height: int
    znear: float
    zfar: float
    xmag: float | None = None
    ymag: float | None = None
    yfov: float | None = None

    def __post_init__(self) -> None:
        pose = array_of_shape(frozen_array(self.pose), (4, 4), "pose", finite=True,
                              what="matrix")
        rot = pose[:3, :3]
        if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
            raise InputError("expected a rigid transform (rotation + translation)",
                             argument="pose")
        width, height = _check_size(self.width, self.height)
        ortho = self.xmag is not None or self.ymag is not None
        if ortho == (self.yfov is not None):
            raise InputError("give either xmag and ymag (orthographic) or yfov (perspective)",
                             argument="yfov")
        if ortho:
            if self.xmag is None or self.ymag is None or not (self.xmag > 0 and self.ymag > 0):
                raise InputError("expected positive xmag and ymag", argument="xmag/ymag")
        elif not 0 < self.yfov < np.pi:
            raise InputError(f"expected a field of view in (0, pi) radians, got {self.yfov}",
                             argument="yfov")
        if not (np.isfinite(self.znear) and np.isfinite(self.zfar) and self.zfar > self.znear
                and (ortho or self.znear > 0)):
            raise InputError(f"expected 0 < znear < zfar (finite), got {self.znear}, {self.zfar}",
                             argument="znear/zfar")
        object.__setattr__(self, "pose", pose)
        object.__setattr__(self, "width", width)
        object.__setattr__(self, "height", height)

    # ----------------------------------------------------------------- constructors

    @classmethod
    def orthographic_view(cls, center: np.ndarray, extent: float, azimuth_deg: float = 0.0,
                          elevation_deg: float = 0.0, width: int = 512, height: int = 512,
                          depth_range: float = 10.0) -> Camera:
        """An orthographic camera looking at ``center`` from a named viewpoint.

        Parameters
        ----------
        center : (3,) float64
            World point that lands in the middle of the image.
        extent : float
            Half the height of the view in metres; the half-width follows the aspect ratio.
        azimuth_deg, elevation_deg : float
            Viewpoint: azimuth 0 sees the character's front, 90 its left side (+X).
        width, height : int
        depth_range : float
            The camera sits ``depth_range / 2`` from ``center``; everything within that
            distance of ``center`` along the view axis is kept.
        """
        center = array_of_shape(center, (3,), "center", finite=True, what="point")
        if not extent > 0:
            raise InputError(f"expected a positive half-height, got {extent}", argument="extent")
        width, height = _check_size(width, height)
        half = depth_range / 2.0
        eye = center + half * view_direction(azimuth_deg, elevation_deg)
        pose = _look_at_pose(eye, center, np.array([0.0, 1.0, 0.0]))
        return cls(pose, width, height, znear=0.0, zfar=2.0 * half,
                   xmag=float(extent) * width / height, ymag=float(extent))

    @classmethod
    def perspective_view(cls, center: np.ndarray, distance: float, azimuth_deg: float = 0.0,
                         elevation_deg: float = 0.0, width: int = 512, height: int = 512,
                         yfov_deg: float = 40.0, znear: float = 0.05,
                         zfar: float = 100.0) -> Camera:
        """A perspective camera ``distance`` metres from ``center``, looking at it.

        Parameters
        ----------
        center : (3,) float64
        distance : float
        azimuth_deg, elevation_deg : float
            Viewpoint as in :meth:`orthographic_view`.
        width, height : int
        yfov_deg : float
            Vertical field of view, degrees.
        znear, zfar : float
        """
        center = array_of_shape(center, (3,), "center", finite=True, what="point")
        if not distance > znear:
            raise InputError(f"expected a distance beyond znear={znear}, got {distance}",
                             argument="distance")
        eye = center + distance * view_direction(azimuth_deg, elevation_deg)
        pose = _look_at_pose(eye, center, np.array([0.0, 1.0, 0.0]))
        return cls(pose, width, height, znear=znear, zfar=zfar, yfov=np.radians(yfov_deg))

    @classmethod
    def framing(cls, points: np.ndarray, azimuth_deg: float = 0.0, elevation_deg: float = 0.0,
                width: int = 512, height: int = 512, margin: float = 0.05,
                yfov_deg: float | None = None) -> Camera:
        """A camera from the named viewpoint that fits every point in the image.

        Parameters
        ----------
        points : (N, 3) float64
            World points to frame (e.g. posed mesh vertices).
        azimuth_deg, elevation_deg : float
        width, height : int
        margin : float
            Free border as a fraction of the image half-size on each side.
        yfov_deg : float, optional
            Perspective field of view in degrees; orthographic when omitted.
        """
        p = _check_points(points)
        if len(p) == 0:
            raise InputError("expected at least one point", argument="points")
        if not 0 <= margin < 1:
            raise InputError(f"expected a margin in [0, 1), got {margin}", argument="margin")
        width, height = _check_size(width, height)
        aspect = width / height
        rot = _look_at_pose(view_direction(azimuth_deg, elevation_deg), np.zeros(3),
                            np.array([0.0, 1.0, 0.0]))[:3, :3]
        local = p @ rot  # points in camera axes (right, up, back)
        lo, hi = local.min(axis=0), local.max(axis=0)
        mid = (lo + hi) / 2.0
        half = np.maximum((hi - lo) / 2.0, 1e-6)
        scale = 1.0 / (1.0 - margin)
        if yfov_deg is None:
            ymag = max(half[1], half[0] / aspect) * scale
            depth = hi[2] - lo[2]
            eye_local = np.array([mid[0], mid[1], hi[2] + 1.0 + 0.5 * depth])
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rot, rot @ eye_local
            return cls(pose, width, height, znear=0.5, zfar=2.0 + 2.0 * depth,
                       xmag=ymag * aspect, ymag=ymag)
        tan_y = np.tan(np.radians(yfov_deg) / 2.0) / scale
        tan_x = tan_y * aspect
        # Back the eye off along +Z (camera axes) until every point is inside both frustum
        # slopes: d >= z + |x - cx| / tan_x and d >= z + |y - cy| / tan_y.
        need = np.maximum(np.abs(local[:, 0] - mid[0]) / tan_x,
                          np.abs(local[:, 1] - mid[1]) / tan_y) + local[:, 2]
        eye_z = max(float(need.max()), float(hi[2]) + 1e-3)
        nearest = eye_z - hi[2]
        farthest = eye_z - lo[2]
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rot, rot @ np.array([mid[0], mid[1], eye_z])
        return cls(pose, width, height, znear=max(0.5 * nearest, 1e-3),
                   zfar=2.0 * farthest + 1.0, yfov=np.radians(yfov_deg))

    # ----------------------------------------------------------------- matrices

    @property
    def is_orthographic(self) -> bool:
        """Whether the camera is orthographic (else perspective)."""
        return self.yfov is None

    @cached_property
    def world_to_camera(self) -> np.ndarray:
        """(4, 4) float64: inverse of :attr:`pose`."""
        inv = np.eye(4)
        rot = self.pose[:3, :3]
        inv[:3, :3] = rot.T
        inv[:3, 3] = -rot.T @ self.pose[:3, 3]
        return inv

    @cached_property
    def projection(self) -> np.ndarray:
        """(4, 4) float64: OpenGL projection from camera coordinates to clip space."""
        n, f = self.znear, self.zfar
        out = np.zeros((4, 4))
        if self.is_orthographic:
            out[0, 0], out[1, 1] = 1.0 / self.xmag, 1.0 / self.ymag
            out[2, 2], out[2, 3] = 2.0 / (n - f), (f + n) / (n - f)
            out[3, 3] = 1.0
        else:
            t = 1.0 / np.tan(self.yfov / 2.0)
            out[0, 0], out[1, 1] = t * self.height / self.width, t
            out[2, 2], out[2, 3] = (f + n) / (n - f), 2.0 * f * n / (n - f)
            out[3, 2] = -1.0
        return out

    @cached_property
    def world_to_clip(self) -> np.ndarray:
        """(4, 4) float64: projection @ world_to_camera."""
        return self.projection @ self.world_to_camera

    # ----------------------------------------------------------------- projection

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates of world points.

        Parameters
        ----------
        points : (N, 3) float64

        Returns
        -------
        (N, 2) float64
            ``(x, y)``: x right, y down, origin at the top-left corner of the image. Points
            behind a perspective camera get non-finite or meaningless coordinates.
        """
        p = _check_points(points)
        clip = p @ self.world_to_clip[:, :3].T + self.world_to_clip[:, 3]
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.column_stack([(ndc[:, 0] + 1.0) * 0.5 * self.width,
                                (1.0 - ndc[:, 1]) * 0.5 * self.height])

    def view_depth(self, points: np.ndarray) -> np.ndarray:
        """(N,) float64: distance of each point in front of the camera along its view axis.

        This is the quantity the renderer's depth buffer stores (``-z`` in camera
        coordinates), for both projections.
        """
        p = _check_points(points)
        m = self.world_to_camera
        return -(p @ m[2, :3] + m[2, 3])

    def with_size(self, width: int, height: int) -> Camera:
        """The same view at another image size (the vertical extent is kept)."""
        width, height = _check_size(width, height)
        if self.is_orthographic:
            return Camera(self.pose, width, height, self.znear, self.zfar,
                          xmag=self.ymag * width / height, ymag=self.ymag)
        return Camera(self.pose, width, height, self.znear, self.zfar, yfov=self.yfov)

    def cropped(self, box) -> Camera:
        """The pixels ``(x0, y0, x1, y1)`` of this orthographic view as an image of their own.

        Same pose axes and pixel scale, the view volume narrowed to the box: a point's pixel
        in the result is its pixel here minus ``(x0, y0)`` (a sheet view's box, so a frame
        lies over the drawn view pixel for pixel).

        Parameters
        ----------
        box : (4,) int
            ``x1``/``y1`` exclusive; may reach outside the image.
        """
        if not self.is_orthographic:
            raise InputError("expected an orthographic camera to crop", argument="camera")
        try:
            x0, y0, x1, y1 = (int(v) for v in box)
        except (TypeError, ValueError) as exc:
            raise InputError(f"expected a box (x0, y0, x1, y1), got {box!r}",
                             argument="box") from exc
        width, height = _check_size(x1 - x0, y1 - y0)
        per_px = np.array([2.0 * self.xmag / self.width, 2.0 * self.ymag / self.height])
        # Image x runs along the camera's +X, image y down its -Y.
        shift = np.array([(x0 + x1) / 2.0 - self.width / 2.0,
                          (y0 + y1) / 2.0 - self.height / 2.0]) * per_px
        pose = self.pose.copy()
        pose[:3, 3] += self.pose[:3, 0] * shift[0] - self.pose[:3, 1] * shift[1]
        return Camera(pose, width, height, self.znear, self.zfar,
                      xmag=width * per_px[0] / 2.0, ymag=height * per_px[1] / 2.0)
