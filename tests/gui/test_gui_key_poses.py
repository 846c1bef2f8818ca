"""Key poses sketched as stick figures in the app: drawn with synthetic mouse events, lifted,
put on the timeline, edited with undo, exported as BVH, rendered, and saved in the project."""

from __future__ import annotations

import time

import numpy as np
import pytest
from PySide6.QtWidgets import QApplication

from sheetanim.io.bvh import read_bvh
from sheetanim.skeleton import canonical_skeleton
from tests.gui.gui_helpers import drag

ORIGIN = np.array([256.0, 300.0])  # where the pelvis is drawn, stage pixels
# Drawn out of the reference's order (each stroke from a joint already drawn, some toward it).
ORDER = ("chest", "left_hip", "left_knee", "left_ankle", "neck", "right_shoulder",
         "right_elbow", "right_wrist", "head", "right_hip", "right_knee", "right_ankle",
         "left_shoulder", "left_elbow", "left_wrist")


def _pose(reach: float = 0.0) -> dict[str, np.ndarray]:
    """The canonical rest pose (pelvis at 0), arms down, the left forearm reaching forward."""
    sk = canonical_skeleton()
    rest = {n: p - sk.rest_positions[0] for n, p in zip(sk.names, sk.rest_positions,
                                                          strict=True)}
    pose = {n: rest[n].copy() for n in rest}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        shoulder = pose[f"{side}_shoulder"]
        pose[f"{side}_elbow"] = shoulder + (0.03 * sign, -0.27, 0.0)
        pose[f"{side}_wrist"] = pose[f"{side}_elbow"] + (0.0, -0.25, 0.0)
    forearm = np.array([0.05 * reach, -0.25 * np.cos(reach), 0.25 * np.sin(reach)])
    pose["left_wrist"] = pose["left_elbow"] + forearm * 0.25 / np.linalg.norm(forearm)
    return pose


def _draw(stage, pose, order=ORDER, bones=None) -> list:
    """Draw ``pose`` front-on as strokes on the stage; returns what each stroke was taken for."""
    ppm = stage.sketch.reference.pixels_per_metre
    parents = dict((c, p) for p, c in stage.sketch.reference.bones)
    px = {n: ORIGIN + np.array([v[0], -v[1]]) * ppm for n, v in pose.items()}
    got = []
    stage.strokeAdded.connect(got.append)
    for n, child in enumerate(order):
        a, b = px[parents[child]], px[child]
        if n % 3 == 2:
            a, b = b, a  # toward the joint already drawn: the same bone
        points = [stage.to_widget(*(a + (b - a) * s)) for s in (0.0, 0.5, 1.0)]
        drag(stage, [(p.x(), p.y()) for p in points])
    stage.strokeAdded.disconnect(got.append)
    return got


@pytest.fixture
def sketching(window, qtbot):
    window.preview.show_stage(True)
    QApplication.processEvents()
    return window


def test_a_stick_figure_drawn_with_the_mouse_is_recognised_and_lifted(sketching):
    panel, stage = sketching.key_poses, sketching.key_poses.stage
    assert sketching.preview.stack.currentWidget() is stage
    truth = _pose(reach=1.0)
    got = _draw(stage, truth)
    assert [g.kind for g in got] == ["bone"] * 15
    assert [g.child for g in got] == list(ORDER)
    assert (got[0].parent, got[0].child) == ("pelvis", "chest")
    assert stage.sketch.complete
    # The left forearm points toward the viewer: drawn short, so foreshortened.
    assert stage.sketch.bone("left_wrist").foreshortened
    assert stage.sketch.bone("left_knee").full
    lifted = panel.lifted
    assert lifted is not None and panel.add.isEnabled()
    pose = lifted.as_dict()
    error = np.mean([np.linalg.norm(pose[n] - truth[n]) for n in pose])
    assert error < 0.03, error  # metres, pelvis aligned
    assert pose["left_wrist"][2] - pose["left_elbow"][2] > 0.15  # the forearm comes forward
    assert stage.lifted  # the side view is shown


def test_a_bone_drawn_too_long_is_clamped_and_a_loose_stroke_refused(sketching):
    stage = sketching.key_poses.stage
    w = stage.to_widget
    drag(stage, [(w(256, 300).x(), w(256, 300).y()), (w(256, 230).x(), w(256, 230).y())])
    chest = stage.sketch.joints["chest"]
    far = w(chest[0], chest[1] - 200)  # a neck far longer than the character's
    got = []
    stage.strokeAdded.connect(got.append)
    drag(stage, [(w(*chest).x(), w(*chest).y()), (far.x(), far.y())])
    drag(stage, [(w(40, 40).x(), w(40, 40).y()), (w(90, 60).x(), w(90, 60).y())])
    assert got[0].child == "neck" and got[0].clamped
    length = np.linalg.norm(stage.sketch.joints["neck"] - chest)
    assert np.isclose(length, stage.sketch.reference.pixel_length("neck"))
    assert got[1].kind == "rejected" and len(stage.sketch.bones) == 2
    sketching.key_poses.undo_last_stroke()
    assert "neck" not in stage.sketch.joints


