"""Bind a user's own rigged mesh (MakeHuman, MPFB2, skinned glTF) to the canonical skeleton.

A source rig is any bone hierarchy with head/tail positions and per-bone skin weights. Its bone
names are mapped onto the canonical joints (``sheetanim.motion._joint_names``); the canonical
rest pose is then placed on the mapped source joints and every source bone's weights are summed
into the canonical bone that moves it.

The rest pose is the mesh's own pose. For MakeHuman that is an A-pose (arms ~45 degrees down)
rather than the canonical T-pose; the skeleton's rest positions follow the mesh, so identity
local rotations reproduce the A-pose and joint frames stay world-aligned as everywhere else.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike

import numpy as np
from scipy.spatial import cKDTree

from sheetanim.errors import InputError
from sheetanim.io.gltf import GltfSkin, read_gltf
from sheetanim.io.makehuman import (
    ObjGroups,
    read_mhskel,
    read_mpfb_rig,
    read_obj_groups,
    read_weights,
)
from sheetanim.motion import JointMapping, map_joint_names
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import END_JOINTS, canonical_skeleton

#: MakeHuman files are in decimetres.
MAKEHUMAN_METRES_PER_UNIT = 0.1


@dataclass(frozen=True, eq=False)
class SourceRig:
    """A user's bone hierarchy in the mesh's rest pose, with raw skin weights.

    Parameters
    ----------
    names : tuple of str
        Bone names, ``B`` of them, parents before children.
    parents : (B,) int64
        Parent bone index, ``-1`` for roots.
    heads, tails : (B, 3) float64
        Rest positions of each bone's two ends, metres, Y up, facing +Z.
    vertices : (V, 3) float64
        The rigged mesh in the same rest pose and frame.
    faces : (T, 3) int64
    weights : (V, B) float64
        Non-negative skin weight of each bone at each mesh vertex, not necessarily normalised.
    """

    names: tuple[str, ...]
    parents: np.ndarray
    heads: np.ndarray
    tails: np.ndarray
    vertices: np.ndarray
    faces: np.ndarray
    weights: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.names)
        parents = np.asarray(self.parents, dtype=np.int64)
        if parents.shape != (n,) or np.any(parents >= np.arange(n)) or np.any(parents < -1):
            raise InputError(f"expected ({n},) parent indices, each before its child",
                             argument="parents")
        for attr in ("heads", "tails"):
            value = np.asarray(getattr(self, attr), dtype=np.float64)
            if value.shape != (n, 3) or not np.all(np.isfinite(value)):
                raise InputError(f"expected finite ({n}, 3) positions", argument=attr)
            object.__setattr__(self, attr, value)
        v = np.asarray(self.vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
            raise InputError(f"expected finite (V, 3) positions, got {v.shape}",
                             argument="vertices")
        w = np.asarray(self.weights, dtype=np.float64)
        if w.shape != (len(v), n) or np.any(w < 0) or not np.all(np.isfinite(w)):
            raise InputError(f"expected non-negative ({len(v)}, {n}) weights",
                             argument="weights")
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", np.asarray(self.faces, dtype=np.int64))
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "weights", w)


def _parent_first_order(names: list[str], parent_names: list[str | None]) -> list[int]:
    index = {n: i for i, n in enumerate(names)}
    order: list[int] = []
    state = [0] * len(names)  # 0 new, 1 visiting, 2 done
    for start in range(len(names)):
        stack = [start]
        while stack:
            i = stack[-1]
            p = parent_names[i]
            if state[i] == 2:
                stack.pop()
            elif p is not None and state[index[p]] != 2:
                if state[index[p]] == 1:
                    raise InputError(f"bone hierarchy has a cycle through {names[i]!r}",
                                     argument="parents")
                state[i] = 1
                stack.append(index[p])
            else:
                state[i] = 2
                order.append(i)
                stack.pop()
    return order


def make_source_rig(names: list[str], parent_names: list[str | None], heads: np.ndarray,
                    tails: np.ndarray, vertices: np.ndarray, faces: np.ndarray,
                    weights: np.ndarray) -> SourceRig:
    """A :class:`SourceRig` from bones in any order (reordered so parents come first)."""
    order = _parent_first_order(list(names), list(parent_names))
    new_index = {names[i]: k for k, i in enumerate(order)}
    parents = [-1 if parent_names[i] is None else new_index[parent_names[i]] for i in order]
    return SourceRig(tuple(names[i] for i in order), np.asarray(parents, dtype=np.int64),
                     np.asarray(heads)[order], np.asarray(tails)[order], vertices, faces,
                     np.asarray(weights)[:, order])


def canonical_bone_of_source(rig: SourceRig, mapping: JointMapping) -> np.ndarray:
    """(B,) int64: the canonical joint whose bone takes each source bone's skin weights.

    A source bone mapped to a canonical joint gives its weights to that joint's bone; any other
    bone to its nearest mapped ancestor (fingers -> wrist, face -> head, twist and second
    segments -> their segment's start joint); bones mapped to chain ends (which have no skin)
    go to the end's parent; bones with no mapped ancestor go to the root (pelvis).
    """
    canon = canonical_skeleton()
    direct: dict[str, int] = {}
    # End joints first so a bone mapped both to an end and to a real joint keeps the real one.
    for cname, sname in sorted(mapping.mapping.items(), key=lambda kv: kv[0] not in END_JOINTS):
        j = canon.index(cname)
        direct[sname] = int(canon.parents[j]) if cname in END_JOINTS else j
    out = np.zeros(len(rig.names), dtype=np.int64)
    for b, name in enumerate(rig.names):
        p = rig.parents[b]
        out[b] = direct.get(name, out[p] if p >= 0 else 0)
    return out


def _chain_end(rig: SourceRig, bone: int) -> int:
    """Follow single-child links down from ``bone`` to the end of its digit or chain."""
    children: dict[int, list[int]] = {}
    for b, p in enumerate(rig.parents):
        children.setdefault(int(p), []).append(b)
    while len(children.get(bone, ())) == 1:
        bone = children[bone][0]
    return bone


def canonical_rest_positions(rig: SourceRig, mapping: JointMapping) -> np.ndarray:
    """(24, 3) float64: canonical joint rest positions read off the source rig.

    Mapped joints sit at their source bone's head. A chain end (head_top, hands, toes) mapped
    to a bone sits at the tail of that bone's digit (``finger3-1`` -> tip of ``finger3-3``,
    ``LeftToeBase`` -> its tail); unmapped, at the tail of its parent's bone (the head bone's
    tail for head_top). Other unmapped joints sit half-way between parent and primary child.
    """
    canon = canonical_skeleton()
    index = {n: i for i, n in enumerate(rig.names)}
    pos = np.full((len(canon), 3), np.nan)
    for cname, sname in mapping.mapping.items():
        if sname not in index:
            raise InputError(f"mapping gives source bone {sname!r} for {cname!r}, which the rig "
                             "lacks", argument="mapping")
        b = index[sname]
        pos[canon.index(cname)] = (rig.tails[_chain_end(rig, b)] if cname in END_JOINTS
                                   else rig.heads[b])
    for j, cname in enumerate(canon.names):
        if cname in END_JOINTS and np.isnan(pos[j, 0]):
            parent_src = mapping.mapping.get(canon.names[canon.parents[j]])
            if parent_src is not None:
                pos[j] = rig.tails[index[parent_src]]
    child = canon.primary_child
    for j in range(len(canon)):
        if np.isnan(pos[j, 0]) and canon.parents[j] >= 0 and child[j] >= 0:
            pos[j] = (pos[canon.parents[j]] + pos[child[j]]) / 2
    missing = [canon.names[j] for j in range(len(canon)) if np.isnan(pos[j, 0])]
    if missing:
        raise InputError(f"cannot place canonical joints {', '.join(missing)}: no source bone "
                         "maps to them or their neighbours; pass a user mapping",
                         argument="mapping")
    return pos


def map_source_rig(rig: SourceRig, user_mapping: Mapping[str, str | None] | None = None
                   ) -> JointMapping:
    """Match the rig's bones to canonical joints by name, hierarchy and rest heights."""
    parents = rig.parents.copy()
    # The name matcher wants a single root; extra roots (glTF scenes) hang off the first.
    parents[1:][parents[1:] < 0] = 0
    offsets = rig.heads - np.where(parents[:, None] >= 0, rig.heads[parents], 0.0)
    return map_joint_names(rig.names, parents, user_mapping, offsets=offsets)


