"""Synthetic hand-drawn model sheets with exact ground truth (issue 3, part 7).

:func:`generate_model_sheet` builds a :class:`CharacterDesign`'s 3D body from the template
(``reshape`` to its :class:`BodyShape`), poses it for the front and the side view, renders both
with orthographic cameras into one sheet image (front on the left, side on the right, feet on a
common ground line, one pixel scale) and inks it like an animator's model sheet: wobbly
overlapping pressure strokes along the outline and the occluding contours, thinner lines along
colour seams, flat colour fills that register loosely with the lines, on off-white paper.

Because the sheet is drawn from a known mesh, it carries its own ground truth: the silhouette
mask of each view, every canonical joint projected into sheet pixels, the true cameras and
poses, and the rest-pose mesh. Tests and benchmarks register against these.

Side view: ``side_facing='left'`` (the default) looks at the character's left side from +X
(camera azimuth 90), so the character faces image-left; ``'right'`` uses azimuth -90 and the
character faces image-right.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter1d

from sheetanim.camera import Camera, view_direction
from sheetanim.errors import InputError
from sheetanim.examples.character_design import (
    SIDE_POSES,
    CharacterDesign,
    angles_to_rotations,
    rest_point_regions,
)
from sheetanim.examples.hand_drawn_strokes import (
    InkCurve,
    SketchStyle,
    compose,
    ink_curves,
    offset_fill,
    paper,
)
from sheetanim.frozen_array import frozen_array
from sheetanim.registration import ViewPose
from sheetanim.render import (
    OCCLUDING,
    FrameBuffers,
    FrameRenderer,
    bone_transforms,
    extract_bone_curves,
    skin,
)
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import VIEW_NAMES, SheetView, ViewJoints
from sheetanim.skeleton import CANONICAL_JOINTS
from sheetanim.template import BodyShape, load_template, reshape

#: Camera azimuth of the side view per facing direction (see the module docstring).
SIDE_AZIMUTHS: Mapping[str, float] = MappingProxyType({"left": 90.0, "right": -90.0})

_SEAM_DEPTH_JUMP = 0.05  # metres; larger steps are occluding contours, drawn already

# Layout, as fractions of the figure height: paper above the tallest figure, below the
# ground line (room for labels), each view's panel beyond its figure, the box padding.
_TOP_MARGIN = 0.12
_BOTTOM_MARGIN = 0.14
_PANEL_PAD = 0.35
_MIN_FIGURE_WIDTH = 0.55
_BOX_PAD = 0.05


@dataclass(frozen=True, eq=False)
class GeneratedSheet:
    """A synthetic model sheet and the truth it was drawn from.

    Parameters
    ----------
    image : (H, W, 3) uint8
        The sheet, RGB.
    views : dict of str to (4,) int64
        ``(x0, y0, x1, y1)`` box of each view (``'front'``, ``'side'``), x1/y1 exclusive,
        around the figure with some paper; the boxes do not overlap.
    masks : dict of str to (H, W) bool
        Each view's rendered silhouette in sheet pixels.
    joints : dict of str to ViewJoints
        Every canonical joint projected by the view's camera, sheet pixels.
    cameras : dict of str to Camera
        Orthographic cameras mapping world points to sheet pixels (image size = sheet size).
    design : CharacterDesign
    poses : dict of str to ViewPose
        Skeleton (the mesh's), local rotations (J, 4), root position (3,) and camera per view.
    mesh : RiggedMesh
        The character in its rest (T) pose.
    side_facing : str
        ``'left'`` or ``'right'``: where the character faces in the side view.
    height_px : float
        Figure height in the front view, pixels (the scale of the style's lengths).
    """

    image: np.ndarray
    views: Mapping[str, np.ndarray]
    masks: Mapping[str, np.ndarray]
    joints: Mapping[str, ViewJoints]
    cameras: Mapping[str, Camera]
    design: CharacterDesign
    poses: Mapping[str, ViewPose]
    mesh: RiggedMesh
    side_facing: str
    height_px: float

    def __post_init__(self) -> None:
        image = frozen_array(self.image, None)
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            raise InputError(f"expected an (H, W, 3) uint8 image, got {image.dtype} "
                             f"{image.shape}", argument="image")
        object.__setattr__(self, "image", image)
        for name in ("views", "masks"):
            frozen = {view: frozen_array(value, None)
                      for view, value in getattr(self, name).items()}
            object.__setattr__(self, name, MappingProxyType(frozen))
        for name in ("joints", "cameras", "poses"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the sheet in pixels."""
        return int(self.image.shape[1]), int(self.image.shape[0])

    @cached_property
    def true_views(self) -> dict[str, SheetView]:
        """Each view as a SheetView traced from its true (rendered) silhouette.

        Each view as a :class:`SheetView` traced from its true (rendered) silhouette, for tests and
        benchmarks that want the drawn outline without the ink line around it.
        """
        from sheetanim.registration import outer_outline

        views = {}
        for name, box in self.views.items():
            x0, y0, x1, y1 = (int(v) for v in box)
            full = np.zeros_like(self.masks[name])
            full[y0:y1, x0:x1] = self.masks[name][y0:y1, x0:x1]
            views[name] = SheetView(name, self.size, box, full[y0:y1, x0:x1],
                                    outer_outline(full))
        return views

    @cached_property
    def joints_document(self) -> dict[str, dict[str, list[float]]]:
        """The views' joints in the layout of a joints file.

        ``{"front": {joint: [x, y]}, "side": {...}}`` in sheet pixels, rounded to 1/1000 px: the
        layout of the joints file that ``sheetanim init --joints`` reads.
        """
        return {view: {name: [round(float(v), 3) for v in xy]
                       for name, xy in self.joints[view].as_dict().items()}
                for view in VIEW_NAMES if view in self.joints}


# ----------------------------------------------------------------------------- body


def character_mesh(design: CharacterDesign) -> RiggedMesh:
    """The design's rest-pose body: the template reshaped to ``design.shape``."""
    return reshape(load_template(), BodyShape.default(), design.shape)


def pixel_regions(buffers: FrameBuffers, pose: ViewPose, mesh: RiggedMesh,
                  design: CharacterDesign) -> np.ndarray:
    """(H, W) int64 colour region (index into :data:`REGIONS`) per pixel, -1 on paper.

    Each covered pixel's surface point is rebuilt from the depth buffer, carried back to the
    rest pose by the rigid motion of the bone seen there and classified in rest space by
    :func:`rest_point_regions`.
    """
    camera = pose.camera
    rows, cols = np.nonzero(buffers.mask)
    bones = buffers.bone_ids[rows, cols].astype(np.int64)
    # Orthographic unprojection of pixel centres (camera looks down its -Z).
    local = np.column_stack([
        ((cols + 0.5) * 2.0 / camera.width - 1.0) * camera.xmag,
        (1.0 - (rows + 0.5) * 2.0 / camera.height) * camera.ymag,
        -buffers.depth[rows, cols].astype(np.float64)])
    world = local @ camera.pose[:3, :3].T + camera.pose[:3, 3]
    transforms = bone_transforms(mesh, pose.rotations, pose.root_position)[bones]
    rest = np.einsum("nba,nb->na", transforms[:, :, :3], world - transforms[:, :, 3])
    out = np.full(buffers.mask.shape, -1, dtype=np.int64)
    out[rows, cols] = rest_point_regions(rest, bones, mesh.skeleton, design.shape, design)
    return out


def pose_on_ground(mesh: RiggedMesh, angles: Mapping) -> tuple[np.ndarray, np.ndarray,
                                                               np.ndarray]:
    """Pose the mesh with its lowest point on the ground (y = 0) above the origin.

    Returns
    -------
    rotations : (J, 4) float64
    root : (3,) float64
    vertices : (V, 3) float64
        Posed vertices.
    """
    rotations = angles_to_rotations(angles)
    rest_root = mesh.skeleton.rest_positions[0]
    root = np.array([0.0, rest_root[1], 0.0])
    vertices = skin(mesh, rotations, root)
    drop = vertices[:, 1].min()
    root[1] -= drop
    vertices[:, 1] -= drop
    return rotations, root, vertices


# ----------------------------------------------------------------------------- layout


def _view_axes(azimuth: float) -> tuple[np.ndarray, np.ndarray]:
    back = view_direction(azimuth, 0.0)
    right = np.cross([0.0, 1.0, 0.0], back)
    return right / np.linalg.norm(right), back


def _layout_cameras(posed: Mapping[str, np.ndarray], azimuths: Mapping[str, float],
                    height_px: float) -> dict[str, Camera]:
    """Cameras sharing one scale and ground line, front panel left of the side panel."""
    front = posed["front"]
    scale = height_px / float(np.ptp(front[:, 1]))  # pixels per metre
    tallest = max(float(v[:, 1].max()) for v in posed.values())
    height = int(round(tallest * scale + (_TOP_MARGIN + _BOTTOM_MARGIN) * height_px))
    ground_row = height - _BOTTOM_MARGIN * height_px
    spans = {}
    for view, vertices in posed.items():
        right, back = _view_axes(azimuths[view])
        a = vertices @ right
        spans[view] = (float(a.min()), float(a.max()), float(np.mean(vertices @ back)))
    widest = max(max((hi - lo) * scale for lo, hi, _ in spans.values()),
                 _MIN_FIGURE_WIDTH * height_px)
    panel = int(round(widest + _PANEL_PAD * height_px))
    width = panel * len(posed)
    cameras = {}
    for k, view in enumerate(VIEW_NAMES):
        lo, hi, depth = spans[view]
        right, back = _view_axes(azimuths[view])
        centre_px = panel * (k + 0.5)
        along_right = (lo + hi) / 2.0 - (centre_px - width / 2.0) / scale
        up = (ground_row - height / 2.0) / scale
        centre = along_right * right + np.array([0.0, up, 0.0]) + depth * back
        cameras[view] = Camera.orthographic_view(centre, height / (2.0 * scale), azimuths[view],
                                                 0.0, width, height)
    return cameras


def _view_box(mask: np.ndarray, pad: float) -> np.ndarray:
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    h, w = mask.shape
    p = int(round(pad))
    return np.array([max(cols[0] - p, 0), max(rows[0] - p, 0), min(cols[-1] + 1 + p, w),
                     min(rows[-1] + 1 + p, h)], dtype=np.int64)


# ----------------------------------------------------------------------------- line art


def _outline_curves(mask: np.ndarray, inset: float) -> list[InkCurve]:
    """Every boundary between figure and paper, moved ``inset`` pixels inward.

    Every boundary between figure and paper (outer outline and holes), closed, moved ``inset``
    pixels into the figure so the line's outer edge stays near the mask's edge.
    """
    contours, _ = cv2.findContours(mask.view(np.uint8), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    h, w = mask.shape
    out = []
    for contour in contours:
        if len(contour) >= 8:
            points = contour[:, 0, :].astype(np.float64) + 0.5  # pixel centres
            points = gaussian_filter1d(points, 1.5, axis=0, mode="wrap")
            tangent = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)
            normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
            normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-9)
            # Holes and outer outlines run opposite ways: find the figure's side by probing.
            probe = np.round(points + 2.0 * normal).astype(int)
            inside = mask[np.clip(probe[:, 1], 0, h - 1), np.clip(probe[:, 0], 0, w - 1)]
            sign = 1.0 if inside.mean() >= 0.5 else -1.0
            out.append(InkCurve(points + sign * inset * normal, closed=True, weight=1.0))
    return out


def _runs(selected: np.ndarray) -> list[np.ndarray]:
    """Index runs of True in a cyclic boolean array (wrapping runs joined)."""
    n = len(selected)
    if selected.all():
        return [np.arange(n)]
    start = int(np.argmin(selected))  # begin at an unselected sample so no run wraps
    order = np.roll(np.arange(n), -start)
    sel = selected[order]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], sel.view(np.int8), [0]])))
    return [order[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _seam_curves(regions: np.ndarray, depth: np.ndarray, min_length: float,
                 weight: float) -> list[InkCurve]:
    """Open curves along boundaries between two colour regions of one continuous surface."""
    _h, _w = regions.shape
    padded = np.pad(regions, 1, constant_values=-1)
    dpad = np.pad(depth, 1, constant_values=np.inf)
    out = []
    for label in np.unique(regions[regions >= 0]):
        contours, _ = cv2.findContours((regions == label).astype(np.uint8), cv2.RETR_LIST,
                                       cv2.CHAIN_APPROX_NONE)
        for contour in contours:
            xy = contour[:, 0, :]
            if len(xy) < min_length:
                continue
            x, y = xy[:, 0] + 1, xy[:, 1] + 1
            here = dpad[y, x]
            selected = np.zeros(len(xy), dtype=bool)
            # Draw each seam once, from its lower-labelled side.
            for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                other = padded[y + dy, x + dx]
                near = np.abs(dpad[y + dy, x + dx] - here) < _SEAM_DEPTH_JUMP
                selected |= (other > label) & near
            for run in _runs(selected):
                if len(run) >= min_length:
                    points = gaussian_filter1d(xy[run].astype(np.float64) + 0.5, 2.0, axis=0,
                                               mode="nearest")
                    out.append(InkCurve(points, closed=False, weight=weight))
    return out


def _visible(points: np.ndarray, camera: Camera, buffers: FrameBuffers,
             tolerance: float) -> np.ndarray:
    """(N,) bool: points no more than ``tolerance`` metres behind the rendered surface."""
    px = camera.project(points)
    col = np.clip(px[:, 0].astype(int), 0, camera.width - 1)
    row = np.clip(px[:, 1].astype(int), 0, camera.height - 1)
    return camera.view_depth(points) <= buffers.depth[row, col] + tolerance


def _face_marks(design: CharacterDesign, pose: ViewPose, buffers: FrameBuffers,
                side: bool) -> tuple[list[tuple[np.ndarray, np.ndarray]], list[InkCurve]]:
    """Eyes (centre (2,) and half-axes (2,) of filled ellipses, pixels) and a mouth curve.

    Placed in the head's frame a little inside the surface of the head's ellipsoid of girths,
    and kept only where the rendered head is in front of them.
    """
    j = CANONICAL_JOINTS.index("head")
    world_rot, positions = pose.skeleton.forward_kinematics(pose.rotations, pose.root_position)
    rot, origin = world_rot[j], positions[j]
    length = float(pose.skeleton.bone_lengths[j])
    front_r = float(design.shape.front_radii[j].mean())
    side_r = float(design.shape.side_radii[j].mean())
    camera = pose.camera
    ppm = camera.height / (2.0 * camera.ymag)  # pixels per metre
    eye_local = np.array([[sign * 0.36 * front_r, 0.42 * length, 0.8 * side_r]
                          for sign in (1.0, -1.0)])
    eyes_world = origin + eye_local @ rot.T
    seen = _visible(eyes_world, camera, buffers, 0.5 * front_r)
    radius = 0.085 * front_r * ppm
    half_axes = np.array([0.42 if side else 0.62, 1.0]) * radius
    eyes = [(c, half_axes) for c, ok in zip(camera.project(eyes_world), seen, strict=True) if ok]
    mouth: list[InkCurve] = []
    if not side:
        t = np.linspace(-1.0, 1.0, 9)
        local = np.column_stack([0.22 * front_r * t, 0.16 * length - 0.04 * front_r * (1 - t * t),
                                 np.full_like(t, 0.85 * side_r)])
        world = origin + local @ rot.T
        if _visible(world, camera, buffers, 0.5 * front_r).all():
            mouth.append(InkCurve(camera.project(world), closed=False, weight=0.5))
    return eyes, mouth


def _draw_eyes(coverage: np.ndarray, eyes: list[tuple[np.ndarray, np.ndarray]]) -> None:
    shift = 4
    for centre, axes in eyes:
        c = tuple(int(v) for v in np.round(centre * (1 << shift)))
        a = tuple(max(int(v), 1) for v in np.round(axes * (1 << shift)))
        cv2.ellipse(coverage, c, a, 0.0, 0.0, 360.0, 255, -1, cv2.LINE_AA, shift)


def _draw_labels(coverage: np.ndarray, title: str, boxes: Mapping[str, np.ndarray],
                 height_px: float) -> None:
    """Hand-lettering stand-in: the title top left, the view names under the figures."""
    scale = height_px / 800.0
    thickness = max(int(round(2 * scale)), 1)
    font = cv2.FONT_HERSHEY_SIMPLEX
    size = 0.9 * scale
    th = cv2.getTextSize(title, font, size, thickness)[0][1]
    cv2.putText(coverage, title, (int(0.04 * height_px), int(0.02 * height_px) + th), font,
                size, 255, thickness, cv2.LINE_AA)
    for view, box in boxes.items():
        label = view.upper()
        (lw, lh), _ = cv2.getTextSize(label, font, 0.8 * size, thickness)
        x = int((box[0] + box[2]) / 2 - lw / 2)
        y = int(box[3] + 0.03 * height_px + lh)
        if y < coverage.shape[0] - 2:
            cv2.putText(coverage, label, (x, y), font, 0.8 * size, 255, thickness, cv2.LINE_AA)


# ----------------------------------------------------------------------------- the sheet


def _side_angles(design: CharacterDesign, side_pose: str | None) -> Mapping:
    if side_pose is None:
        return design.side_angles if design.side_angles is not None else design.front_angles
    if side_pose == "front":
        return design.front_angles
    if side_pose not in SIDE_POSES:
        raise InputError(f"unknown side pose {side_pose!r}; expected None, 'front' or one of "
                         f"{', '.join(SIDE_POSES)}", argument="side_pose")
    return SIDE_POSES[side_pose]


def generate_model_sheet(design: CharacterDesign, *, height_px: float = 800, seed: int = 0,
                         side_pose: str | None = None, side_facing: str = "left",
                         style: SketchStyle | None = None, title: str | None = None,
                         renderer: FrameRenderer | None = None) -> GeneratedSheet:
    """Draw a hand-drawn model sheet of ``design``: front view left, side view right.

    Parameters
    ----------
    design : CharacterDesign
        E.g. ``CharacterDesign.preset('hero')``.
    height_px : float
        Height of the figure in the front view, pixels; the sheet adds paper around it
        (about 1.26 times this tall).
    seed : int
        Seed of every random choice (stroke splits, wobble, fill offset, paper grain); the
        sheet is a pure function of its arguments.
    side_pose : str, optional
        Side-view pose: None takes the design's (its front pose when it has none), ``'front'``
        forces the front pose, or a name in :data:`SIDE_POSES` (``'stride'``, ``'gesture'``).
    side_facing : str
        ``'left'`` (camera azimuth 90: the character's left side, facing image-left) or
        ``'right'`` (azimuth -90).
    style : SketchStyle, optional
        Ink, paper and stroke settings; ``SketchStyle()`` when omitted.
    title : str, optional
        Lettered in the top-left corner, with the view names under the figures, all outside
        the view boxes. None letters nothing.
    renderer : FrameRenderer, optional
        Reused when given (creating one costs about 0.3 s); otherwise one is opened and closed.

    Returns
    -------
    GeneratedSheet
    """
    if not isinstance(design, CharacterDesign):
        raise InputError(f"expected a CharacterDesign, got {type(design).__name__}",
                         argument="design")
    if not (np.isfinite(height_px) and 100 <= height_px <= 4000):
        raise InputError(f"expected a figure height of 100..4000 px, got {height_px!r}",
                         argument="height_px")
    if side_facing not in SIDE_AZIMUTHS:
        raise InputError(f"expected 'left' or 'right', got {side_facing!r}",
                         argument="side_facing")
    style = SketchStyle() if style is None else style
    if not isinstance(style, SketchStyle):
        raise InputError(f"expected a SketchStyle, got {type(style).__name__}", argument="style")
    angles = {"front": design.front_angles, "side": _side_angles(design, side_pose)}
    azimuths = {"front": 0.0, "side": SIDE_AZIMUTHS[side_facing]}
    mesh = character_mesh(design)
    face_ids = mesh.face_bones
    posed = {view: pose_on_ground(mesh, angles[view]) for view in VIEW_NAMES}
    cameras = _layout_cameras({v: p[2] for v, p in posed.items()}, azimuths, float(height_px))
    if renderer is None:
        with FrameRenderer() as own:
            buffers = {v: own.render(posed[v][2], mesh.faces, face_ids, cameras[v])
                       for v in VIEW_NAMES}
    else:
        buffers = {v: renderer.render(posed[v][2], mesh.faces, face_ids, cameras[v])
                   for v in VIEW_NAMES}
    rng = np.random.default_rng(seed)
    scale = float(height_px) / 800.0
    first = cameras["front"]
    size = (first.width, first.height)
    labels = np.full((first.height, first.width), -1, dtype=np.int64)
    curves: list[InkCurve] = []
    eyes = []
    poses, joints, masks, boxes = {}, {}, {}, {}
    for view in VIEW_NAMES:
        rotations, root, _ = posed[view]
        pose = ViewPose(view, mesh.skeleton, rotations, root, cameras[view])
        poses[view] = pose
        buf = buffers[view]
        masks[view] = buf.mask
        boxes[view] = _view_box(buf.mask, _BOX_PAD * height_px)
        joints[view] = ViewJoints(view, CANONICAL_JOINTS,
                                  cameras[view].project(pose.joint_positions))
        view_regions = pixel_regions(buf, pose, mesh, design)
        labels = np.where(buf.mask, view_regions, labels)
        curves += _outline_curves(buf.mask, 0.5 * scale)
        curves += [InkCurve(c.points, closed=c.closed, weight=style.interior_weight)
                   for c in extract_bone_curves(buf, min_length_px=6.0 * scale)
                   if c.kind == OCCLUDING]
        curves += _seam_curves(view_regions, buf.depth, 6.0 * scale, style.seam_weight)
        view_eyes, mouth = _face_marks(design, pose, buf, view == "side")
        eyes += view_eyes
        curves += mouth
    coverage = ink_curves(size, curves, style, scale, rng)
    _draw_eyes(coverage, eyes)
    if title is not None:
        _draw_labels(coverage, title, boxes, float(height_px))
    colour, filled = offset_fill(labels, design.palette, style, scale, rng)
    image = compose(paper(size, style, scale, rng), colour, filled, coverage, style)
    return GeneratedSheet(image=image, views=boxes, masks=masks, joints=joints,
                          cameras=cameras, design=design, poses=poses, mesh=mesh,
                          side_facing=side_facing, height_px=float(height_px))


#: File names of the bundled example in ``examples/`` (written by examples/make_example_sheet.py).
BUNDLED_EXAMPLE_FILES: Mapping[str, str] = MappingProxyType({
    "sheet": "hero_sheet.png", "joints": "hero_joints.json",
    "front_mask": "hero_masks/front.png", "side_mask": "hero_masks/side.png"})


def bundled_example_sheet(renderer: FrameRenderer | None = None) -> GeneratedSheet:
    """The sheet bundled in ``examples/``.

    The 'hero' preset (side view mid-stride, facing left), figure 800 px tall, seed 0, titled.
    """
    return generate_model_sheet(CharacterDesign.preset("hero"), height_px=800, seed=0,
                                title="HERO", renderer=renderer)
