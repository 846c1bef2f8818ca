"""Shape fitting (SheetAnim section 4.2): deform the posed template onto the drawn outlines.

1. Parametric start: bone lengths and girths of the template's :class:`BodyShape` fitted to
   the views (:mod:`sheetanim.registration._body_shape_fitting`).
2. Per view, the visible outer silhouette vertices of the mesh in that view's pose are matched
   to the drawn contour by dynamic programming (:mod:`sheetanim.registration._silhouette_matching`).
3. One detail-preserving Laplacian solve in the rest pose moves every matched vertex so that,
   skinned into its view's pose, it projects onto its contour point; each constraint acts only
   in its view's image plane (:mod:`sheetanim.registration._mesh_deformation`). Rim vertices hidden
   on the
   outline behind their partner limb (the far leg in a side view) share its targets.
4. Steps 2-3 repeat a few times, since silhouettes slide over the surface as it deforms.
5. Before the last round, where a vertex ended up off the bone whose weights it carries, its
   skin weights are rebuilt for the fitted shape
   (:func:`sheetanim.registration._binding.rebind`); the last round fits with them, and
   what it carries off is rebound once more.

The result stays in the rest pose (T-pose) of the drawing's skeleton, so any motion drives it.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from contextlib import ExitStack
from dataclasses import dataclass

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.registration._binding import rebind
from sheetanim.registration._body_shape_fitting import fit_body_shape
from sheetanim.registration._mesh_deformation import (
    LaplacianDeformer,
    LinearConstraints,
    flipped_faces,
)
from sheetanim.registration._silhouette_matching import (
    MeshEdges,
    hidden_partner_targets,
    mask_edge_outline,
    match_contour,
    resample_closed,
    silhouette_vertices,
)
from sheetanim.registration._view_pose import ViewPose
from sheetanim.render import FrameRenderer, bone_transforms
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.sheet import VIEW_NAMES, SheetView
from sheetanim.template import BodyShape

#: Contour samples farther than this beyond their vertex's bone's capsule than beyond the
#: nearest bone's (after the slack), as a share of the figure height, belong to another part.
_PART_EXCESS = 0.03


@dataclass(frozen=True, eq=False)
class ShapeFit:
    """The template registered to the drawn shape.

    Parameters
    ----------
    mesh : RiggedMesh
        Registered mesh in the rest pose (T-pose) of the drawing's skeleton.
    body_shape : BodyShape
        The parametric shape the per-vertex refinement started from.
    iou : dict of str to float
        Silhouette IoU per view after fitting, at source-image resolution within the view box.
    flipped_faces : int
        Faces whose normal turned over between the parametric start and the result.
    seconds : float
        Wall time of the fit.
    """

    mesh: RiggedMesh
    body_shape: BodyShape
    iou: dict[str, float]
    flipped_faces: int
    seconds: float


def blended_transforms(mesh: RiggedMesh, pose: ViewPose) -> tuple[np.ndarray, np.ndarray]:
    """Per-vertex linear-blend skinning transform of a view pose.

    Returns
    -------
    linear : (V, 3, 3) float64
    translation : (V, 3) float64
        ``posed = linear @ rest + translation``.
    """
    m = bone_transforms(mesh, pose.rotations, pose.root_position).reshape(-1, 12)
    blended = (mesh.weights @ m).reshape(-1, 3, 4)
    return blended[:, :, :3], blended[:, :, 3]


def render_silhouette(mesh: RiggedMesh, pose: ViewPose, renderer: FrameRenderer) -> np.ndarray:
    """(H, W) bool: ``mesh`` skinned into ``pose``, rendered into the source image frame."""
    linear, translation = blended_transforms(mesh, pose)
    posed = np.einsum("vab,vb->va", linear, mesh.vertices) + translation
    return renderer.render(posed, mesh.faces, mesh.face_bones, pose.camera).mask


def silhouette_iou(mesh: RiggedMesh, view: SheetView, pose: ViewPose,
                   renderer: FrameRenderer) -> float:
    """Intersection over union of the rendered and drawn silhouettes within the view box."""
    rendered = render_silhouette(mesh, pose, renderer)
    x0, y0, x1, y1 = (int(v) for v in view.box)
    ours = rendered[y0:y1, x0:x1]
    union = np.count_nonzero(ours | view.mask)
    return float(np.count_nonzero(ours & view.mask) / union) if union else 0.0


def _image_jacobian(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Affine map of an orthographic camera: ``pixels = jac @ world + offset``."""
    origin = camera.project(np.zeros((1, 3)))[0]
    jac = (camera.project(np.eye(3)) - origin).T
    return jac, origin


