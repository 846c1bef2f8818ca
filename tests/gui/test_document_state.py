"""The application's document state without Qt: opening, editing, snapshots, saving.

Plain pytest: no window, no event loop; the module itself never imports Qt.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from sheetanim_gui.colour_layer import brush_patch
from sheetanim_gui.document_state import DRAWN_STYLE, DocumentState, new_project

from sheetanim.appearance import FrameDetail
from sheetanim.errors import InputError
from sheetanim.io.bvh import read_bvh
from sheetanim.io.project_file import load_project
from sheetanim.motion import SkeletonEdit
from sheetanim.strokes import Stroke

REPO = Path(__file__).resolve().parents[2]
SHEET = REPO / "examples" / "hero_sheet.png"
JOINTS = REPO / "examples" / "hero_joints.json"
WALK = REPO / "motions" / "walk.bvh"
LEGACY = REPO / "tests" / "data" / "legacy_project" / "legacy.sheetanim"


@pytest.fixture(scope="module")
def hero():
    """The example sheet traced into a new project (front and side, joints file)."""
    return new_project(SHEET, joints=JOINTS)


def test_the_state_module_imports_no_qt():
    code = ("import sys, sheetanim_gui.document_state; "
            "print(sorted(m for m in sys.modules if m.startswith(('PySide6', 'shiboken'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=REPO)
    assert out.stdout.strip() == "[]"


def test_a_new_state_is_empty():
    state = DocumentState()
    assert not state.is_open and state.frame_count() == 0 and state.motion() is None
    with pytest.raises(InputError, match="no project is open"):
        state.snapshot()


def test_edits_show_in_the_snapshot_and_survive_a_save(hero, tmp_path):
    state = DocumentState()
    state.open(hero)
    assert state.is_open and state.path is None and state.style == DRAWN_STYLE
    assert [s.views for s in state.sheets] == [("front", "side")]
    sheet = state.sheet_of("side")
    assert state.colours[sheet.key].shape == (sheet.height, sheet.width, 4)
    assert not state.colours[sheet.key].any() and state.view_strokes("strokes", "front") == []

    head = state.joint_position("front", "head")
    state.set_joint("front", "head", head + [3.0, -2.0])
    stroke = Stroke.from_points([[100.0, 120.0], [140.0, 150.0], [170.0, 160.0]], width=4.0)
    detail = Stroke.from_points([[300.0, 80.0], [310.0, 90.0]])
    state.insert_stroke("strokes", "front", None, stroke)
    state.insert_stroke("details", "side", None, detail)
    patch = brush_patch(state.colours[sheet.key], [[60.0, 70.0], [90.0, 75.0]], 5.0,
                        (200, 30, 20, 255))
    state.apply_patch(sheet.key, patch, undo=False)
    state.style = "sketchy"

    layers = state.snapshot().layers
    assert layers.strokes["front"] == (stroke,) and layers.details["side"] == (detail,)
    assert layers.style == "sketchy" and list(layers.paint) == [sheet.key]
    np.testing.assert_array_equal(layers.paint[sheet.key], state.colours[sheet.key])
    assert state.snapshot().joints["front"].get("head").tolist() == (head + [3, -2]).tolist()

    saved = state.save(tmp_path / "hero")
    assert saved == tmp_path / "hero.sheetanim" and state.path == saved
    assert state.project.name == "hero" and state.sheets[0].path.startswith(str(saved))
    again = DocumentState()
    again.open(load_project(saved), saved)
    np.testing.assert_allclose(again.view_strokes("strokes", "front")[0].points,
                               stroke.points, atol=1e-3)
    assert len(again.view_strokes("details", "side")) == 1 and again.style == "sketchy"
    np.testing.assert_array_equal(again.colours[sheet.key], state.colours[sheet.key])

    # Undo of the patch and of the strokes, as the undo stack does.
    state.apply_patch(sheet.key, patch, undo=True)
    state.remove_stroke("strokes", "front", stroke)
    assert not state.colours[sheet.key].any() and state.view_strokes("strokes", "front") == []
    assert state.snapshot().layers.paint == {}


def test_bad_actions_are_refused_before_anything_changes(hero):
    state = DocumentState()
    state.open(hero)
    with pytest.raises(InputError, match="no joint 'tail'"):
        state.joint_position("front", "tail")
    with pytest.raises(InputError, match="no joint"):
        state.joint_position("back", "head")
    with pytest.raises(InputError, match="expected a layer"):
        state.check_stroke_target("colours", "front")
    with pytest.raises(InputError, match="needs a loaded motion"):
        state.edits_with(SkeletonEdit(0, "head", (0.0, 1.6, 0.0)))
    with pytest.raises(InputError, match="no motion is loaded"):
        state.motion_with_mapping("head", None)
    with pytest.raises(InputError, match="FrameRedraw or FrameDetail"):
        state.frame_drawings_with("a stroke")
    assert state.frame_drawings_without_redraws(0) is None and state.edits == ()


def test_a_motion_its_frame_and_corrections(hero):
    state = DocumentState()
    state.open(hero)
    walk = state.motion_with(WALK, read_bvh(WALK))
    state.set_motion(walk)
    frames = state.frame_count()
    assert frames == state.motion().frames > 10 and state.clamped_frame(10_000) == frames - 1
    state.frame = 12
    wrist = state.motion().skeleton.index("left_wrist")
    target = state.motion().positions[12, wrist] + [0.0, 0.1, 0.05]
    edit = SkeletonEdit(12, "left_wrist", target)
    state.edits = state.edits_with(edit)
    np.testing.assert_allclose(state.motion().positions[12, wrist], target, atol=1e-6)
    np.testing.assert_allclose(state.base_motion().positions[:12], state.motion().positions[:12])
    corrected = state.motion()
    assert state.motion() is corrected  # cached until the motion or the corrections change
    remapped = state.motion_with_mapping("left_toe", None)
    assert remapped.overrides == {"left_toe": None} and remapped.bvh is walk.bvh
    with pytest.raises(InputError, match="no source joint found for head"):
        state.motion_with_mapping("head", None)
    layers = state.snapshot().layers
    assert layers.edits == (edit,) and layers.motion.path == str(WALK)
    assert layers.motion.frame == 12
    with pytest.raises(InputError, match="registered character"):
        state.frame_drawings_with(FrameDetail(2, _empty_bound()))


def _empty_bound():
    from sheetanim.appearance import BoundDetails

    return BoundDetails("frame 2", [], [], np.zeros((0, 3)), np.zeros((0, 3)), [], [],
                        np.zeros((0, 4)), 100.0)


def test_a_project_saved_before_typed_layers_opens(tmp_path):
    folder = shutil.copytree(LEGACY, tmp_path / "legacy.sheetanim")
    state = DocumentState()
    state.open(load_project(folder), folder)
    assert state.style == "sketchy" and len(state.edits) == 2
    assert len(state.view_strokes("strokes", "front")) == 1
    assert len(state.view_strokes("details", "front")) == 1
    assert len(state.frame_drawings.redraws) == 1 and len(state.frame_drawings.details) == 1
    painted = state.colours["front"]
    assert painted.shape == (120, 240, 4) and painted[..., 3].any()
    # Its BVH (motions/walk.bvh beside the project) is not there: the project opens without.
    assert state.motion_state is None and state.snapshot().layers.motion is None


def test_the_stick_figure_modules_import_no_qt():
    code = ("import sys, sheetanim_gui.stick_sketch, sheetanim_gui.key_pose_track; "
            "print(sorted(m for m in sys.modules if m.startswith(('PySide6', 'shiboken'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=REPO)
    assert out.stdout.strip() == "[]"


def test_sketched_key_poses_make_the_motion_and_are_saved(hero, tmp_path):
    from dataclasses import replace

    from tests.gui.test_key_pose_track import _keys

    state = DocumentState()
    state.open(hero)
    state.set_motion(state.motion_with(WALK, read_bvh(WALK)))
    walk_frames = state.frame_count()
    state.set_key_poses(_keys())
    assert state.keyed and state.frame_count() == 61
    assert state.motion().skeleton is state.mesh().skeleton
    assert state.motion() is state.motion()  # made once per change
    state.frame = 60
    again = DocumentState()
    again.open(load_project(state.save(tmp_path / "keys.sheetanim")))
    assert [p.frame for p in again.key_poses.poses] == [0, 30, 60]
    assert again.frame_count() == 61 and again.motion_state.path == str(WALK)
    again.set_key_poses(replace(again.key_poses, poses=()))
    assert not again.keyed and again.frame_count() == walk_frames  # the BVH again
