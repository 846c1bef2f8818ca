"""Cameras as JSON objects (serialisation only), as project files store them.

A camera is ``{"pose": [[4 x 4]], "width", "height", "znear", "zfar"}`` plus its optics:
``"xmag", "ymag"`` (orthographic) or ``"yfov"`` (perspective, radians). The registration's
view poses and the skeleton edits in ``project.json`` both store cameras this way.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError


def camera_record(camera: Camera) -> dict[str, Any]:
    """``camera`` as its JSON object; the pose rounded to 1e-12."""
    record = {"pose": camera.pose.round(12).tolist(), "width": camera.width,
              "height": camera.height, "znear": camera.znear, "zfar": camera.zfar}
    if camera.is_orthographic:
        record.update(xmag=camera.xmag, ymag=camera.ymag)
    else:
        record["yfov"] = camera.yfov
    return record


def camera_from_record(record: Any, where: str = "camera") -> Camera:
    """Inverse of :func:`camera_record`; InputError naming ``where`` when malformed."""
    if not isinstance(record, Mapping):
        raise InputError(f"{where}: expected a camera object {{pose, width, height, znear, "
                         f"zfar, xmag and ymag or yfov}}", argument=where)
    try:
        optics = ({"yfov": float(record["yfov"])} if "yfov" in record else
                  {"xmag": float(record["xmag"]), "ymag": float(record["ymag"])})
        return Camera(np.array(record["pose"], dtype=np.float64), int(record["width"]),
                      int(record["height"]), float(record["znear"]), float(record["zfar"]),
                      **optics)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise InputError(f"{where}: {exc.message}", argument=where) from exc
        raise InputError(f"{where}: expected a camera record ({exc})", argument=where) from exc
