"""Fit the parametric body shape of the template to the drawn views of a model sheet.

Bone lengths come from the views' skeletons (pose matching measured them); the reshaped mesh
is then moved onto that skeleton exactly (:func:`onto_skeleton`). Girths come from
contour widths: at a few stations along each bone the drawn mask's half-widths perpendicular to
the projected bone are compared with those of the posed template rendered in the same view.

A half-width seen along the image direction ``p`` (perpendicular to the bone) of an elliptical
cross-section with radius ``a`` along the posed front direction ``f`` and ``b`` along the side
direction ``s`` is ``sqrt(a^2 (f.p)^2 + b^2 (s.p)^2)``; scaling the radii by ``k_f`` and ``k_s``
makes ``(h_drawn / h_rendered)^2 = alpha k_f^2 + (1 - alpha) k_s^2`` with
``alpha = a^2 (f.p)^2 / h^2``, linear in ``k_f^2`` and ``k_s^2``. Every valid measurement of
every view gives one such equation; a weak prior ``k_f = k_s = 1`` fills what no view sees (the
side girths of a front-only drawing follow the front ones).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sheetanim.registration._view_pose import ViewPose
from sheetanim.render import FrameRenderer, skin
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import SheetView
from sheetanim.skeleton import END_JOINTS, Skeleton
from sheetanim.template import BodyShape, bone_frames, reshape

#: Fractions along each bone where widths are measured.
STATIONS: tuple[float, ...] = (0.3, 0.5, 0.7)
_STEP_PX = 0.5


def bone_scale_for(template: Skeleton, skeleton: Skeleton) -> np.ndarray:
    """(J,) float64: BodyShape bone_scale taking ``template``'s lengths to ``skeleton``'s.

    A joint's factor scales the offsets of all its children, so branching joints get the mean
    ratio of their children's offset lengths.
    """
    ratio = np.linalg.norm(skeleton.offsets, axis=1) / np.maximum(
        np.linalg.norm(template.offsets, axis=1), 1e-9)
    scale = np.ones(len(template))
    for j, kids in enumerate(template.children):
        kids = [k for k in kids if np.linalg.norm(template.offsets[k]) > 1e-6]
        if kids:
            scale[j] = float(np.mean(ratio[kids]))
    return scale


def onto_skeleton(mesh: RiggedMesh, skeleton: Skeleton) -> RiggedMesh:
    """``mesh`` moved with its joints onto ``skeleton``'s rest pose (same hierarchy).

    A :class:`BodyShape` scales all offsets out of one joint alike, but a drawing's pelvis
    and chest branch unevenly (wide hips on a short spine, shoulders level with the chest), so
    pose matching's skeleton is generally not a body shape's. Each vertex is written relative
    to every bone that weighs on it, translated with the bone's joint and stretched along the
    bone by the ratio of its lengths, and the results are blended by the skin weights (the
    part of :func:`sheetanim.template.reshape` that moves joints, for any per-offset scale).
    Bone directions must agree, as they do between skeletons that differ by bone scales.
    """
    old = mesh.skeleton
    rows, bones = np.nonzero(mesh.weights)
    weight = mesh.weights[rows, bones]
    axes, _, _ = bone_frames(old)
    ratio = skeleton.bone_lengths / np.maximum(old.bone_lengths, 1e-12)
    ratio = np.where(old.bone_lengths > 1e-12, ratio, 1.0)
    rel = mesh.vertices[rows] - old.rest_positions[bones]
    along = np.sum(rel * axes[bones], axis=1)
    moved = (skeleton.rest_positions[bones] + rel
             + ((ratio[bones] - 1.0) * along)[:, None] * axes[bones])
    total = np.bincount(rows, weight, minlength=len(mesh.vertices))
    vertices = np.column_stack([np.bincount(rows, weight * moved[:, k],
                                            minlength=len(mesh.vertices)) for k in range(3)])
    return mesh.with_vertices(vertices / total[:, None], skeleton)


def fit_body_shape(template: RiggedMesh, views: Mapping[str, tuple[SheetView, ViewPose]],
                   renderer: FrameRenderer, *, template_shape: BodyShape | None = None,
                   rounds: int = 2) -> tuple[BodyShape, RiggedMesh]:
    """Body shape whose bone lengths and girths match the drawn views.

    Parameters
    ----------
    template : RiggedMesh
        The template in its rest pose, built for ``template_shape``.
    views : mapping of view name to (SheetView, ViewPose)
    renderer : FrameRenderer
    template_shape : BodyShape, optional
        Shape ``template`` was built for; the default mannequin when omitted.
    rounds : int
        Measure-and-rescale passes (the ratio model is exact only for elliptical sections).

    Returns
    -------
    shape : BodyShape
    mesh : RiggedMesh
        ``template`` reshaped to ``shape``, on the views' skeleton (:func:`onto_skeleton`).
    """
    base = BodyShape.default() if template_shape is None else template_shape
    scales = [bone_scale_for(template.skeleton, pose.skeleton) for _, pose in views.values()]
    shape = BodyShape(base.bone_scale * np.mean(scales, axis=0), base.front_radii,
                      base.side_radii)
    target = next(iter(views.values()))[1].skeleton
    mesh = onto_skeleton(reshape(template, base, shape), target)
    for _ in range(rounds):
        equations = [_width_equations(mesh, shape, sheet, pose, renderer)
                     for sheet, pose in views.values()]
        k_front, k_side = _solve_factors(equations, len(mesh.skeleton))
        shape = BodyShape(shape.bone_scale, shape.front_radii * _end_factors(k_front),
                          shape.side_radii * _end_factors(k_side))
        mesh = onto_skeleton(reshape(template, base, shape), target)
    return shape, mesh


def _width_equations(mesh: RiggedMesh, shape: BodyShape, sheet: SheetView, pose: ViewPose,
                     renderer: FrameRenderer) -> tuple[np.ndarray, ...]:
    """Measurements of one view: (bone, station, alpha, ratio^2) arrays of the valid ones."""
    skeleton = mesh.skeleton
    camera = pose.camera
    posed = skin(mesh, pose.rotations, pose.root_position)
    buffers = renderer.render(posed, mesh.faces, mesh.face_bones, camera)
    world, joints = skeleton.forward_kinematics(pose.rotations, pose.root_position)
    pixels = camera.project(joints)
    child = skeleton.primary_child
    bones = np.array([j for j, name in enumerate(skeleton.names)
                      if name not in END_JOINTS and child[j] >= 0])
    ppm = camera.height / (2.0 * camera.ymag)
    start, end = pixels[bones], pixels[child[bones]]
    along = end - start
    length = np.linalg.norm(along, axis=1)
    # Bones pointing at the viewer show no measurable width across them.
    seen = length >= 0.4 * skeleton.bone_lengths[bones] * ppm
    bones, start, along, length = bones[seen], start[seen], along[seen], length[seen]
    u = along / length[:, None]
    perp = np.column_stack([-u[:, 1], u[:, 0]])
    stations = np.array(STATIONS)
    nb, ns = len(bones), len(stations)
    bone = np.repeat(bones, ns * 2)
    t = np.tile(np.repeat(stations, 2), nb)
    side = np.tile([1.0, -1.0], nb * ns)
    origin = (np.repeat(start, ns * 2, axis=0)
              + t[:, None] * np.repeat(along, ns * 2, axis=0))
    direction = np.repeat(perp, ns * 2, axis=0) * side[:, None]
    allowed = _allowed_bones(skeleton)
    ids = buffers.bone_ids
    max_len = 5.0 * np.max(shape.front_radii.max() + shape.side_radii.max()) * ppm
    rendered, rendered_ok = _march(origin, direction, max_len,
                                   lambda r, c, b: allowed[b, ids[r, c] + 1],
                                   lambda r, c, b: ids[r, c] < 0, bone, ids.shape)
    drawn_mask = sheet.full_mask
    drawn, drawn_ok = _march(origin, direction, max_len,
                             lambda r, c, b: drawn_mask[r, c], None, bone, drawn_mask.shape)
    valid = rendered_ok & drawn_ok & (rendered > 1.0) & (drawn <= 4.0 * rendered + 4.0)
    # Image direction p in world coordinates (image y runs down).
    right, up = camera.pose[:3, 0], camera.pose[:3, 1]
    p_world = direction[:, :1] * right - direction[:, 1:] * up
    _, fronts, sides = bone_frames(skeleton)
    f = np.einsum("nab,nb->na", world[bone], fronts[bone])
    s = np.einsum("nab,nb->na", world[bone], sides[bone])
    a = shape.front_radii[bone, 0] + t * (shape.front_radii[bone, 1] - shape.front_radii[bone, 0])
    b = shape.side_radii[bone, 0] + t * (shape.side_radii[bone, 1] - shape.side_radii[bone, 0])
    fa = (a * np.sum(f * p_world, axis=1)) ** 2
    sb = (b * np.sum(s * p_world, axis=1)) ** 2
    alpha = fa / np.maximum(fa + sb, 1e-12)
    ratio2 = (drawn / np.maximum(rendered, 1e-9)) ** 2
    station = np.searchsorted(stations, t)
    return bone[valid], station[valid], alpha[valid], ratio2[valid]


def _allowed_bones(skeleton: Skeleton) -> np.ndarray:
    """Which bone ids a bone's width march may cross.

    (J, J + 1) bool: which bone ids (shifted by one, background first) a bone's width march may
    cross: the bone, its parent and children.
    """
    n = len(skeleton)
    allowed = np.zeros((n, n + 1), bool)
    for j in range(n):
        allowed[j, j + 1] = True
        if skeleton.parents[j] >= 0:
            allowed[j, skeleton.parents[j] + 1] = True
        for k in skeleton.children[j]:
            allowed[j, k + 1] = True
    return allowed


def _march(origin: np.ndarray, direction: np.ndarray, max_len: float, inside, stop_ok,
           bone: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each origin along its direction to the first pixel not ``inside``.

    Returns the distances and whether the march ended properly: inside at the origin, ended
    before ``max_len`` and, when ``stop_ok`` is given, on a pixel it accepts (else outside the
    image counts as a proper end).
    """
    steps = np.arange(0.0, max_len, _STEP_PX)
    pts = origin[:, None, :] + direction[:, None, :] * steps[None, :, None]
    col = np.floor(pts[..., 0]).astype(np.int64)
    row = np.floor(pts[..., 1]).astype(np.int64)
    in_image = (col >= 0) & (col < shape[1]) & (row >= 0) & (row < shape[0])
    rc, cc = np.clip(row, 0, shape[0] - 1), np.clip(col, 0, shape[1] - 1)
    bb = np.broadcast_to(bone[:, None], rc.shape)
    ok = in_image & inside(rc, cc, bb)
    out = ~ok
    first = np.argmax(out, axis=1)
    ended = out[np.arange(len(first)), first] & (first > 0)
    valid = ended & ok[:, 0]
    if stop_ok is not None:
        r, c = rc[np.arange(len(first)), first], cc[np.arange(len(first)), first]
        end_in_image = in_image[np.arange(len(first)), first]
        valid &= ~end_in_image | stop_ok(r, c, bone)
    return steps[first] - 0.5 * _STEP_PX, valid


