"""Where the camera is in each frame: fixed, orbiting or keyframed, orthographic or perspective.

A :class:`CameraPath` names the viewpoint over a frame range; :func:`camera_for_frame` turns
it into each frame's :class:`~sheetanim.camera.Camera`. The character's pixel scale is kept
constant over the frames (strokes captured on the sheet keep their size): the path holds a
``metres_per_pixel``, given or fitted once to the character (:meth:`CameraPath.fitted`) with a
view-independent size, so turning and orbiting never zoom. By default the camera follows the
character horizontally (its centroid), at a fixed height.

The CLI form (``--camera``) is parsed by :func:`parse_camera_spec`::

    front | side | back | AZIMUTH | orbit | orbit:FROM:TO   each optionally @ELEVATION

e.g. ``side``, ``45``, ``orbit``, ``orbit:0:180@15``, ``front@20``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError

#: Named azimuths: 0 sees the front, 90 the character's left side (as on a model sheet's side
#: view, facing image-left), 180 the back.
NAMED_AZIMUTHS = {"front": 0.0, "side": 90.0, "back": 180.0, "left": 90.0, "right": -90.0}

KINDS = ("fixed", "orbit", "keyframed", "still")


@dataclass(frozen=True)
class CameraKey:
    """The viewpoint at one frame of a keyframed path.

    Parameters
    ----------
    frame : float
        Frame (0-based within the rendered range) the key holds at.
    azimuth_deg, elevation_deg : float
    zoom : float
        Pixel-scale factor (2: the character twice as big).
    """

    frame: float
    azimuth_deg: float
    elevation_deg: float = 0.0
    zoom: float = 1.0

    def __post_init__(self) -> None:
        values = (self.frame, self.azimuth_deg, self.elevation_deg, self.zoom)
        if not all(np.isfinite(v) for v in values) or not self.zoom > 0:
            raise InputError(f"expected finite key values and a positive zoom, got {values}",
                             argument="keys")
        if not -89.0 <= self.elevation_deg <= 89.0:
            raise InputError(f"expected an elevation in [-89, 89] degrees, got "
                             f"{self.elevation_deg}", argument="elevation_deg")


@dataclass(frozen=True)
class CameraPath:
    """A viewpoint over a sequence of frames.

    Parameters
    ----------
    kind : str
        ``'fixed'``, ``'orbit'`` (azimuth from ``azimuth_deg`` to ``azimuth_end_deg`` at constant
        speed over the frames), ``'keyframed'`` (``keys`` interpolated smoothly) or
        ``'still'`` (``still_camera`` as it is, e.g. a sheet view's registered one).
    azimuth_deg, elevation_deg : float
        Fixed viewpoint, or the orbit's start and its elevation.
    azimuth_end_deg : float
        Orbit's end azimuth (``azimuth_deg + 360`` is a full turn).
    keys : tuple of CameraKey
        Keyframed viewpoints, sorted by frame.
    projection : str
        ``'orthographic'`` or ``'perspective'``.
    yfov_deg : float
        Perspective field of view.
    metres_per_pixel : float, optional
        Fixed pixel scale at the character; when None, :func:`camera_for_frame` fits the
        points it is given (which zooms as they change: use :meth:`fitted`).
    centre_height : float, optional
        World height the image centre looks at; None: the points' mid-height.
    follow : bool
        Centre on the character's centroid horizontally in every frame; otherwise stay at
        ``centre`` (or the points' centroid when that is None).
    centre : (3,) tuple, optional
        Fixed look-at point for ``follow=False``.
    margin : float
        Free border when fitting the scale, fraction of the half-size.
    still_camera : Camera, optional
        The orthographic camera of every frame of a ``'still'`` path (its size is the
        frames' size; ``metres_per_pixel`` is its own).
    """

    kind: str = "fixed"
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0
    azimuth_end_deg: float = 360.0
    keys: tuple[CameraKey, ...] = ()
    projection: str = "orthographic"
    yfov_deg: float = 35.0
    metres_per_pixel: float | None = None
    centre_height: float | None = None
    follow: bool = True
    centre: tuple[float, float, float] | None = None
    margin: float = 0.08
    still_camera: Camera | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"expected a camera path kind among {KINDS}, got {self.kind!r}",
                             argument="kind")
        if self.projection not in ("orthographic", "perspective"):
            raise InputError(f"expected 'orthographic' or 'perspective', got "
                             f"{self.projection!r}", argument="projection")
        for name in ("azimuth_deg", "elevation_deg", "azimuth_end_deg"):
            if not np.isfinite(getattr(self, name)):
                raise InputError(f"expected a finite {name}", argument=name)
        if not -89.0 <= self.elevation_deg <= 89.0:
            raise InputError(f"expected an elevation in [-89, 89] degrees, got "
                             f"{self.elevation_deg}", argument="elevation_deg")
        if not 1.0 <= self.yfov_deg <= 150.0:
            raise InputError(f"expected a field of view in [1, 150] degrees, got "
                             f"{self.yfov_deg}", argument="yfov_deg")
        if self.metres_per_pixel is not None and not (np.isfinite(self.metres_per_pixel)
                                                      and self.metres_per_pixel > 0):
            raise InputError(f"expected a positive metres_per_pixel, got "
                             f"{self.metres_per_pixel}", argument="metres_per_pixel")
        if not 0 <= self.margin < 1:
            raise InputError(f"expected a margin in [0, 1), got {self.margin}",
                             argument="margin")
        if (self.kind == "still") != isinstance(self.still_camera, Camera) or (
                self.still_camera is not None and not self.still_camera.is_orthographic):
            raise InputError("a still camera path needs an orthographic Camera, no other "
                             "path has one", argument="still_camera")
        if self.still_camera is not None:
            # Its scale is the camera's own: strokes captured on the sheet keep their size.
            object.__setattr__(self, "metres_per_pixel",
                               2.0 * self.still_camera.ymag / self.still_camera.height)
        keys = tuple(sorted(self.keys, key=lambda k: k.frame))
        if self.kind == "keyframed":
            if not keys or not all(isinstance(k, CameraKey) for k in keys):
                raise InputError("a keyframed camera path needs CameraKey keys",
                                 argument="keys")
            if len({k.frame for k in keys}) != len(keys):
                raise InputError("expected one key per frame", argument="keys")
        object.__setattr__(self, "keys", keys)

    # ----------------------------------------------------------------- constructors

    @classmethod
    def fixed(cls, azimuth_deg: float = 0.0, elevation_deg: float = 0.0,
              **options) -> CameraPath:
        return cls("fixed", azimuth_deg, elevation_deg, **options)

    @classmethod
    def orbit(cls, start_deg: float = 0.0, end_deg: float = 360.0, elevation_deg: float = 0.0,
              **options) -> CameraPath:
        return cls("orbit", start_deg, elevation_deg, azimuth_end_deg=end_deg, **options)

    @classmethod
    def still(cls, camera: Camera) -> CameraPath:
        """Every frame seen through the orthographic ``camera`` as it is (no follow, no fit)."""
        return cls("still", still_camera=camera, follow=False)

    @classmethod
    def keyframed(cls, keys: Sequence[CameraKey], **options) -> CameraPath:
        return cls("keyframed", keys=tuple(keys), **options)

    def fitted(self, points: np.ndarray, height: int) -> CameraPath:
        """The path with its pixel scale (and centre height) fixed to fit ``points``.

        The fit is view-independent (the points' height and widest horizontal extent about
        their centroid), so every azimuth of an orbit shows the character at one size.

        Parameters
        ----------
        points : (N, 3) float64
            The character in a representative frame (e.g. the first frame's vertices).
        height : int
            Image height, pixels (the limiting side for an upright character).
        """
        p = _check_points(points)
        centre = p.mean(axis=0)
        vertical = p[:, 1].max() - p[:, 1].min()
        horizontal = 2.0 * np.linalg.norm((p - centre)[:, [0, 2]], axis=1).max()
        size = max(vertical, horizontal, 1e-6) / (1.0 - self.margin)
        mid = float((p[:, 1].max() + p[:, 1].min()) / 2.0)
        return replace(self, metres_per_pixel=float(size / height),
                       centre_height=mid if self.centre_height is None else self.centre_height)

    # ----------------------------------------------------------------- viewpoint

    def viewpoint(self, frame: float, frames_total: int) -> tuple[float, float, float]:
        """``(azimuth_deg, elevation_deg, zoom)`` at ``frame`` of ``frames_total``."""
        if self.kind in ("fixed", "still"):
            return self.azimuth_deg, self.elevation_deg, 1.0
        if self.kind == "orbit":
            t = frame / (frames_total - 1) if frames_total > 1 else 0.0
            az = self.azimuth_deg + t * (self.azimuth_end_deg - self.azimuth_deg)
            return float(az), self.elevation_deg, 1.0
        keys = self.keys
        if len(keys) == 1:
            return keys[0].azimuth_deg, keys[0].elevation_deg, keys[0].zoom
        times = np.array([k.frame for k in keys])
        # Unwrap azimuths so 350 -> 10 turns 20 degrees, not 340 back.
        az = np.degrees(np.unwrap(np.radians([k.azimuth_deg for k in keys])))
        values = np.column_stack([az, [k.elevation_deg for k in keys],
                                  np.log([k.zoom for k in keys])])
        # PCHIP: smooth through the keys without overshooting them (no swing past a key).
        at = float(np.clip(frame, times[0], times[-1]))
        from scipy.interpolate import PchipInterpolator  # 0.4 s to import: export workers

        a, e, z = PchipInterpolator(times, values, axis=0)(at)
        return float(a), float(e), float(np.exp(z))


def _check_points(points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
        raise InputError(f"expected finite (N >= 1, 3) points, got {p.shape}",
                         argument="character_points")
    return p


def camera_for_frame(path: CameraPath, frame: int, frames_total: int,
                     character_points: np.ndarray, width: int, height: int) -> Camera:
    """The camera of one frame.

    Parameters
    ----------
    path : CameraPath
    frame : int
        Frame within the rendered range, 0 .. frames_total - 1 (orbit and key timing).
    frames_total : int
    character_points : (N, 3) float64
        The character in this frame (vertices or joints): the camera follows their centroid.
    width, height : int
        Image size, pixels.

    Returns
    -------
    Camera
    """
    if not isinstance(path, CameraPath):
        raise InputError(f"expected a CameraPath, got {type(path).__name__}", argument="path")
    if int(frames_total) != frames_total or frames_total < 1:
        raise InputError(f"expected frames_total >= 1, got {frames_total}",
                         argument="frames_total")
    p = _check_points(character_points)
    if path.kind == "still":
        if (path.still_camera.width, path.still_camera.height) != (width, height):
            raise InputError(f"expected {path.still_camera.width}x{path.still_camera.height} "
                             f"frames for the still camera, got {width}x{height}",
                             argument="size")
        return path.still_camera
    if path.metres_per_pixel is None:
        path = path.fitted(p, height)
    azimuth, elevation, zoom = path.viewpoint(frame, int(frames_total))
    if path.follow or path.centre is None:
        centre = p.mean(axis=0)
    else:
        centre = np.asarray(path.centre, np.float64)
    if path.centre_height is not None:
        centre = np.array([centre[0], path.centre_height, centre[2]])
    half_height = path.metres_per_pixel * height / 2.0 / zoom
    # The camera sits outside everything: a depth range covering the points from any side.
    reach = float(np.linalg.norm(p - centre, axis=1).max())
    if path.projection == "orthographic":
        return Camera.orthographic_view(centre, half_height, azimuth, elevation, width, height,
                                        depth_range=4.0 * reach + 2.0)
    # Distance at which the centre plane has the path's pixel scale.
    distance = half_height / np.tan(np.radians(path.yfov_deg) / 2.0)
    distance = max(distance, 1.05 * reach + 0.1)
    return Camera.perspective_view(centre, distance, azimuth, elevation, width, height,
                                   yfov_deg=path.yfov_deg, znear=max(0.02, distance - reach
                                                                     - 0.5) * 0.5,
                                   zfar=distance + 2.0 * reach + 1.0)


def frame_cameras(path: CameraPath, frames: Sequence[int], width: int, height: int,
                  first_points: np.ndarray) -> Callable[[int, np.ndarray], Camera]:
    """The path as a per-frame camera callable.

    A ``camera(frame, vertices)`` callable for :func:`~sheetanim.render.iter_frame_geometry`.

    The pixel scale is fitted once to ``first_points`` (unless the path fixes it); a motion
    frame's position in ``frames`` drives the orbit or the keys.
    """
    order = {int(f): n for n, f in enumerate(frames)}
    if not order:
        raise InputError("expected at least one frame", argument="frames")
    fixed = path if path.metres_per_pixel is not None else path.fitted(first_points, height)

    def camera(frame: int, vertices: np.ndarray) -> Camera:
        return camera_for_frame(fixed, order.get(int(frame), 0), len(order), vertices, width,
                                height)

    return camera


def parse_camera_spec(text: str) -> CameraPath:
    """Parse ``--camera``: ``front|side|back|AZIMUTH|orbit|orbit:FROM:TO`` [``@ELEVATION``].

    Raises
    ------
    InputError
        Naming ``--camera`` and the accepted forms.
    """
    usage = ("expected front, side, back, an azimuth in degrees, orbit or orbit:FROM:TO, "
             "optionally followed by @ELEVATION (e.g. 'orbit:0:180@15')")
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"{usage}; got {text!r}", argument="--camera")
    body, at, elevation_text = text.strip().lower().partition("@")
    try:
        elevation = float(elevation_text) if at else 0.0
    except ValueError:
        raise InputError(f"{usage}; bad elevation {elevation_text!r}",
                         argument="--camera") from None
    if not (np.isfinite(elevation) and -89.0 <= elevation <= 89.0):
        raise InputError(f"expected an elevation in [-89, 89] degrees, got {elevation_text!r}",
                         argument="--camera")
    if body in NAMED_AZIMUTHS:
        return CameraPath.fixed(NAMED_AZIMUTHS[body], elevation)
    if body == "orbit" or body.startswith("orbit:"):
        parts = body.split(":")[1:]
        if parts and len(parts) != 2:
            raise InputError(f"{usage}; got {text!r}", argument="--camera")
        try:
            start, end = (float(v) for v in parts) if parts else (0.0, 360.0)
        except ValueError:
            raise InputError(f"{usage}; got {text!r}", argument="--camera") from None
        if not (np.isfinite(start) and np.isfinite(end)):
            raise InputError(f"{usage}; got {text!r}", argument="--camera")
        return CameraPath.orbit(start, end, elevation)
    try:
        azimuth = float(body)
    except ValueError:
        raise InputError(f"{usage}; got {text!r}", argument="--camera") from None
    if not np.isfinite(azimuth):
        raise InputError(f"{usage}; got {text!r}", argument="--camera")
    return CameraPath.fixed(azimuth, elevation)