def _fill_unweighted(vertices: np.ndarray, weights: np.ndarray) -> np.ndarray:
    total = weights.sum(axis=1)
    bad = total <= 0
    if bad.all():
        raise InputError("no vertex has any skin weight", argument="weights")
    out = weights / np.where(bad, 1.0, total)[:, None]
    if bad.any():
        good = np.flatnonzero(~bad)
        _, nearest = cKDTree(vertices[good]).query(vertices[bad])
        out[bad] = out[good[nearest]]
    return out


def rig_to_canonical(rig: SourceRig, user_mapping: Mapping[str, str | None] | None = None
                     ) -> RiggedMesh:
    """Bind a mesh rigged with its own bones to the canonical skeleton.

    Parameters
    ----------
    rig : SourceRig
        The mesh with its own rig and weights.
    user_mapping : mapping of str to str or None, optional
        Canonical joint name -> source bone name (``None``: absent), overriding the automatic
        name mapping (:func:`sheetanim.motion.map_joint_names`).

    Returns
    -------
    RiggedMesh
        Canonical skeleton with rest positions on the source joints (the mesh's own pose) and
        per-vertex weights summed per canonical bone, rows normalised; vertices without any
        weight take their nearest weighted vertex's weights.
    """
    vertices = rig.vertices
    mapping = map_source_rig(rig, user_mapping)
    skeleton = canonical_skeleton().with_rest_positions(canonical_rest_positions(rig, mapping))
    assign = canonical_bone_of_source(rig, mapping)
    weights = np.zeros((len(vertices), len(skeleton)))
    for j in np.unique(assign):
        weights[:, j] = rig.weights[:, assign == j].sum(axis=1)
    return RiggedMesh(vertices, rig.faces, _fill_unweighted(vertices, weights), skeleton)


