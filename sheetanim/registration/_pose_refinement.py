"""Refine matched view poses so every drawn joint, the girdles' included, lands on the drawing.

The analytic pose (:mod:`sheetanim.registration._pose_matching`) walks the hierarchy segment by
segment, so
the rigid pelvis and chest put the hips and clavicles where the template's offsets say, which
is rarely where a drawing shows them (AnimatedDrawings' hip joint is the hips' midpoint at hip
level, its torso joint sits level with the shoulders). Here the joint rotations (per view
when the views are posed apart), root positions and the bone scales (shared by all views) are
refined by bounded nonlinear least squares (:func:`scipy.optimize.least_squares`). The
offsets of the girdles' branches (pelvis -> hips, chest -> clavicles) are free 3D vectors
rather than scaled template offsets, so the rest skeleton may have level hips or clavicles
level with the chest joint; no bone's direction changes with them (they are not the pelvis's
or chest's primary child), so the template mesh follows them
(:func:`sheetanim.registration._body_shape_fitting.onto_skeleton`). The least squares are on

* the reprojection error of every placed joint in every view, in percent of the figure's
  height (trunk joints whose placement convention varies weigh less),
* soft joint limits: radians by which each local rotation's intrinsic XYZ Euler angles leave
  the skeleton's range of motion,
* a weak prior toward the analytic rotations, bone scales and girdle offsets (it keeps what
  no view sees, such as the depth of a front-only drawing and the twist of straight limbs)
  and toward left and right bones of equal length.

Rotations are parameterised as rotation vectors composed after the analytic ones. The
Jacobian is by forward differences, all perturbations evaluated in one batched forward
kinematics pass (hand-written, as is the batched kinematics: the skeleton's own takes one
bone-scale at a time).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim._checks import array_of_shape
from sheetanim.errors import InputError
from sheetanim.registration._view_pose import ViewPose
from sheetanim.skeleton import Skeleton

#: Bounds of the refined bone scales (drawn over template length of each offset), widened per
#: bone to :data:`SCALE_BOUND_FACTOR` around its analytic scale where that lies outside: a
#: chibi's proportions are far from the template's (the KayKit characters' head bone is 3.7
#: times the template's, their shins 0.23 times, once the height chain is kept), and a
#: clipped bone makes the solver move its neighbours' joints off the drawing instead.
SCALE_BOUNDS = (0.3, 3.0)
SCALE_BOUND_FACTOR = 2.0
#: Joints whose offsets from their parents are refined as free 3D vectors.
GIRDLE_JOINTS = ("left_hip", "right_hip", "left_clavicle", "right_clavicle")
_LIMIT_WEIGHT = 2.0       # per radian outside the range, against 1 per percent of height
_ROTATION_PRIOR = 2.0     # per radian away from the analytic rotation
_SCALE_PRIOR = 1.0        # per unit of log bone-scale change
_SYMMETRY_PRIOR = 0.2     # per unit of log left/right bone-scale difference
_GIRDLE_PRIOR = 10.0      # per metre of girdle offset change (or left/right asymmetry)
# Per metre a joint moves along a direction no view of its pose sees: firm when nothing
# measures bone lengths either (a front-only sheet), weak when another view does.
_DEPTH_PRIOR = (10.0, 1.0)
_STEP = 1e-6
_TOLERANCE = 1e-6  # relative cost change at which to stop: far below a pixel's worth


@dataclass(frozen=True, eq=False)
class RefinedPoses:
    """Result of :func:`refine_poses`.

    Parameters
    ----------
    skeleton : Skeleton
        The refined skeleton of the views (rest pose still the T-pose).
    bone_scale : (J,) float64
        Length of each joint's offset from its parent over the template's (root 1); the girdle
        offsets also turn, so ``skeleton`` is not always ``template.with_bone_scale`` of it.
    rotations : dict of str to (J, 4) float64
        Refined local rotations per view (scalar-last quaternions).
    root_positions : dict of str to (3,) float64
    cost_before, cost_after : float
        Half the summed squared residuals at the start and the end.
    """

    skeleton: Skeleton
    bone_scale: np.ndarray
    rotations: dict[str, np.ndarray]
    root_positions: dict[str, np.ndarray]
    cost_before: float
    cost_after: float


def _mirror(skeleton: Skeleton) -> np.ndarray:
    out = np.arange(len(skeleton))
    for j, name in enumerate(skeleton.names):
        for a, b in (("left_", "right_"), ("right_", "left_")):
            if name.startswith(a) and name.replace(a, b, 1) in skeleton.names:
                out[j] = skeleton.index(name.replace(a, b, 1))
    return out


def _batched_positions(parents: np.ndarray, offsets: np.ndarray, local: np.ndarray,
                       root: np.ndarray) -> np.ndarray:
    """(P, J, 3) joint positions of P poses: offsets (P, J, 3), local (P, J, 3, 3), root (P, 3)."""
    n = offsets.shape[1]
    world = np.empty_like(local)
    pos = np.empty(offsets.shape)
    world[:, 0] = local[:, 0]
    pos[:, 0] = root
    for j in range(1, n):
        p = parents[j]
        world[:, j] = world[:, p] @ local[:, j]
        pos[:, j] = pos[:, p] + np.einsum("pab,pb->pa", world[:, p], offsets[:, j])
    return pos


def refine_poses(template: Skeleton, bone_scale: np.ndarray, views: Mapping[str, ViewPose],
                 pixels: Mapping[str, np.ndarray], *, shared_pose: bool = True,
                 max_evaluations: int = 60) -> RefinedPoses:
    """Least-squares refinement of view poses and bone scales against drawn joints.

    Parameters
    ----------
    template : Skeleton
        The template skeleton the bone scales apply to (``with_bone_scale``).
    bone_scale : (J,) float64
        Starting bone scales (the views' skeleton is ``template.with_bone_scale(bone_scale)``).
    views : mapping of view name to ViewPose
        Starting poses; their cameras stay fixed.
    pixels : mapping of view name to (J, 2) float64
        Drawn joints per view, source-image pixels, NaN where unplaced.
    shared_pose : bool
        All views show one pose (one set of rotations and root); else each view has its own.
    max_evaluations : int
        Jacobian evaluations allowed to the solver.

    Returns
    -------
    RefinedPoses
    """
    names = list(views)
    if not names or set(names) != set(pixels):
        raise InputError("expected poses and joint pixels for the same views", argument="views")
    n = len(template)
    scale0 = np.asarray(bone_scale, dtype=np.float64)
    if scale0.shape != (n,) or np.any(scale0 <= 0):
        raise InputError(f"expected ({n},) positive bone scales", argument="bone_scale")
    px = {v: array_of_shape(pixels[v], (n, 2), f"pixels[{v!r}]", what="joint pixels")
          for v in names}
    problem = _Problem(template, scale0, views, px, shared_pose)
    result = _solve(problem, max_evaluations)
    cost_before = 0.5 * float(np.sum(problem.residuals(problem.x0[None])[0] ** 2))
    skeleton, refined_scale = _refined_skeleton(template, problem.offsets(result.x[None])[0])
    rotations, roots = {}, {}
    for v in names:
        rotations[v], roots[v] = problem.pose(result.x, problem.pose_of[v])
    return RefinedPoses(skeleton, refined_scale, rotations, roots, cost_before,
                        float(result.cost))


class _Problem:
    """The least squares of :func:`refine_poses`: parameters, their start and residuals.

    A parameter vector holds the log scales of the scaled offsets (``ns``), the girdle
    offsets (``ng``, 3 per girdle joint), then per pose the rotation vectors composed after
    the analytic rotations of the joints that move a child (``3 nr``) and the root's shift
    (3).
    """

    def __init__(self, template: Skeleton, scale0: np.ndarray, views: Mapping[str, ViewPose],
                 px: dict[str, np.ndarray], shared_pose: bool) -> None:
        names = list(views)
        n = len(template)
        self.n, self.names, self.px, self.parents = n, names, px, template.parents
        self.template_offsets = template.offsets
        # Leaves move nothing: no rotation parameters.
        self.rotated = np.array([j for j in range(n) if template.children[j]])
        self.girdle = np.array([template.index(nm) for nm in GIRDLE_JOINTS])
        self.scaled = np.array([j for j in range(1, n)
                                if np.linalg.norm(template.offsets[j]) > 1e-9
                                and j not in self.girdle])
        self.poses = [names[0]] if shared_pose else names
        self.pose_of = {v: (0 if shared_pose else names.index(v)) for v in names}
        self.base_rot = [Rotation.from_quat(views[p].rotations).as_matrix() for p in self.poses]
        self.base_root = [np.asarray(views[p].root_position, dtype=np.float64)
                          for p in self.poses]
        start = scale0[self.scaled]
        self.scale_bounds = (np.minimum(SCALE_BOUNDS[0], start / SCALE_BOUND_FACTOR),
                             np.maximum(SCALE_BOUNDS[1], start * SCALE_BOUND_FACTOR))
        self.start_scale = np.clip(start, self.scale_bounds[0] * 1.0001,
                                   self.scale_bounds[1] * 0.9999)
        self.start_girdle = (template.offsets[self.girdle] * scale0[self.girdle, None]).ravel()
        self.nr, self.ns, self.ng = len(self.rotated), len(self.scaled), 3 * len(self.girdle)
        self.per_pose = 3 * self.nr + 3
        self.x0 = np.concatenate([np.log(self.start_scale), self.start_girdle]
                                 + [np.zeros(self.per_pose)] * len(self.poses))
        mirror = _mirror(template)[self.scaled]
        self.pair = np.array([k for k in range(self.ns) if mirror[k] > self.scaled[k]],
                             dtype=np.int64)
        self.pair_other = np.searchsorted(self.scaled, mirror[self.pair])
        self.height = {v: max(float(np.nanmax(px[v][:, 1]) - np.nanmin(px[v][:, 1])), 1.0)
                       for v in names}
        self.placed = {v: ~np.isnan(px[v][:, 0]) for v in names}
        self.affine = {v: _affine(views[v].camera) for v in names}
        self.limit_lo = template.lower_limits[self.rotated]
        self.limit_hi = template.upper_limits[self.rotated]
        self.unseen = [_unseen_directions([views[v].camera for v in names
                                           if self.pose_of[v] == k])
                       for k in range(len(self.poses))]
        self.start_positions = [views[p].joint_positions for p in self.poses]
        self.depth_prior = _DEPTH_PRIOR[0] if len(names) == 1 else _DEPTH_PRIOR[1]

    def offsets(self, x: np.ndarray) -> np.ndarray:
        """(P, J, 3) offsets (root zero) of parameter vectors (P, N)."""
        ns, ng = self.ns, self.ng
        scale = np.ones((len(x), self.n))
        scale[:, self.scaled] = np.exp(x[:, :ns])
        offsets = self.template_offsets[None] * scale[..., None]
        offsets[:, 0] = 0.0
        offsets[:, self.girdle] = x[:, ns:ns + ng].reshape(len(x), -1, 3)
        return offsets

    def _chunk(self, x: np.ndarray, k: int) -> np.ndarray:
        """Pose ``k``'s parameters of parameter vectors ``x`` (..., N)."""
        start = self.ns + self.ng + k * self.per_pose
        return x[..., start:start + self.per_pose]

    def _pose_residuals(self, x: np.ndarray, k: int, offsets: np.ndarray, out: list
                        ) -> np.ndarray:
        """Append pose ``k``'s limit and prior residuals to ``out``; its (P, J, 3) joints."""
        count, n, nr, rotated = len(x), self.n, self.nr, self.rotated
        chunk = self._chunk(x, k)
        delta = chunk[:, :3 * nr].reshape(-1, 3)
        local = np.broadcast_to(self.base_rot[k], (count, n, 3, 3)).copy()
        local[:, rotated] = local[:, rotated] @ Rotation.from_rotvec(delta).as_matrix(
            ).reshape(count, nr, 3, 3)
        positions = _batched_positions(self.parents, offsets, local,
                                       self.base_root[k][None] + chunk[:, 3 * nr:])
        euler = Rotation.from_matrix(local[:, rotated].reshape(-1, 3, 3)).as_euler(
            "XYZ").reshape(count, nr, 3)
        out.append(_LIMIT_WEIGHT * (np.maximum(self.limit_lo - euler, 0.0)
                                    + np.maximum(euler - self.limit_hi, 0.0)).reshape(count, -1))
        out.append(_ROTATION_PRIOR * chunk[:, :3 * nr])
        moved = (positions - self.start_positions[k][None]) @ self.unseen[k].T
        out.append(self.depth_prior * moved.reshape(count, -1))
        return positions

    def residuals(self, x: np.ndarray) -> np.ndarray:
        """(P, R) residuals of P parameter vectors (P, N)."""
        count, ns, ng = len(x), self.ns, self.ng
        log_scale = x[:, :ns]
        offsets = self.offsets(x)
        out: list[np.ndarray] = []
        positions = [self._pose_residuals(x, k, offsets, out) for k in range(len(self.poses))]
        for v in self.names:
            jac, origin = self.affine[v]
            image = positions[self.pose_of[v]] @ jac.T + origin
            err = (image - self.px[v][None]) * (100.0 / self.height[v])
            out.append(err[:, self.placed[v]].reshape(count, -1))
        out.append(_SCALE_PRIOR * (log_scale - np.log(self.start_scale)[None]))
        out.append(_SYMMETRY_PRIOR * (log_scale[:, self.pair] - log_scale[:, self.pair_other]))
        g = offsets[:, self.girdle]
        out.append(_GIRDLE_PRIOR * (x[:, ns:ns + ng] - self.start_girdle[None]))
        # Girdle joints come in left/right pairs (GIRDLE_JOINTS order): mirror images.
        out.append(_GIRDLE_PRIOR * 0.5 * (g[:, 0::2] - g[:, 1::2] * _FLIP_X).reshape(count, -1))
        return np.concatenate(out, axis=1)

    def pose(self, x: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Pose ``k`` of parameter vector ``x`` (N,): (J, 4) quaternions and (3,) root."""
        chunk = self._chunk(x, k)
        local = self.base_rot[k].copy()
        local[self.rotated] = local[self.rotated] @ Rotation.from_rotvec(
            chunk[:3 * self.nr].reshape(-1, 3)).as_matrix()
        return Rotation.from_matrix(local).as_quat(), self.base_root[k] + chunk[3 * self.nr:]


# Mirrors a girdle offset across the character's median plane.
_FLIP_X = np.array([-1.0, 1.0, 1.0])


def _affine(camera) -> tuple[np.ndarray, np.ndarray]:
    """(2, 3) and (2,): the camera's projection as ``pixel = jac @ point + origin``."""
    origin = camera.project(np.zeros((1, 3)))[0]
    return (camera.project(np.eye(3)) - origin).T, origin


def _unseen_directions(cameras) -> np.ndarray:
    """(k, 3) world directions none of ``cameras`` sees (a front view sees x and y)."""
    seen = [cam.pose[:3, :2].T for cam in cameras]
    basis = np.linalg.svd(np.vstack(seen))[2]
    rank = int(np.sum(np.linalg.svd(np.vstack(seen), compute_uv=False) > 1e-6))
    return basis[rank:]


def _solve(problem: _Problem, max_evaluations: int):
    """The bounded least-squares solution (:class:`scipy.optimize.OptimizeResult`)."""
    # Here, not at the top: every render imports this package, and only registering solves.
    from scipy.optimize import least_squares

    x0, ns = problem.x0, problem.ns

    def fun(x: np.ndarray) -> np.ndarray:
        return problem.residuals(x[None])[0]

    def jac(x: np.ndarray) -> np.ndarray:
        batch = np.vstack([x[None], x[None] + _STEP * np.eye(len(x))])
        r = problem.residuals(batch)
        return ((r[1:] - r[:1]) / _STEP).T

    lo, hi = problem.scale_bounds
    lower = np.concatenate([np.log(lo), np.full(len(x0) - ns, -np.inf)])
    upper = np.concatenate([np.log(hi), np.full(len(x0) - ns, np.inf)])
    # lsmr, not the dense SVD: LAPACK's threads make small SVDs erratic on a busy machine.
    return least_squares(fun, x0, jac=jac, bounds=(lower, upper), method="trf",
                         tr_solver="lsmr", max_nfev=max_evaluations, x_scale="jac",
                         ftol=_TOLERANCE, xtol=_TOLERANCE, gtol=_TOLERANCE)


def _refined_skeleton(template: Skeleton, offsets: np.ndarray) -> tuple[Skeleton, np.ndarray]:
    """The template with refined (J, 3) offsets, and its (J,) bone scales."""
    n, parents = len(template), template.parents
    rest = np.empty_like(offsets)
    rest[0] = template.rest_positions[0]
    for j in range(1, n):
        rest[j] = rest[parents[j]] + offsets[j]
    template_lengths = np.linalg.norm(template.offsets, axis=1)
    refined_scale = np.ones(n)
    refined_scale[1:] = np.linalg.norm(offsets[1:], axis=1) / np.maximum(template_lengths[1:],
                                                                         1e-12)
    refined_scale[template_lengths < 1e-9] = 1.0
    return template.with_rest_positions(rest), refined_scale