def _check_views(template: RiggedMesh, views) -> dict[str, tuple[SheetView, ViewPose]]:
    if not isinstance(template, RiggedMesh):
        raise InputError(f"expected a RiggedMesh, got {type(template).__name__}",
                         argument="template")
    if not isinstance(views, Mapping) or not views:
        raise InputError("expected a mapping of view name to (SheetView, ViewPose)",
                         argument="views")
    out = {}
    for name, item in views.items():
        if name not in VIEW_NAMES:
            raise InputError(f"expected view names among {VIEW_NAMES}, got {name!r}",
                             argument="views")
        if (not isinstance(item, tuple) or len(item) != 2
                or not isinstance(item[0], SheetView) or not isinstance(item[1], ViewPose)):
            raise InputError(f"expected views[{name!r}] = (SheetView, ViewPose)",
                             argument="views")
        sheet, pose = item
        if sheet.name != name or pose.view != name:
            raise InputError(f"views[{name!r}] holds the {sheet.name!r} sheet view and the "
                             f"{pose.view!r} pose", argument="views")
        if pose.skeleton.names != template.skeleton.names:
            raise InputError(f"the {name} pose's skeleton has other joints than the template",
                             argument="views")
        if (pose.camera.width, pose.camera.height) != tuple(int(v) for v in sheet.image_size):
            raise InputError(f"the {name} camera renders {pose.camera.width}x"
                             f"{pose.camera.height} pixels but the source image is "
                             f"{sheet.image_size[0]}x{sheet.image_size[1]}", argument="views")
        out[name] = (sheet, pose)
    return out


def fit_shape(template: RiggedMesh, views: Mapping[str, tuple[SheetView, ViewPose]], *,
              renderer: FrameRenderer | None = None, iterations: int = 3,
              template_shape: BodyShape | None = None, stiffness: float = 2.0e4) -> ShapeFit:
    """Register the template's shape to the drawn views.

    Parameters
    ----------
    template : RiggedMesh
        Template in its rest pose (:func:`sheetanim.template.load_template`).
    views : mapping of ``'front'``/``'side'`` to (SheetView, ViewPose)
        Each view's drawn outline and the pose and camera pose matching found for it.
    renderer : FrameRenderer, optional
        Reused when given (creating one costs about 0.3 s).
    iterations : int
        Match-and-deform rounds after the parametric start (0: parametric fit only).
    template_shape : BodyShape, optional
        Body shape the template was built for (default mannequin).
    stiffness : float
        Constraint weight of the Laplacian solve (see :class:`LaplacianDeformer`).

    Returns
    -------
    ShapeFit
    """
    views = _check_views(template, views)
    if int(iterations) != iterations or iterations < 0:
        raise InputError(f"expected a whole number of iterations >= 0, got {iterations!r}",
                         argument="iterations")
    began = time.perf_counter()
    with ExitStack() as stack:
        if renderer is None:
            renderer = stack.enter_context(FrameRenderer())
        shape, start = fit_body_shape(template, views, renderer, template_shape=template_shape)
        deformer = LaplacianDeformer(start.vertices, start.faces, stiffness=stiffness)
        edges = MeshEdges(start.faces)
        transforms = {name: blended_transforms(start, pose) for name, (_, pose) in views.items()}
        mesh = start
        radii = _bone_radii(shape)
        for round_ in range(int(iterations)):
            if round_ == max(int(iterations) - 1, 1):
                mesh, transforms = _rebound(mesh, shape, start, views)
            parts = [_view_constraints(mesh, sheet, pose, transforms[name], edges, renderer,
                                       radii)
                     for name, (sheet, pose) in views.items()]
            # Each round builds on the last: a limb pulled in stays in when the round after
            # matches the one that now shows behind it.
            mesh = mesh.with_vertices(deformer.solve(LinearConstraints.concatenate(parts),
                                                     base=mesh.vertices))
        if int(iterations) >= 1:
            # The last round may carry a few vertices off again (to a cape's outline).
            mesh, _ = _rebound(mesh, shape, start, views)
        iou = {name: silhouette_iou(mesh, sheet, pose, renderer)
               for name, (sheet, pose) in views.items()}
    flipped = flipped_faces(start.vertices, mesh.vertices, mesh.faces)
    return ShapeFit(mesh, shape, iou, flipped, time.perf_counter() - began)