def _body_mesh(obj: ObjGroups, group: str) -> tuple[np.ndarray, np.ndarray]:
    """The faces of ``group`` (all faces when the file has no such group), reindexed."""
    if group in obj.group_faces:
        faces = obj.group_faces[group]
    else:
        faces = np.concatenate(list(obj.group_faces.values()))
    used, faces = np.unique(faces, return_inverse=True)
    return used, faces.reshape(-1, 3)


def _dense_weights(bone_weights: dict, names: list[str], used: np.ndarray, n_obj: int,
                   path: str | PathLike) -> np.ndarray:
    column = {n: i for i, n in enumerate(names)}
    row = np.full(n_obj, -1)
    row[used] = np.arange(len(used))
    out = np.zeros((len(used), len(names)))
    for bone, (verts, w) in bone_weights.items():
        if bone not in column:
            raise InputError(f"weights for bone {bone!r}, which is not in the skeleton",
                             path=path)
        if verts.max() >= n_obj:
            raise InputError(f"bone {bone!r} weights vertex {verts.max()}; the mesh has {n_obj}",
                             path=path)
        keep = row[verts] >= 0
        np.add.at(out[:, column[bone]], row[verts[keep]], w[keep])
    return out


def _grounded(vertices: np.ndarray, heads: np.ndarray, tails: np.ndarray, ground: bool):
    shift = np.array([0.0, vertices[:, 1].min(), 0.0]) if ground else np.zeros(3)
    return vertices - shift, heads - shift, tails - shift


