"""A model sheet read from its image files: what a new project starts from.

``sheetanim init`` and the application's New Project both trace the views here, read the
joints file, place the joints it leaves out and check them; reading a project's source images
back (each file once, for the views drawn on it) is here too.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from sheetanim.errors import InputError
from sheetanim.frozen_array import frozen_array
from sheetanim.io.sheet_image import read_sheet_image
from sheetanim.sheet._joint_placement import place_joints, validate_joints
from sheetanim.sheet._tracing import trace_views
from sheetanim.sheet._views import SheetView, ViewJoints

Box = tuple[int, int, int, int]


@dataclass(frozen=True, eq=False)
class TracedSheet:
    """The views traced from a model sheet's images and the joints placed on them.

    Parameters
    ----------
    views : mapping of str to SheetView
        Keyed by view name (``'front'``, optionally ``'side'``).
    joints : mapping of str to ViewJoints
        Every canonical joint of each view: the joints file's where it gives them, placed
        from the view's mask for the rest.
    source_images : mapping of str to str
        Image file each view was traced from, keyed by view name.
    warnings : tuple of str
        What :func:`~sheetanim.sheet.validate_joints` found, each prefixed by its view.
    """

    views: Mapping[str, SheetView]
    joints: Mapping[str, ViewJoints]
    source_images: Mapping[str, str]
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class SourceImage:
    """One image file of a model sheet and the views drawn on it.

    Parameters
    ----------
    path : str
        The file, resolved.
    pixels : (H, W, 4) uint8
        RGBA, as :func:`sheetanim.io.sheet_image.read_sheet_image` reads it (read-only).
    views : tuple of str
        Names of the views it holds, in view order.
    """

    path: str
    pixels: np.ndarray
    views: tuple[str, ...]

    def __post_init__(self) -> None:
        # Read for this image and handed over: made read-only, not copied.
        object.__setattr__(self, "pixels", frozen_array(self.pixels, np.uint8, copy=False))


def trace_sheet_images(front: str | os.PathLike, side: str | os.PathLike | None = None, *,
                       joints: str | os.PathLike | None = None,
                       boxes: Mapping[str, Box] | None = None) -> TracedSheet:
    """Trace a model sheet's views, read its joints file and place the joints it lacks.

    Parameters
    ----------
    front : path
        PNG/JPEG with the front view, and the side view to its right when ``side`` is None
        (one figure found: a front view alone).
    side : path, optional
        PNG/JPEG with the side view, when it is a separate image.
    joints : path, optional
        Joints per view (see :func:`sheetanim.io.joints_file.read_joints_file`); joints it
        leaves out are placed automatically.
    boxes : mapping of str to (4,) int, optional
        ``(x0, y0, x1, y1)`` per view in its image, pixels (x1, y1 exclusive), instead of the
        automatic split.

    Returns
    -------
    TracedSheet

    Raises
    ------
    InputError
        An image that cannot be read or traced, a side box without a front box on one image,
        a joints file that is malformed or names a view the sheet does not have, or joints
        outside their image.
    """
    boxes = dict(boxes or {})
    if side is not None:
        views: dict[str, SheetView] = {}
        for name, path in (("front", front), ("side", side)):
            box = {name: boxes[name]} if name in boxes else None
            views.update(trace_views(read_sheet_image(path), boxes=box, views=(name,),
                                     source=str(path)))
        sources = {"front": str(front), "side": str(side)}
    else:
        if "side" in boxes and "front" not in boxes:
            raise InputError("expected a box for the front view too when the side view is "
                             "boxed on the same image", argument="boxes")
        views = trace_views(read_sheet_image(front), boxes=boxes or None,
                            views=tuple(boxes) or None, source=str(front))
        sources = {name: str(front) for name in views}
    placed, warnings = _placed_joints(views, joints)
    return TracedSheet(MappingProxyType(views), MappingProxyType(placed),
                       MappingProxyType(sources), tuple(warnings))


def _placed_joints(views: Mapping[str, SheetView], path: str | os.PathLike | None
                   ) -> tuple[dict[str, ViewJoints], list[str]]:
    """Joints per view (the file's, placed from the mask for the rest) and their warnings."""
    given: dict[str, ViewJoints] = {}
    if path is not None:
        # io.joints_file reads into this package's types, so it imports sheet: imported here
        # to keep the two modules out of an import cycle.
        from sheetanim.io.joints_file import read_joints_file

        given = read_joints_file(path)
        extra = sorted(set(given) - set(views))
        if extra:
            raise InputError(f"has joints for the {', '.join(extra)} view, which the sheet does "
                             f"not have (views: {', '.join(views)})", path=path)
    placed, warnings = {}, []
    # The front first: a side view takes the heights of joints it is unsure of from it.
    for name in sorted(views, key=lambda n: n != "front"):
        view = views[name]
        placed[name] = place_joints(view, known=given.get(name), front=placed.get("front"))
        warnings += [f"{name} view: {w}" for w in validate_joints(placed[name], view)]
    return placed, warnings


def read_source_images(views: Mapping[str, SheetView],
                       source_images: Mapping[str, str] | None = None
                       ) -> tuple[SourceImage, ...]:
    """Read the images a sheet's views were traced from, each file once.

    Parameters
    ----------
    views : mapping of str to SheetView
    source_images : mapping of str to str, optional
        Image file per view name (a project's); a view it leaves out is read from its own
        :attr:`~sheetanim.sheet.SheetView.source`.

    Returns
    -------
    tuple of SourceImage
        In the order of the views first drawn on them.

    Raises
    ------
    InputError
        A view with no source image, or an image that cannot be read.
    """
    by_path: dict[str, list[str]] = {}
    for name, view in views.items():
        path = (source_images or {}).get(name) or view.source
        if path is None:
            raise InputError(f"the {name} view has no source image", argument="source_images")
        by_path.setdefault(str(Path(path).resolve()), []).append(name)
    return tuple(SourceImage(path, read_sheet_image(path), tuple(names))
                 for path, names in by_path.items())
