"""Sheets with true joints, for testing and benchmarking automatic joint placement.

Read from the shared data (the 3D characters' renders with ``views_joints.json``,
AnimatedDrawings' char1-4 with ``char_cfg.yaml``), the bundled example and the example
generator. Errors are measured on :data:`EVALUATED` joints as a share of the figure's height.
The sheet's ``head`` joint sits ``_HEAD_ALONG_HEAD`` of the way from the neck to the head top;
a truth that gives the neck and the head top (the generator, the 3D renders) has its ``head``
put there by the same rule, so the convention is measured alike everywhere.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sheetanim.sheet import REQUIRED_SHEET_JOINTS, SheetView, ViewJoints, trace_views
from sheetanim.sheet._joint_placement import _HEAD_ALONG_HEAD
from sheetanim.skeleton import CANONICAL_JOINTS

#: Joints whose placement is measured (the ones a sheet must have).
EVALUATED: tuple[str, ...] = REQUIRED_SHEET_JOINTS
#: The humanoid 3D characters of the shared data, with their file stems.
CHARACTERS: dict[str, str] = {"kaykit_knight": "knight", "kaykit_mage": "mage",
                              "kaykit_barbarian": "barbarian", "quaternius_robot": "robot"}
#: AnimatedDrawings' humanoid front views.
DRAWINGS: tuple[str, ...] = ("char1", "char2", "char3", "char4")
# A side-view joint whose bone from its parent projects shorter than this share of the height
# points at the camera (T-pose arms): it hides behind its own limb and is not measured.
_FORESHORTENED = 0.03
_PARENTS = {"left_elbow": "left_shoulder", "right_elbow": "right_shoulder",
            "left_wrist": "left_elbow", "right_wrist": "right_elbow"}
# views_joints.json bone per canonical joint: (bone, 'head' or 'tail'), {side} = l / r or L / R.
_KAYKIT = {"pelvis": ("hips", "head"), "neck": ("head", "head"),
           "{s}_shoulder": ("upperarm.{k}", "head"), "{s}_elbow": ("lowerarm.{k}", "head"),
           "{s}_wrist": ("wrist.{k}", "head"), "{s}_hip": ("upperleg.{k}", "head"),
           "{s}_knee": ("lowerleg.{k}", "head"), "{s}_ankle": ("foot.{k}", "head")}
_QUATERNIUS = {"pelvis": ("Hips", "head"), "neck": ("Neck", "tail"),
               "{s}_shoulder": ("UpperArm.{K}", "head"), "{s}_elbow": ("LowerArm.{K}", "head"),
               "{s}_wrist": ("LowerArm.{K}", "tail"), "{s}_hip": ("UpperLeg.{K}", "head"),
               "{s}_knee": ("LowerLeg.{K}", "head"), "{s}_ankle": ("LowerLeg.{K}", "tail")}


@dataclass(frozen=True, eq=False)
class TruthCase:
    """One view with its true joints.

    Parameters
    ----------
    sheet : str
        Name of the sheet (e.g. ``'kaykit_knight'``).
    view : SheetView
    truth : ViewJoints
        True joints, source-image pixels; NaN rows where the truth has none.
    evaluated : tuple of str
        Joints measured on this view.
    """

    sheet: str
    view: SheetView
    truth: ViewJoints
    evaluated: tuple[str, ...]

    def errors(self, placed: ViewJoints) -> dict[str, float]:
        """Distance of each evaluated joint from the truth, share of the figure's height."""
        height = max(self.view.height_px, 1.0)
        return {n: float(np.linalg.norm(placed.get(n) - self.truth.get(n)) / height)
                for n in self.evaluated}