def makehuman_source_rig(obj_path: str | PathLike, mhskel_path: str | PathLike,
                         mhw_path: str | PathLike, *, group: str = "body",
                         ground: bool = True) -> SourceRig:
    """Read a MakeHuman mesh (``base.obj``), skeleton (``.mhskel``) and weights (``.mhw``).

    Only the faces of ``group`` (the body; the rest of ``base.obj`` is helper geometry) and the
    vertices they use are kept. Decimetres become metres; with ``ground`` the mesh is lifted so
    its lowest vertex is at y = 0 (``base.obj`` is centred on the hips). Y up, facing +Z,
    A-pose rest.
    """
    obj = read_obj_groups(obj_path)
    mh = read_mhskel(mhskel_path)
    mhw = read_weights(mhw_path)
    n_obj = len(obj.vertices)

    def joint(name: str) -> np.ndarray:
        verts = mh.joints[name]
        if verts.max() >= n_obj:
            raise InputError(f"joint {name!r} uses vertex {verts.max()}; {obj_path} has {n_obj}",
                             path=mhskel_path)
        return obj.vertices[verts].mean(axis=0) * MAKEHUMAN_METRES_PER_UNIT

    names = list(mh.bone_names)
    heads = np.array([joint(b.head_joint) for b in mh.bones])
    tails = np.array([joint(b.tail_joint) for b in mh.bones])
    used, faces = _body_mesh(obj, group)
    weights = _dense_weights(mhw.bone_weights, names, used, n_obj, mhw_path)
    vertices, heads, tails = _grounded(obj.vertices[used] * MAKEHUMAN_METRES_PER_UNIT, heads,
                                       tails, ground)
    return make_source_rig(names, [b.parent for b in mh.bones], heads, tails, vertices, faces,
                           weights)


def mpfb_source_rig(obj_path: str | PathLike, rig_path: str | PathLike,
                    weights_path: str | PathLike, *, group: str = "body",
                    ground: bool = True) -> SourceRig:
    """Read ``base.obj`` rigged with an MPFB2 ``rig.<name>.json`` + ``weights.<name>.json``.

    Bone ends are the mean of a ``joint-*`` cube group of ``base.obj`` or of listed vertices;
    otherwise as :func:`makehuman_source_rig`.
    """
    obj = read_obj_groups(obj_path)
    bones = read_mpfb_rig(rig_path)
    weights_file = read_weights(weights_path)
    n_obj = len(obj.vertices)

    def where(spec, bone: str) -> np.ndarray:
        if spec.cube_name is not None:
            if spec.cube_name not in obj.group_faces:
                raise InputError(f"bone {bone!r} refers to cube group {spec.cube_name!r}, "
                                 f"which {obj_path} lacks", path=rig_path)
            verts = obj.group_vertices(spec.cube_name)
        else:
            verts = np.asarray(spec.vertex_indices)
            if verts.max() >= n_obj:
                raise InputError(f"bone {bone!r} uses vertex {verts.max()}; the mesh has "
                                 f"{n_obj}", path=rig_path)
        return obj.vertices[verts].mean(axis=0) * MAKEHUMAN_METRES_PER_UNIT

    names = [b.name for b in bones]
    heads = np.array([where(b.head, b.name) for b in bones])
    tails = np.array([where(b.tail, b.name) for b in bones])
    used, faces = _body_mesh(obj, group)
    weights = _dense_weights(weights_file.bone_weights, names, used, n_obj, weights_path)
    vertices, heads, tails = _grounded(obj.vertices[used] * MAKEHUMAN_METRES_PER_UNIT, heads,
                                       tails, ground)
    return make_source_rig(names, [b.parent for b in bones], heads, tails, vertices, faces,
                           weights)


def load_makehuman(obj_path: str | PathLike, mhskel_path: str | PathLike,
                   mhw_path: str | PathLike, *,
                   user_mapping: Mapping[str, str | None] | None = None,
                   group: str = "body", ground: bool = True) -> RiggedMesh:
    """A MakeHuman character on the canonical skeleton (see :func:`makehuman_source_rig`)."""
    return rig_to_canonical(makehuman_source_rig(obj_path, mhskel_path, mhw_path, group=group,
                                                 ground=ground), user_mapping)


