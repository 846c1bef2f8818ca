"""An :class:`~sheetanim.animation.AnimationJob` from a registered project and a motion.

Strokes are the project's own (``project.layers.strokes['front']``, drawn over the front view
in the sheet's pixels) when there are any, else a bundled style
(:mod:`sheetanim.strokes._styles`) laid on the front view's contour. Either is captured at the
sheet's scale and then moved to the frames' pixel scale (:func:`~sheetanim.animation._frames.
scaled_style`): the camera path fixes metres per pixel, so a stroke keeps its size relative to
the body. Colours come from the sheet's own fills, projected onto the mesh as its texture;
details from ``project.layers.details`` (strokes per view) and any given here, the drawing's
own lines inside the figure (eyes, collar, stripes: :func:`~sheetanim.appearance.
interior_lines` of every view, bound by :func:`~sheetanim.appearance.bind_drawn_lines`; the
detail strokes of the project's own strokes instead when it has some), plus the details drawn
over generated frames (``project.layers.frame_drawings``, already bound to the mesh);
the strokes redrawn over generated frames go to the job as its ``redraws``
(:mod:`sheetanim.animation._redraws`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import replace

import numpy as np

from sheetanim.animation._frames import AnimationJob, scaled_style
from sheetanim.animation._setup_cache import cached, fingerprint
from sheetanim.appearance import (
    BoundDetails,
    FrameDrawings,
    bind_details,
    bind_drawn_lines,
    fill_image,
    interior_lines,
    join_details,
    project_texture,
)
from sheetanim.errors import InputError
from sheetanim.motion import Motion
from sheetanim.project import Project
from sheetanim.registration import ViewPose, pose_from_record
from sheetanim.render import CameraPath, FrameRenderer, fit_frame_range, skin
from sheetanim.sheet import read_source_images
from sheetanim.strokes import (
    DEFAULT_SPACING_PX,
    STYLE_NAMES,
    SmoothingOptions,
    Stroke,
    StrokeStyle,
    bundled_style,
    capture_strokes,
    coverage,
)

DEFAULT_STYLE = "long"
#: Without strokes of its own, a project draws with the sheet's line art when its outline
#: strokes run along at least this share of the front view's outline (within 3 px), else
#: with DEFAULT_STYLE (a sheet of flat colours without outlines, a faint or broken outline).
SHEET_LINES_COVERAGE = 0.65
DEFAULT_SMOOTHING = SmoothingOptions()
#: Most contour samples a style is captured at: on a large sheet the synthesis spacing grows
#: (the outline's length over this many), so a frame's stroke synthesis costs what the figure
#: asks, not what the sheet's resolution does (at DEFAULT_SPACING_PX a 2000 px sheet's outline
#: had twice the samples of a 1000 px one, and the synthesis about four times the work). The
#: bundled example's front outline has 777 samples at DEFAULT_SPACING_PX: it is unchanged.
MAX_CONTOUR_SAMPLES = 800
#: Camera framings of a render (:func:`job_from_project`'s ``framing``, ``--framing``).
FRAMINGS = ("shot", "follow")


def registered_poses(project: Project) -> dict[str, ViewPose]:
    """Each view's stored pose; InputError telling to register when the project is not."""
    if project.registration is None or project.registered_mesh is None:
        raise InputError(f"project {project.name!r} is not registered yet: run "
                         f"`sheetanim register {project.name}.sheetanim` first",
                         argument="project")
    records = project.registration.get("poses") or {}
    return {name: pose_from_record(name, record, project.registered_mesh)
            for name, record in records.items() if name in project.views}


def view_images(project: Project) -> dict[str, np.ndarray]:
    """Each view's own source image, RGBA, every file read once.

    Views without a source image are left out (an empty dict for a project with none).
    """
    views = {name: view for name, view in project.views.items()
             if project.source_images.get(name) or view.source}
    return {name: image.pixels for image in read_source_images(views, project.source_images)
            for name in image.views}