def mask_view(name: str, mask: np.ndarray, source: str) -> SheetView:
    """A view whose silhouette is the largest component of ``mask``, cut to its box."""
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8))
    mask = labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    ys, xs = np.nonzero(mask)
    box = (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    contour = max(contours, key=cv2.contourArea)[:, 0].astype(np.float64)
    return SheetView(name, (mask.shape[1], mask.shape[0]), box,
                     mask[box[1]:box[3], box[0]:box[2]], contour, source=source)


def _head_top(view: SheetView, neck: np.ndarray) -> np.ndarray:
    """The silhouette's top in the neck's column (source pixels)."""
    col = int(np.clip(neck[0] - view.box[0], 0, view.mask.shape[1] - 1))
    rows = np.flatnonzero(view.mask[:, col])
    return np.array([neck[0], rows[0] + view.box[1]], dtype=np.float64)


def _with_head(joints: dict[str, np.ndarray], view: SheetView) -> dict[str, np.ndarray]:
    neck = joints["neck"]
    top = joints.get("head_top", _head_top(view, neck))
    return {**joints, "head": neck + _HEAD_ALONG_HEAD * (top - neck)}


def _as_view_joints(view: str, joints: dict[str, np.ndarray]) -> ViewJoints:
    return ViewJoints(view, CANONICAL_JOINTS,
                      np.array([joints.get(n, (np.nan, np.nan)) for n in CANONICAL_JOINTS]))


def _visible(view: str, joints: dict[str, np.ndarray], height: float) -> tuple[str, ...]:
    if view == "front":
        return EVALUATED
    return tuple(n for n in EVALUATED if n not in _PARENTS or np.linalg.norm(
        joints[n] - joints[_PARENTS[n]]) >= _FORESHORTENED * height)


def character_cases(folder: Path) -> list[TruthCase]:
    """Front and side view of one rendered 3D character (``characters3d/<name>``)."""
    stem = CHARACTERS[folder.name]
    record = json.loads((folder / "rendered" / "views_joints.json").read_text())
    table, keys = (_QUATERNIUS, ("L", "R")) if stem == "robot" else (_KAYKIT, ("l", "r"))
    out = []
    for view_name in ("front", "side"):
        path = folder / "rendered" / f"{stem}_{view_name}_crop_rgba.png"
        rgba = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        view = mask_view(view_name, rgba[..., 3] > 127, str(path))
        bones = record["views"][view_name]["joints_px"]
        joints = {}
        for pattern, (bone, end) in table.items():
            for side, key in zip(("left", "right"), keys, strict=True):
                name = bone.format(k=key, K=key)
                joints[pattern.format(s=side)] = np.array(bones[name][f"{end}_crop"], float)
        joints = _with_head(joints, view)
        out.append(TruthCase(folder.name, view, _as_view_joints(view_name, joints),
                             _visible(view_name, joints, view.height_px)))
    return out


def drawing_case(folder: Path) -> TruthCase:
    """An AnimatedDrawings drawing's front view (its mask) with its ``char_cfg.yaml`` joints."""
    from sheetanim.io.joints_file import read_joints_file

    mask = cv2.imread(str(folder / "mask.png"), cv2.IMREAD_GRAYSCALE) > 127
    view = mask_view("front", mask, str(folder / "mask.png"))
    truth = read_joints_file(folder / "char_cfg.yaml", fix_swaps=True)["front"]
    return TruthCase(folder.name, view, truth, EVALUATED)


def generated_cases(name: str, image: np.ndarray, joints: dict[str, ViewJoints]
                    ) -> list[TruthCase]:
    """The views traced from a generated (or the bundled) sheet with its true joints."""
    views = trace_views(image, views=tuple(joints))
    out = []
    for view_name, view in views.items():
        true = {n: p for n in CANONICAL_JOINTS if (p := joints[view_name].get(n)) is not None}
        true = _with_head(true, view)
        out.append(TruthCase(name, view, _as_view_joints(view_name, true),
                             _visible(view_name, true, view.height_px)))
    return out


def example_cases(root: Path) -> list[TruthCase]:
    """The bundled example (``examples/hero_sheet.png`` with ``hero_joints.json``)."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image

    image = read_sheet_image(root / "examples" / "hero_sheet.png")
    return generated_cases("hero (example)", image,
                           read_joints_file(root / "examples" / "hero_joints.json"))


def shared_cases(data: Path) -> list[TruthCase]:
    """Every humanoid sheet of the shared data: the 3D characters, then the drawings."""
    out = []
    for name in CHARACTERS:
        if (data / "characters3d" / name).is_dir():
            out += character_cases(data / "characters3d" / name)
    for name in DRAWINGS:
        folder = data / "drawings" / "animateddrawings" / name
        if folder.is_dir():
            out.append(drawing_case(folder))
    return out