def load_mpfb_rig(obj_path: str | PathLike, rig_path: str | PathLike,
                  weights_path: str | PathLike, *,
                  user_mapping: Mapping[str, str | None] | None = None,
                  group: str = "body", ground: bool = True) -> RiggedMesh:
    """``base.obj`` with an MPFB2 rig on the canonical skeleton (see :func:`mpfb_source_rig`)."""
    return rig_to_canonical(mpfb_source_rig(obj_path, rig_path, weights_path, group=group,
                                            ground=ground), user_mapping)


def _world_matrices(skin: GltfSkin) -> np.ndarray:
    world = np.empty_like(skin.node_matrices)
    done = np.zeros(len(world), dtype=bool)
    for start in range(len(world)):
        chain = []
        i = start
        while i >= 0 and not done[i]:
            chain.append(i)
            i = skin.node_parents[i]
        for k in reversed(chain):
            p = skin.node_parents[k]
            world[k] = skin.node_matrices[k] if p < 0 else world[p] @ skin.node_matrices[k]
            done[k] = True
    return world


def gltf_source_rig(skin: GltfSkin) -> SourceRig:
    """The :class:`SourceRig` of a decoded glTF skin, in its bind pose.

    Joint bind matrices are the inverses of the inverse bind matrices, carried into the scene
    by the root joint's current world transform (so a scaled or rotated armature node, as FBX
    conversions leave, still yields metres in the scene frame). A bone's tail is the head of
    its child joint (the mean of them for several; its own head for a leaf).
    """
    world = _world_matrices(skin)
    joint_of_node = {int(n): k for k, n in enumerate(skin.joints)}
    k = len(skin.joints)
    parents = []
    for n in skin.joints:
        p = skin.node_parents[n]
        while p >= 0 and int(p) not in joint_of_node:
            p = skin.node_parents[p]
        parents.append(joint_of_node[int(p)] if p >= 0 else -1)
    depth = np.zeros(k, dtype=np.int64)
    for j in range(k):
        p = parents[j]
        while p >= 0:
            depth[j] += 1
            p = parents[p]
    homog = np.c_[skin.positions, np.ones(len(skin.positions))]
    if np.allclose(skin.inverse_bind_matrices, np.eye(4)):
        # No bind matrices: the vertices are skinned by the joints' world transforms directly.
        heads = world[skin.joints, :3, 3]
        mats = world[skin.joints][skin.vertex_joints]  # (V, k, 4, 4)
        vertices = np.einsum("vk,vkab,vb->va", skin.vertex_weights, mats, homog)[:, :3]
        vertices /= np.maximum(skin.vertex_weights.sum(axis=1, keepdims=True), 1e-12)
    else:
        root = int(np.argmin(depth))
        scene = world[skin.joints[root]] @ skin.inverse_bind_matrices[root]
        bind = scene @ np.linalg.inv(skin.inverse_bind_matrices)
        heads = bind[:, :3, 3]
        vertices = (homog @ scene.T)[:, :3]
    tails = heads.copy()
    for j in range(k):
        kids = [c for c in range(k) if parents[c] == j]
        if kids:
            tails[j] = heads[kids].mean(axis=0)
    weights = np.zeros((len(vertices), k))
    rows = np.repeat(np.arange(len(vertices)), skin.vertex_joints.shape[1])
    np.add.at(weights, (rows, skin.vertex_joints.reshape(-1)), skin.vertex_weights.reshape(-1))
    names = [skin.node_names[n] for n in skin.joints]
    parent_names = [None if p < 0 else names[p] for p in parents]
    return make_source_rig(names, parent_names, heads, tails, vertices, skin.faces, weights)


def load_gltf(path: str | PathLike, *, user_mapping: Mapping[str, str | None] | None = None
              ) -> RiggedMesh:
    """Load a skinned glTF 2.0 mesh onto the canonical skeleton.

    Load a skinned glTF 2.0 mesh (``.glb``/``.gltf``; metres, Y up, facing +Z) onto the canonical
    skeleton. All triangle primitives of the mesh nodes using the first skin are merged; bone names
    are the joint nodes' names.
    """
    return rig_to_canonical(gltf_source_rig(read_gltf(path)), user_mapping)