def sheet_style(project: Project, style: str | None = None,
                sheet_image: np.ndarray | None = None) -> StrokeStyle:
    """The strokes to draw frames with, captured on the front view at the sheet's scale.

    The project's own front-view strokes when ``style`` is None or ``'drawn'`` and it has
    some; else, for None or ``'drawn'``, the sheet's own lines (the ``line_art`` style) when
    ``sheet_image`` is given and they outline the figure (:data:`SHEET_LINES_COVERAGE`);
    else the bundled style ``style`` (default :data:`DEFAULT_STYLE`).
    """
    contour = project.views["front"].contour
    spacing = style_spacing(contour)
    own = project.layers.strokes.get("front")
    if own and style in (None, "drawn"):
        return capture_strokes(own, contour, spacing=spacing)
    if style in (None, "drawn") and sheet_image is not None:
        # No strokes drawn over the sheet: the sheet's own lines are the animator's strokes
        # (a scanned drawing animates in its own pen), where they outline the figure.
        lines = bundled_style("line_art", contour, image=sheet_image, spacing=spacing)
        loop = np.vstack([lines.contour, lines.contour[:1]])
        if coverage([c.stroke for c in lines.strokes], [loop],
                    tolerance_px=3.0) >= SHEET_LINES_COVERAGE:
            return lines
    name = DEFAULT_STYLE if style in (None, "drawn") else style
    if name not in STYLE_NAMES:
        raise InputError(f"expected a style among {', '.join(STYLE_NAMES)}, got {name!r}",
                         argument="--style")
    return bundled_style(name, contour, image=sheet_image, spacing=spacing)


def style_spacing(contour: np.ndarray) -> float:
    """Contour sample spacing to capture a style at, sheet pixels.

    :data:`~sheetanim.strokes.DEFAULT_SPACING_PX`, or the closed ``contour``'s ((m, 2)
    float64) length over :data:`MAX_CONTOUR_SAMPLES` where that is longer.
    """
    points = np.asarray(contour, np.float64)
    length = float(np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0),
                                  axis=1).sum())
    return max(DEFAULT_SPACING_PX, length / MAX_CONTOUR_SAMPLES)


def job_from_project(project: Project, motion: Motion, *, size: tuple[int, int],
                     frames: tuple[int, int] | None = None,
                     camera: CameraPath | None = None, style: str | None = None,
                     smoothing: SmoothingOptions | None = DEFAULT_SMOOTHING,
                     sheet_image: np.ndarray | Mapping[str, np.ndarray] | None = None,
                     colour: bool = True,
                     details: Sequence[tuple[str, Sequence[Stroke]]] = (),
                     lines: bool = True, renderer: FrameRenderer,
                     chunk_frames: int | None = None,
                     framing: str = "shot") -> AnimationJob:
    """Everything a render of ``motion`` needs, from a registered project.

    Parameters
    ----------
    project : Project
        Registered (else InputError naming ``sheetanim register``).
    motion : Motion
        On the registered mesh's skeleton.
    size : (2,) int
        Frame (width, height), pixels.
    frames : (2,) int, optional
        ``[start, stop)``, default the whole motion.
    camera : CameraPath, optional
        Default front view; its pixel scale (and centre) fitted to every frame of the range
        when not fixed (:func:`~sheetanim.render.fit_frame_range`).
    framing : str
        ``'shot'``: one look-at point for the range, the character moving within the frame
        (a locked camera); ``'follow'``: the camera follows the character horizontally.
        Either way no frame of the range leaves the picture.
    style : str, optional
        Bundled style name, or None / ``'drawn'`` for the project's own strokes.
    smoothing : SmoothingOptions or None
    sheet_image : (H, W, 3|4) uint8 or mapping of view name to it, optional
        The image the views were traced from, or each view's own (:func:`view_images`: a
        front and a side drawn on two images, of any sizes): each view's colours come from
        its image's fills (and the ``line_art`` style from the front's lines). Without it, no
        colour layer.
    colour : bool
        Make the colour layer (needs ``sheet_image``).
    details : sequence of (view, strokes)
        Extra detail strokes drawn over a sheet view, in its source pixels.
    lines : bool
        Draw synthesized strokes; False draws the plain bone curves.
    renderer : FrameRenderer
    chunk_frames : int, optional
        Default: :func:`sheetanim.animation._frames.automatic_chunk_frames` of the range.
    """
    poses = registered_poses(project)
    mesh = project.registered_mesh
    if len(motion.skeleton) != len(mesh.skeleton):
        raise InputError("expected a motion on the registered mesh's skeleton",
                         argument="motion")
    start, stop = (0, motion.frames) if frames is None else frames
    if not 0 <= start < stop <= motion.frames:
        raise InputError(f"expected frames within 0:{motion.frames}, got {start}:{stop}",
                         argument="--frames")
    width, height = size
    path = camera or CameraPath.fixed(0.0)
    if framing not in FRAMINGS:
        raise InputError(f"expected a framing among {', '.join(FRAMINGS)}, got {framing!r}",
                         argument="--framing")
    if path.metres_per_pixel is None:
        path = cached(fingerprint("camera fit", mesh, motion.rotations[start:stop],
                                  motion.root_positions[start:stop], path, framing, width,
                                  height),
                      lambda: fit_frame_range(replace(path, follow=framing == "follow"),
                                              _posed_frames(mesh, motion, start, stop), width,
                                              height))
    front = poses.get("front")
    if front is None:
        raise InputError("expected a registered front view", argument="project")
    sheet_metres_per_px = 2.0 * front.camera.ymag / front.camera.height
    factor = sheet_metres_per_px / path.metres_per_pixel
    images = sheet_image if isinstance(sheet_image, Mapping) else (
        {} if sheet_image is None else dict.fromkeys(project.views, sheet_image))
    # What the sheet alone decides is kept between renders (seconds on a large sheet).
    style_at_sheet, texture, bound = cached(
        fingerprint("sheet set-up", project, images, style, colour, list(details), lines),
        lambda: _sheet_setup(project, poses, images, style=style, colour=colour,
                             details=details, lines=lines, renderer=renderer))
    job_style = scaled_style(style_at_sheet, factor) if style_at_sheet is not None else None
    drawings = project.layers.frame_drawings
    return AnimationJob(mesh, motion, path, (int(width), int(height)), (int(start), int(stop)),
                        style=job_style, smoothing=smoothing, texture=texture, details=bound,
                        redraws=FrameDrawings(drawings.redraws) if drawings.redraws else None,
                        chunk_frames=chunk_frames)