def _add_keys(window, reaches) -> None:
    panel = window.key_poses
    for reach in reaches:
        _draw(panel.stage, _pose(reach))
        assert panel.add_key() is not None


def test_key_poses_go_on_the_timeline_with_undo_move_and_delete(sketching):
    doc, panel = sketching.doc, sketching.key_poses
    _add_keys(sketching, (0.2, 1.0))
    assert [p.frame for p in doc.key_poses.poses] == [0, 30]  # one key a second
    assert doc.frame_count() == 31 and doc.frame == 30
    assert sketching.timeline.marks.frames() == [0, 30]
    assert panel.keys.count() == 2
    panel.move_key(45)
    assert [p.frame for p in doc.key_poses.poses] == [0, 45] and doc.frame_count() == 46
    panel.delete_key()
    assert [p.frame for p in doc.key_poses.poses] == [0]
    for _ in range(2):
        doc.undo_stack.undo()
    assert [p.frame for p in doc.key_poses.poses] == [0, 30]
    doc.set_frame(30)
    assert panel.redraw_key() and panel.stage.sketch.complete and panel.editing == 30
    sketch = panel.stage.sketch
    panel.undo_last_stroke()  # the last bone of the reference: the right shin
    assert "right_ankle" not in sketch.joints and panel.lifted is None
    knee = sketch.joints["right_knee"]
    drag(panel.stage, [(panel.stage.to_widget(*knee).x(), panel.stage.to_widget(*knee).y()),
                       (panel.stage.to_widget(*(knee + (20, 80))).x(),
                        panel.stage.to_widget(*(knee + (20, 80))).y())])
    assert sketch.complete and panel.lifted is not None
    assert panel.add_key() == 30 and len(doc.key_poses.poses) == 2
    assert doc.undo_stack.undoText() == "Redraw key pose at frame 31"


def test_four_key_poses_and_a_path_export_bvh(sketching, tmp_path):
    doc, panel = sketching.doc, sketching.key_poses
    _add_keys(sketching, (0.0, 0.6, 1.2, 0.6))
    panel.set_mode("path")
    stage = panel.stage
    clock = iter(np.concatenate([np.linspace(0, 0.5, 30), np.linspace(0.6, 4.0, 40)]))
    stage.clock = lambda: next(clock)
    drag(stage, [(stage.to_widget(x, 420).x(), stage.to_widget(x, 420).y())
                 for x in np.linspace(80, 440, 68)])
    stage.clock = time.perf_counter  # the scripted clock is spent
    assert len(doc.key_poses.path) == 69 and doc.key_poses.path_seconds[-1] > 3.9
    assert len(stage.path_keys) == 4
    panel.time_acted()  # slow at the end: the later keys further apart
    frames = [p.frame for p in doc.key_poses.poses]
    assert frames[0] == 0 and np.diff(frames)[-1] > np.diff(frames)[0]
    panel.time_evenly(0.5)
    assert [p.frame for p in doc.key_poses.poses] == [0, 15, 30, 45]
    motion = doc.motion()
    assert motion.frames == 46
    travel = motion.root_positions[-1, 0] - motion.root_positions[0, 0]
    assert np.isclose(travel, 360 / stage.sketch.reference.pixels_per_metre, rtol=0.02)
    out = panel.export_bvh(tmp_path / "keys.bvh")
    bvh = read_bvh(out)
    assert bvh.frames == 46 and "left_wrist" in bvh.names


def _thicken(stage, joint: str, strokes: int = 2) -> None:
    """Short strokes over ``joint``: it is nearer the viewer."""
    xy = stage.sketch.joints[joint]
    for n in range(strokes):
        d = np.array([4.0, 3.0]) if n % 2 else np.array([-3.0, 4.0])
        a, b = stage.to_widget(*(xy + d)), stage.to_widget(*(xy - d))
        drag(stage, [(a.x(), a.y()), (b.x(), b.y())])


@pytest.mark.parametrize("accept", [True, False])
def test_the_pose_checks_correction_is_offered_to_accept_or_refuse(sketching, accept):
    doc, panel = sketching.doc, sketching.key_poses
    _draw(panel.stage, _pose(0.6))
    # The elbow drawn nearer than the wrist of a forearm reaching forward: out of range.
    _thicken(panel.stage, "left_elbow")
    assert panel.stage.sketch.thickness == {"left_elbow": 2}
    lifted = panel.lifted
    assert lifted.corrections and panel.accept.isEnabled() and panel.refuse.isEnabled()
    assert panel.stage.corrected  # the bones the correction moves are ringed
    assert "pose check offers" in panel.message.text()
    panel.decide(accept)
    assert not panel.accept.isEnabled() and not panel.stage.corrected
    panel.add_key()
    (pose,) = doc.key_poses.poses
    np.testing.assert_allclose(pose.positions,
                               lifted.positions if accept else lifted.uncorrected)
    assert dict(pose.thickness) == {"left_elbow": 2}