def _solve_factors(equations: list[tuple[np.ndarray, ...]], n_bones: int,
                   equalise: float = 0.05, prior: float = 0.01
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares radius factors (J, stations) for front and side from all equations."""
    ns = len(STATIONS)
    ata = np.zeros((n_bones, ns, 2, 2))
    atb = np.zeros((n_bones, ns, 2))
    for bone, station, alpha, ratio2 in equations:
        rows = np.column_stack([alpha, 1.0 - alpha])
        np.add.at(ata, (bone, station), rows[:, :, None] * rows[:, None, :])
        np.add.at(atb, (bone, station), rows * ratio2[:, None])
    # Weak rows k_f^2 - k_s^2 = 0 and k^2 = 1 keep unseen directions in proportion.
    ata += equalise * np.array([[1.0, -1.0], [-1.0, 1.0]]) + prior * np.eye(2)
    atb += prior
    k2 = np.linalg.solve(ata, atb[..., None])[..., 0]
    k = np.sqrt(np.clip(k2, 0.15 ** 2, 4.0 ** 2))
    return k[..., 0], k[..., 1]


def _end_factors(k: np.ndarray) -> np.ndarray:
    """(J, 2) factors at bone start and end from factors at the stations, by a damped line fit."""
    t = np.array(STATIONS)
    mean = k.mean(axis=1)
    slope = ((k - mean[:, None]) @ (t - t.mean())) / np.sum((t - t.mean()) ** 2)
    slope *= 0.5  # extrapolating to the joints is uncertain: keep half the slope
    ends = mean[:, None] + slope[:, None] * (np.array([0.0, 1.0]) - t.mean())
    return np.clip(ends, 0.15, 4.0)