def _sheet_setup(project: Project, poses: dict[str, ViewPose],
                 images: Mapping[str, np.ndarray], *, style: str | None, colour: bool,
                 details: Sequence[tuple[str, Sequence[Stroke]]], lines: bool,
                 renderer: FrameRenderer):
    """What a render takes from the sheet alone, whatever the motion, camera and size.

    :func:`job_from_project`'s parameters; returns ``(style_at_sheet, texture, bound)``:
    the strokes captured at the sheet's scale (or None), the surface texture (or None) and
    the bound details (or None).
    """
    mesh = project.registered_mesh
    style_at_sheet = sheet_style(project, style, images.get("front")) if lines else None
    texture = None
    # The drawing itself on the surface, sampled per pixel (no per-vertex blur), each view
    # from its own image.
    fills = {name: fill_image(images[name], view) for name, view in project.views.items()
             if name in poses and name in images} if colour else {}
    if fills:
        texture = project_texture(mesh, poses, fills, project.views, renderer)
    detail_sets = list(project.layers.details.items()) + list(details)
    own_strokes = bool(project.layers.strokes.get("front"))
    if own_strokes and style_at_sheet is not None and style_at_sheet.details:
        detail_sets.append(("front", list(style_at_sheet.details)))
    drawings = project.layers.frame_drawings
    for item in drawings.redraws + drawings.details:
        if len(item.bound) and item.bound.faces.max() >= len(mesh.faces):
            raise InputError(f"strokes drawn on frame {item.frame + 1} are bound to another "
                             f"mesh than the registered one", argument="project")
    carried = [d.bound for d in drawings.details]
    if not own_strokes and images:
        # The drawing's own lines inside the figure (eyes, collar, stripes), every view's,
        # each stretch of surface from the view that sees it most squarely.
        drawn = bind_drawn_lines({name: interior_lines(images[name], project.views[name])
                                  for name in poses if name in images}, poses, mesh, renderer)
        carried += [drawn] if drawn is not None else []
    bound = _bind_all(detail_sets, poses, mesh, renderer, carried)
    return style_at_sheet, texture, bound


def _posed_frames(mesh, motion: Motion, start: int, stop: int,
                  batch: int = 32) -> Iterator[np.ndarray]:
    """Each frame's skinned (V, 3) vertices, ``batch`` frames skinned at once.

    Six times faster a frame than skinning them one by one.
    """
    for a in range(start, stop, batch):
        b = min(a + batch, stop)
        yield from skin(mesh, motion.rotations[a:b], motion.root_positions[a:b])


def _bind_all(detail_sets, poses, mesh, renderer,
              bound_already: Sequence[BoundDetails] = ()) -> BoundDetails | None:
    """All detail strokes bound to the mesh as one BoundDetails.

    (None when there are none): those drawn on sheet views, bound here, and ``bound_already`` (drawn
    on frames).
    """
    bound = []
    for view, strokes in detail_sets:
        if not strokes:
            continue
        if view not in poses:
            raise InputError(f"details drawn on the {view!r} view, which is not registered",
                             argument="details")
        bound.append(bind_details(list(strokes), view, poses[view], mesh, renderer))
    return join_details(bound + list(bound_already))