def test_key_poses_are_saved_restored_and_their_bvh_renders(registered, qtbot, tmp_path):
    from sheetanim.cli import main

    window = registered
    doc, panel = window.doc, window.key_poses
    window.preview.show_stage(True)
    _add_keys(window, (0.0, 0.6, 1.2, 0.6))
    panel.set_mode("path")
    stage = panel.stage
    drag(stage, [(stage.to_widget(x, 430).x(), stage.to_widget(x, 430).y())
                 for x in np.linspace(120, 400, 30)])
    assert doc.keyed and doc.motion().frames == 91  # the key poses make the motion
    # The character's own skeleton is the reference: its bone lengths lift the figure.
    sk, ref = doc.registration.mesh.skeleton, panel.sketch.reference
    rest = dict(zip(sk.names, sk.rest_positions, strict=True))
    pose = doc.key_poses.poses[1]
    lifted = dict(zip(pose.names, pose.positions, strict=True))
    for parent, child in ref.bones:
        true = np.linalg.norm(rest[child] - rest[parent])
        assert np.isclose(ref.lengths[child], true)
        assert np.isclose(np.linalg.norm(lifted[child] - lifted[parent]), true, rtol=0.02), child
    assert window.preview.scene().motion is doc.motion()
    folder = tmp_path / "keys.sheetanim"
    assert window.files.save_as(folder)
    bvh = panel.export_bvh(tmp_path / "keys.bvh")
    window.files.open_project(folder)
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)
    keys = doc.key_poses
    assert [p.frame for p in keys.poses] == [0, 30, 60, 90] and len(keys.path) == 31
    assert doc.motion().frames == 91 and window.timeline.marks.frames() == [0, 30, 60, 90]
    assert panel.keys.count() == 4
    out = tmp_path / "frames"
    assert main(["render", str(folder), "--motion", str(bvh), "--out", str(out),
                 "--frames", "0:3", "--size", "64", "--format", "png"]) == 0
    frames = sorted((out / "frames").iterdir())
    assert len(frames) == 3
    import imageio.v3 as iio

    assert (iio.imread(frames[1])[..., :3] < 128).any()  # the character is drawn


def test_the_part_being_drawn_is_named_while_dragging(sketching):
    from PySide6.QtCore import Qt
    from PySide6.QtGui import QMouseEvent

    stage = sketching.key_poses.stage
    _draw(stage, _pose(), order=ORDER[:1])  # the torso
    chest = stage.sketch.joints["chest"]

    def send(kind, xy, buttons=Qt.MouseButton.LeftButton):
        p = stage.to_widget(*xy)
        button = Qt.MouseButton.NoButton if kind == QMouseEvent.Type.MouseMove \
            else Qt.MouseButton.LeftButton
        QApplication.sendEvent(stage, QMouseEvent(kind, p, stage.mapToGlobal(p), button,
                                                  buttons, Qt.KeyboardModifier.NoModifier))

    send(QMouseEvent.Type.MouseButtonPress, chest)
    named = []
    for xy in (chest + (0, -20), chest + (25, -5), chest + (-25, -5)):
        send(QMouseEvent.Type.MouseMove, xy)
        named.append(stage.live.child)
        stage.grab()  # paints the live stroke and the highlight on the reference
    send(QMouseEvent.Type.MouseButtonRelease, chest + (-25, -5), Qt.MouseButton.NoButton)
    assert named == ["neck", "left_shoulder", "right_shoulder"]
    assert stage.live is None and stage.sketch.bone("right_shoulder") is not None


def test_dragging_a_key_mark_on_the_timeline_moves_the_key(sketching):
    doc, marks = sketching.doc, sketching.timeline.marks
    _add_keys(sketching, (0.2, 0.8))
    y = marks.height() / 2
    drag(marks, [(marks.x_of(30), y), (marks.x_of(10), y)])
    assert [p.frame for p in doc.key_poses.poses] == [0, 10] and doc.frame == 10
    drag(marks, [(marks.x_of(5), y), (marks.x_of(5), y)])  # not on a mark: go there
    assert doc.frame == 5 and [p.frame for p in doc.key_poses.poses] == [0, 10]
    doc.undo_stack.undo()
    assert [p.frame for p in doc.key_poses.poses] == [0, 30]


def test_the_animation_menus_export_writes_the_key_poses_bvh(sketching, tmp_path, monkeypatch):
    from sheetanim_gui import key_pose_panel

    target = tmp_path / "menu.bvh"
    monkeypatch.setattr(key_pose_panel.QFileDialog, "getSaveFileName",
                        lambda *a, **k: (str(target), "BVH motion (*.bvh)"))
    sketching.controls.actions["export_bvh"].trigger()  # no key poses yet: an error dialog
    assert sketching.last_error[0] == "Cannot export the key poses" and not target.exists()
    _add_keys(sketching, (0.3, 0.9))
    sketching.controls.actions["export_bvh"].trigger()
    assert read_bvh(target).frames == 31