def _rebound(mesh: RiggedMesh, shape: BodyShape, start: RiggedMesh, views
             ) -> tuple[RiggedMesh, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """``mesh`` rebound (:func:`rebind`) and each view's skinning transforms with its weights.

    Vertices carried off their bone follow the bone they now lie on. Done before the last
    round, which then fits the drawing with those weights (so the mesh still poses onto it
    in the sheet's pose), and after it for what that round carried off.
    """
    mesh = rebind(mesh, shape, reference=start)
    return mesh, {name: blended_transforms(mesh, pose) for name, (_, pose) in views.items()}


def _bone_radii(shape: BodyShape) -> np.ndarray:
    """(J,) float64: each bone's larger mean girth radius, metres (seen from any side)."""
    return np.maximum(shape.front_radii.mean(axis=1), shape.side_radii.mean(axis=1))


def _mirror_bones(skeleton) -> np.ndarray:
    """(J,) int64: each left bone's right counterpart and back (centre bones: themselves)."""
    names = list(skeleton.names)
    out = np.arange(len(names))
    for j, name in enumerate(names):
        for a, b in (("left_", "right_"), ("right_", "left_")):
            if name.startswith(a) and b + name[len(a):] in names:
                out[j] = names.index(b + name[len(a):])
    return out


def _view_constraints(mesh: RiggedMesh, sheet: SheetView, pose: ViewPose,
                      transform: tuple[np.ndarray, np.ndarray], edges: MeshEdges,
                      renderer: FrameRenderer, bone_radii: np.ndarray) -> LinearConstraints:
    """Image-plane constraints of one view from its contour matched to the mesh silhouette.

    ``bone_radii`` (J,) metres: each bone's girth; contour samples match vertices of a bone
    whose capsule is near them, never a thin limb's to another part's far outline.
    """
    camera = pose.camera
    linear, translation = transform
    posed = np.einsum("vab,vb->va", linear, mesh.vertices) + translation
    buffers = renderer.render(posed, mesh.faces, mesh.face_bones, camera)
    silhouette = silhouette_vertices(posed, edges, camera, buffers, mesh.weights)
    jac, offset = _image_jacobian(camera)
    ppm = camera.height / (2.0 * camera.ymag)
    depth_px = camera.view_depth(posed) * ppm
    scaled = np.column_stack([camera.project(posed), depth_px])
    # The mask, not sheet.contour, defines the target: IoU is measured against it and its
    # edge outline is where a rendered silhouette must lie.
    contour = mask_edge_outline(sheet.full_mask)
    perimeter = float(np.sum(np.linalg.norm(np.diff(np.vstack([contour, contour[:1]]),
                                                    axis=0), axis=1)))
    # About one sample per 1.5 px, at most 3000: finer than the mesh's silhouette vertices.
    count = int(np.clip(perimeter / 1.5, 64, 3000))
    samples = resample_closed(contour, count)
    skeleton = mesh.skeleton
    joints = camera.project(skeleton.forward_kinematics(pose.rotations, pose.root_position)[1])
    child = np.where(skeleton.primary_child >= 0, skeleton.primary_child,
                     np.arange(len(skeleton)))
    segments = np.stack([joints, joints[child]], axis=1)
    match = match_contour(samples, silhouette, scaled, max_distance=0.1 * sheet.height_px,
                          vertex_bones=mesh.vertex_bones, bone_segments=segments,
                          bone_slack=0.03 * sheet.height_px, bone_radii=bone_radii * ppm,
                          max_part_excess=_PART_EXCESS * sheet.height_px)
    vertices, targets = match.targets()
    partners, partner_targets = hidden_partner_targets(
        silhouette, match, scaled[:, :2], mesh.vertex_bones, _mirror_bones(skeleton),
        max_distance=2.0)
    vertices = np.concatenate([vertices, partners])
    targets = np.concatenate([targets, partner_targets])
    rows = np.einsum("rk,vkl->vrl", jac, linear[vertices]) / ppm
    goal = (targets - offset - translation[vertices] @ jac.T) / ppm
    return LinearConstraints(vertices, rows, goal, np.ones(len(vertices)))
