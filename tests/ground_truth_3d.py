"""Ground truth for the 3D characters: their own rig posed by their own clips, as rendered/ was.

The characters in ``../shared/data/characters3d`` come with model sheets rendered from their
``.glb`` (``rendered/``: Blender Workbench, flat texture colours, a thin dark object outline,
orthographic, one ortho scale and centre, the bounding box's centre, for every view, then one
crop box). This module poses the same ``.glb`` with its own skin and clips (linear blend
skinning of the skinned meshes, accessories carried by their bone nodes) and renders it the
same way: colours by pyrender (unlit, the texture as stored), the outline and a per-pixel part
image from an id pass (each face's dominant bone mapped to sheetanim's canonical bones by
:mod:`sheetanim.template.rig_import`'s own rule, then to :data:`PARTS`).

The same clip for sheetanim: the node animation in BVH form (world-aligned joint frames at the
bind pose, the character's own bone lengths) retargeted with :func:`sheetanim.motion.retarget`
onto the registered skeleton, the model sheet registered with the true joints of
``views_joints.json``. Used by ``benchmarks/bench_ground_truth.py`` and
``tests/animation/test_ground_truth.py``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.camera import Camera
from sheetanim.io.bvh import BvhData
from sheetanim.io.gltf import GltfAnimation, GltfScene, read_gltf, read_gltf_scene, trs_matrices
from sheetanim.motion import Motion, map_joint_names, retarget
from sheetanim.skeleton import CANONICAL_JOINTS
from sheetanim.template.rig_import import (
    canonical_bone_of_source,
    gltf_source_rig,
    map_source_rig,
)

#: The KayKit rigs' bones (bone head positions) as canonical sheet joints; the head, neck
#: and head top are left to joint placement (the sheet's head convention).
KAYKIT_JOINTS = {
    "pelvis": "hips", "spine": "spine", "chest": "chest",
    **{f"{side}_{joint}": f"{bone}.{side[0]}" for side in ("left", "right")
       for joint, bone in (("shoulder", "upperarm"), ("elbow", "lowerarm"),
                           ("wrist", "wrist"), ("hand", "hand"), ("hip", "upperleg"),
                           ("knee", "lowerleg"), ("ankle", "foot"), ("toe", "toes"))},
}
ROBOT_JOINTS = {
    "pelvis": "Hips", "chest": "Torso", "neck": "Neck",
    **{f"{side}_{joint}": f"{bone}.{side[0].upper()}" for side in ("left", "right")
       for joint, bone in (("shoulder", "UpperArm"), ("elbow", "LowerArm"),
                           ("wrist", "Palm2"), ("hip", "UpperLeg"), ("knee", "LowerLeg"),
                           ("ankle", "Foot"))},
}

#: Body parts measured, as canonical bones (a bone is named by the joint it starts at).
PARTS: dict[str, tuple[str, ...]] = {
    "head": ("neck", "head", "head_top"),
    "torso": ("pelvis", "spine", "chest", "left_clavicle", "right_clavicle"),
    **{f"{side}_{part}": (f"{side}_{joint}",) + extra for side in ("left", "right")
       for part, joint, extra in (
           ("upper_arm", "shoulder", ()), ("forearm", "elbow", ()),
           ("hand", "wrist", (f"{side}_hand",)), ("thigh", "hip", ()),
           ("shin", "knee", ()), ("foot", "ankle", (f"{side}_toe",)))},
}
PART_NAMES = tuple(PARTS)
#: (24,) int: part index of each canonical bone.
BONE_PART = np.array([next(k for k, bones in enumerate(PARTS.values()) if name in bones)
                      for name in CANONICAL_JOINTS])
OUTLINE_RGB = (22, 22, 24)  # rendered/'s outline, read off its pixels
#: pyrender's offscreen renderers by frame size, kept to the process's end: deleting one
#: terminates the EGL display sheetanim's FrameRenderer shares.
_OFFSCREEN: dict[tuple[int, int], object] = {}


def srgb_from_linear(linear: np.ndarray) -> np.ndarray:
    """sRGB of linear [0, 1] values (a material's colour factor as Blender displays it)."""
    c = np.clip(np.asarray(linear, np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def _parent_first(parents: np.ndarray) -> list[int]:
    order, seen = [], set()
    for start in range(len(parents)):
        chain = []
        i = start
        while i >= 0 and i not in seen:
            chain.append(i)
            i = int(parents[i])
        for k in reversed(chain):
            seen.add(k)
            order.append(k)
    return order


def _rotations(worlds: np.ndarray) -> np.ndarray:
    """(..., 3, 3): the rotation of (..., 4, 4) transforms, their scale divided out."""
    m = worlds[..., :3, :3]
    return m / np.linalg.norm(m, axis=-2, keepdims=True)


@dataclass(frozen=True, eq=False)
class Character:
    """One character of ``characters3d``: its scene, clips, model sheet and camera record.

    Parameters
    ----------
    name : str
        Folder name (``kaykit_knight``).
    folder : Path
    scene : GltfScene
    record : dict
        ``rendered/views_joints.json``.
    sheet_joints : dict of str to str
        Canonical joint -> bone whose head is that joint on the sheet.
    """

    name: str
    folder: Path
    scene: GltfScene
    record: dict
    sheet_joints: dict[str, str]

    @classmethod
    def load(cls, folder: Path) -> Character:
        """Read a character folder (its one ``.glb`` and ``rendered/views_joints.json``)."""
        glb = sorted(folder.glob("*.glb"))[0]
        record = json.loads((folder / "rendered" / "views_joints.json").read_text())
        joints = ROBOT_JOINTS if "robot" in folder.name else KAYKIT_JOINTS
        return cls(folder.name, folder, read_gltf_scene(glb), record, joints)

    @property
    def sheet_path(self) -> Path:
        return next((self.folder / "rendered").glob("*_model_sheet_front_side.png"))

    def crop(self, view: str) -> np.ndarray:
        """(H, W, 4) uint8 RGBA: the provided render of ``view`` (front, side, back)."""
        path = next((self.folder / "rendered").glob(f"*_{view}_crop_rgba.png"))
        return cv2.cvtColor(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGRA2RGBA)

    def clip(self, name: str) -> GltfAnimation:
        """The clip called ``name``, or the one whose name ends with it (``Robot_Dance``)."""
        found = [a for a in self.scene.animations if a.name == name or a.name.endswith(name)]
        if not found:
            raise KeyError(f"{self.name} has no clip {name!r}")
        return found[0]

    @cached_property
    def visible(self) -> tuple[int, ...]:
        """Indices of the primitives rendered/ showed (its hidden meshes left out)."""
        hidden = set(self.record.get("hidden_meshes", ()))
        return tuple(k for k, p in enumerate(self.scene.primitives)
                     if self.scene.node_names[p.node] not in hidden)

    @cached_property
    def _order(self) -> list[int]:
        return _parent_first(self.scene.node_parents)

    def node_worlds(self, clip: GltfAnimation | None = None, time: float = 0.0) -> np.ndarray:
        """(N, 4, 4) float64: every node's world transform at ``time`` of ``clip``.

        The rest TRS where no channel of the clip drives a property (``clip`` None: rest).
        """
        s = self.scene
        trs = {"translation": s.translations.copy(), "rotation": s.rotations.copy(),
               "scale": s.scales.copy()}
        for channel in clip.channels if clip is not None else ():
            trs[channel.path][channel.node] = channel.sample(time)
        local = trs_matrices(trs["translation"], trs["rotation"], trs["scale"])
        world = np.empty_like(local)
        for i in self._order:
            p = s.node_parents[i]
            world[i] = local[i] if p < 0 else world[p] @ local[i]
        return world

    def posed(self, worlds: np.ndarray, primitive: int) -> np.ndarray:
        """(V, 3) float64: a primitive's vertices posed by ``worlds`` (skinned: LBS)."""
        s = self.scene
        p = s.primitives[primitive]
        if not p.skinned:
            m = worlds[p.node]
            return p.positions @ m[:3, :3].T + m[:3, 3]
        joints = worlds[s.skin_joints] @ s.inverse_bind_matrices
        w = p.weights / np.maximum(p.weights.sum(axis=1, keepdims=True), 1e-12)
        m = np.einsum("vk,vkij->vij", w, joints[p.joints])
        return np.einsum("vij,vj->vi", m[:, :3, :3], p.positions) + m[:, :3, 3]

    @cached_property
    def node_bones(self) -> np.ndarray:
        """(N,) int64: the canonical bone moving each node: its own or its nearest joint
        ancestor's, by rig_import's rule (a bone's weights go to its mapped ancestor)."""
        s = self.scene
        rig = gltf_source_rig(read_gltf(sorted(self.folder.glob("*.glb"))[0]))
        assign = canonical_bone_of_source(rig, map_source_rig(rig, self.sheet_joints))
        by_name = dict(zip(rig.names, assign, strict=True))
        out = np.zeros(len(s.node_names), dtype=np.int64)
        joint_nodes = {int(n) for n in s.skin_joints}
        for i in self._order:
            p = s.node_parents[i]
            if i in joint_nodes and s.node_names[i] in by_name:
                out[i] = by_name[s.node_names[i]]
            elif p >= 0:
                out[i] = out[p]
        return out

    def face_parts(self, primitive: int) -> np.ndarray:
        """(T,) int64: part index of each face (its vertices' most common dominant bone)."""
        s = self.scene
        p = s.primitives[primitive]
        if not p.skinned:
            return np.full(len(p.faces), BONE_PART[self.node_bones[p.node]])
        dominant = p.joints[np.arange(len(p.joints)), np.argmax(p.weights, axis=1)]
        parts = BONE_PART[self.node_bones[s.skin_joints[dominant]]][p.faces]
        # Two corners agreeing win; else the first corner's.
        return np.where(parts[:, 1] == parts[:, 2], parts[:, 1], parts[:, 0])

    # ----------------------------------------------------------------- cameras

    @property
    def metres_per_pixel(self) -> float:
        """The renders' scale: metres per pixel of the 1024 px frames (and the crops)."""
        return float(self.record["ortho_scale_m"]) / float(self.record["resolution"])

    def gltf_point(self, blender: np.ndarray) -> np.ndarray:
        """(..., 3): Blender world metres (Z up, facing -Y) in the glTF frame (Y up, +Z)."""
        b = np.asarray(blender, np.float64)
        return np.stack([b[..., 0], b[..., 2], -b[..., 1]], axis=-1)

    def sheet_camera(self, azimuth_deg: float = 0.0, scale: float = 1.0) -> Camera:
        """The camera of rendered/'s crops at ``azimuth_deg`` (0 front, 90 side), glTF world.

        Centred on the rest pose's bounding box like every view of rendered/, cropped to its
        crop box; ``scale`` frame pixels per crop pixel.
        """
        lo, hi = (self.gltf_point(self.record[k]) for k in ("bbox_min_m", "bbox_max_m"))
        res = int(self.record["resolution"])
        x0, y0, x1, y1 = self.record["crop_box_px"]
        size = max(1, round(res * scale))
        full = Camera.orthographic_view((lo + hi) / 2, self.metres_per_pixel * res / 2,
                                        azimuth_deg, width=size, height=size,
                                        depth_range=40.0 * float(np.max(hi - lo)))
        return full.cropped([round(v * scale) for v in (x0, y0, x1, y1)])

    def joint_node(self, name: str) -> int:
        """The node of the skin joint called ``name`` (mesh nodes may share bone names)."""
        return next(int(n) for n in self.scene.skin_joints if self.scene.node_names[n] == name)

    def hip_centre(self, worlds: np.ndarray) -> np.ndarray:
        """(3,): the middle of the two hip joints (the thigh bones' heads), glTF world."""
        hips = [self.joint_node(self.sheet_joints[f"{s}_hip"]) for s in ("left", "right")]
        return worlds[hips, :3, 3].mean(axis=0)

    # ----------------------------------------------------------------- motion

    def clip_as_bvh(self, clip: GltfAnimation, fps: float) -> BvhData:
        """The clip on the skin's joints in BVH form, world-aligned at the rest pose.

        Offsets are the rest pose's joint-to-joint vectors (glTF metres), every joint has
        position and ZXY rotation channels, so the BVH's forward kinematics reproduces the
        clip's joint positions exactly and its zero pose is the rest (bind) pose.
        """
        s = self.scene
        frames = int(np.floor(clip.duration * fps + 1e-6)) + 1
        worlds = np.stack([self.node_worlds(clip, f / fps) for f in range(frames)])
        rest = self.node_worlds()
        nodes = [int(n) for n in s.skin_joints]
        nodes = [n for n in self._order if n in set(nodes)]
        slot = {n: k for k, n in enumerate(nodes)}
        parents = []
        for n in nodes:
            p = s.node_parents[n]
            while p >= 0 and p not in slot:
                p = s.node_parents[p]
            parents.append(slot.get(int(p), -1))
        parents = np.asarray(parents)
        pos, rest_pos = worlds[:, nodes][..., :3, 3], rest[nodes, :3, 3]
        turn = _rotations(worlds[:, nodes]) @ np.swapaxes(_rotations(rest[nodes]), -1, -2)
        has_parent = parents >= 0
        par = np.where(has_parent, parents, 0)
        offsets = np.where(has_parent[:, None], rest_pos - rest_pos[par], rest_pos)
        parent_turn = np.where(has_parent[None, :, None, None], turn[:, par], np.eye(3))
        local = np.swapaxes(parent_turn, -1, -2) @ turn
        moved = np.where(has_parent[None, :, None], pos - pos[:, par], pos)
        translation = np.einsum("fjik,fji->fjk", parent_turn, moved)  # parent_turn^T @ moved
        channel_values = np.where(has_parent[None, :, None], translation - offsets, translation)
        euler = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_euler("ZXY", degrees=True)
        motion = np.concatenate([channel_values, euler.reshape(frames, len(nodes), 3)], axis=2)
        channels = (("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
                     "Yrotation"),) * len(nodes)
        return BvhData(tuple(s.node_names[n] for n in nodes), parents, offsets, channels,
                       np.full((len(nodes), 3), np.nan), 1.0 / fps,
                       motion.reshape(frames, -1), path=f"{self.name}:{clip.name}")

    def sheetanim_motion(self, clip: GltfAnimation, skeleton, fps: float = 30.0) -> Motion:
        """The clip retargeted onto ``skeleton`` (the registered one), at ``fps``.

        The joints are matched by sheetanim's own name matching, as for a user's BVH (the
        KayKit rigs have no neck bone: it takes their chest), except the limbs, taken from
        :attr:`sheet_joints` (the robot's feet are IK bones beside its legs, which the
        matcher takes for its knees), and trunk joints it finds no bone for.
        """
        bvh = self.clip_as_bvh(clip, fps)
        found = map_joint_names(bvh.names, bvh.parents, offsets=bvh.offsets).mapping
        given = {k: v for k, v in self.sheet_joints.items() if k.startswith(("left_", "right_"))
                 or (k not in found and v not in found.values())}
        mapping = map_joint_names(bvh.names, bvh.parents, given, offsets=bvh.offsets)
        return retarget(bvh, skeleton, mapping).motion


@dataclass(frozen=True, eq=False)
class TruthFrame:
    """The character posed at one moment, seen through one camera.

    Parameters
    ----------
    image : (H, W, 4) uint8
        Straight RGBA: flat colours, the outline, transparent background.
    parts : (H, W) int16
        Part index (:data:`PART_NAMES`) seen at each pixel, -1 background.
    """

    image: np.ndarray
    parts: np.ndarray


class TruthRenderer:
    """Renders a :class:`Character` as rendered/ did: pyrender for colours, an id pass for
    parts and the object outline (sheetanim's rasteriser: exact ids, no multisampling).

    Parameters
    ----------
    character : Character
    renderer : sheetanim.render.FrameRenderer
        The id pass's rasteriser.
    """

    def __init__(self, character: Character, renderer) -> None:
        import pyrender

        self.character, self.renderer, self._pyrender = character, renderer, pyrender
        self._materials = [self._material(character.scene.primitives[k])
                           for k in character.visible]
        self._parts = [character.face_parts(k) for k in character.visible]

    def _material(self, primitive):
        pr = self._pyrender
        colour = np.append(srgb_from_linear(primitive.base_colour[:3]),
                           primitive.base_colour[3])
        texture = None
        if primitive.texture is not None:
            rgb = cv2.cvtColor(cv2.imdecode(np.frombuffer(primitive.texture, np.uint8),
                                            cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
            texture = pr.Texture(source=rgb, source_channels="RGB")
        return pr.MetallicRoughnessMaterial(baseColorFactor=colour, baseColorTexture=texture,
                                            doubleSided=True)

    def render(self, worlds: np.ndarray, camera: Camera) -> TruthFrame:
        """The character posed by node ``worlds`` (:meth:`Character.node_worlds`)."""
        pr = self._pyrender
        c = self.character
        posed = [c.posed(worlds, k) for k in c.visible]
        scene = pr.Scene(bg_color=(0, 0, 0, 0), ambient_light=(1, 1, 1))
        for k, vertices, material in zip(c.visible, posed, self._materials, strict=True):
            p = c.scene.primitives[k]
            uv = np.column_stack([p.uv[:, 0], 1.0 - p.uv[:, 1]])  # glTF's v runs down
            scene.add(pr.Mesh([pr.Primitive(vertices, texcoord_0=uv, indices=p.faces,
                                            material=material)]))
        cam = pr.OrthographicCamera(camera.xmag, camera.ymag, znear=max(camera.znear, 1e-3),
                                    zfar=camera.zfar)
        scene.add(cam, pose=np.asarray(camera.pose))
        size = (camera.width, camera.height)
        if size not in _OFFSCREEN:
            _OFFSCREEN[size] = pr.OffscreenRenderer(*size)
        rgba, _ = _OFFSCREEN[size].render(
            scene, flags=pr.RenderFlags.FLAT | pr.RenderFlags.RGBA)
        objects, parts = self._ids(posed, camera)
        image = np.array(rgba, np.uint8)
        image[self._outline(objects)] = (*OUTLINE_RGB, 255)
        return TruthFrame(image, parts)

    def _ids(self, posed: list[np.ndarray], camera: Camera) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) object index and part index per pixel, -1 background."""
        faces, codes, offset = [], [], 0
        for k, (vertices, parts) in enumerate(zip(posed, self._parts, strict=True)):
            faces.append(self.character.scene.primitives[self.character.visible[k]].faces
                         + offset)
            codes.append(k * len(PART_NAMES) + parts)
            offset += len(vertices)
        buffers = self.renderer.render(np.concatenate(posed), np.concatenate(faces),
                                       np.concatenate(codes), camera)
        ids = np.asarray(buffers.bone_ids, np.int64)
        seen = ids >= 0
        objects = np.where(seen, ids // len(PART_NAMES), -1)
        return objects, np.where(seen, ids % len(PART_NAMES), -1).astype(np.int16)

    def _outline(self, objects: np.ndarray) -> np.ndarray:
        """(H, W) bool: covered pixels next to the background (rendered/ has no lines
        between objects)."""
        padded = np.pad(objects, 1, constant_values=-1)
        edge = np.zeros(objects.shape, bool)
        h, w = objects.shape
        for dy, dx in ((0, 1), (2, 1), (1, 0), (1, 2)):
            edge |= padded[dy:dy + h, dx:dx + w] < 0
        return edge & (objects >= 0)


def sheet_view_joints(record: dict, names: dict[str, str], views) -> dict:
    """ViewJoints of the front and side views from a ``views_joints.json`` record.

    Its pixels are the crop's; on the model sheet the side crop is right of the front one.
    """
    from sheetanim.sheet import ViewJoints

    x0, _, x1, _ = record["crop_box_px"]
    out = {}
    for offset, view in ((0, "front"), (x1 - x0, "side")):
        if view not in views:
            continue
        bones = record["views"][view]["joints_px"]
        positions = np.full((len(CANONICAL_JOINTS), 2), np.nan)
        for joint, bone in names.items():
            if bone in bones:
                x, y = bones[bone]["head_crop"]
                positions[CANONICAL_JOINTS.index(joint)] = (x + offset, y)
        out[view] = ViewJoints(view, CANONICAL_JOINTS, positions)
    return out


def _alpha_views(character: Character, image_size: tuple[int, int], source: str) -> dict:
    """SheetViews whose masks are the crops' alpha (for sheets the tracer refuses)."""
    from sheetanim.sheet import SheetView

    out = {}
    for k, view in enumerate(("front", "side")):
        mask = character.crop(view)[..., 3] >= 128
        h, w = mask.shape
        contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_NONE)
        points = max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64) + 0.5
        points[:, 0] += k * w
        x, y = points[:, 0], points[:, 1]
        if 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) > 0:
            points = points[::-1].copy()  # counter-clockwise on screen
        out[view] = SheetView(view, np.array(image_size), np.array([k * w, 0, (k + 1) * w, h]),
                              mask, points, source)
    return out


def register_character(character: Character, renderer):
    """``(project, sheet image, traced)``: the model sheet registered on its true joints.

    The sheet is the front and side crops side by side (split in half); the joints are the
    bone heads of :attr:`Character.sheet_joints` from ``views_joints.json``, so only
    registration, binding and rendering are measured. Where the tracer refuses the sheet
    (it splits the mage and the robot into several figures: light fills with a faint
    outline read as paper), the views' masks are the crops' alpha and ``traced`` is False.
    """
    from sheetanim.errors import InputError
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.project import Project
    from sheetanim.registration import register_sheet
    from sheetanim.sheet import trace_views

    image = read_sheet_image(character.sheet_path)
    half = image.shape[1] // 2
    boxes = {"front": (0, 0, half, image.shape[0]), "side": (half, 0, 2 * half, image.shape[0])}
    source = str(character.sheet_path)
    try:
        views, traced = trace_views(image, views=("front", "side"), boxes=boxes,
                                    source=source), True
    except InputError:
        views, traced = _alpha_views(character, (image.shape[1], image.shape[0]), source), False
    joints = sheet_view_joints(character.record, character.sheet_joints, views)
    reg = register_sheet(views, joints, renderer=renderer)
    project = Project(character.name, dict(views), joints, registration=reg.to_record(),
                      registered_mesh=reg.mesh)
    return project, image, traced
