"""The Key Poses panel: sketch stick figures over the preview and make them key poses.

A thin controller between the :class:`~sheetanim_gui.stick_stage.StickStage` (shown over the
preview while *Sketch Pose* is on), the Qt-free :class:`~sheetanim_gui.stick_sketch.StickSketch`
and the document's key poses (:mod:`sheetanim_gui.key_pose_track`): a complete figure is lifted
to 3D at once, the pose check's correction offered to accept or refuse; *Add Key Pose* puts it
at the current frame (or one key spacing after the last key), *Redraw* takes the current key
back onto the stage, *Delete* and *Move* edit the keys, the path and the timing controls
retime them, *Export BVH* writes their motion. Every change is one undoable action.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from sheetanim.errors import InputError
from sheetanim.motion import LiftedPose
from sheetanim_gui import key_pose_track as track
from sheetanim_gui.document import Document
from sheetanim_gui.stick_sketch import StickSketch
from sheetanim_gui.stick_stage import StickStage

STAGE_SIZE = 512


class KeyPosePanel(QWidget):
    """The panel (see the module notes); :attr:`stage` is hosted by the preview."""

    status = Signal(str)
    error = Signal(str, str)

    def __init__(self, doc: Document, parent=None) -> None:
        super().__init__(parent)
        self.doc = doc
        self.stage = StickStage(StickSketch(self._reference()))
        self.stage.size = STAGE_SIZE
        self.stage.strokeAdded.connect(self._stroke_added)
        self.stage.pathDrawn.connect(self.set_path)
        self.lifted: LiftedPose | None = None
        self.accepted: bool | None = None  # the correction: accepted, refused or not asked
        self.editing: int | None = None    # the frame of the key being redrawn
        self._build()
        for signal in (doc.keyPosesChanged, doc.projectChanged, doc.frameChanged):
            signal.connect(self.refresh)
        doc.registrationChanged.connect(self._reference_changed)
        doc.projectChanged.connect(self._reference_changed)
        self.refresh()

    @property
    def sketch(self) -> StickSketch:
        """The figure on the stage."""
        return self.stage.sketch

    def _button(self, text: str, slot, tip: str = "", checkable: bool = False) -> QPushButton:
        button = QPushButton(text)
        button.setToolTip(tip)
        button.setCheckable(checkable)
        button.clicked.connect(lambda checked=False: slot())
        return button

    def _build(self) -> None:
        self.figure_mode = self._button("Figure", lambda: self.set_mode("figure"),
                                        "Draw the stick figure's bones as straight strokes",
                                        True)
        self.path_mode = self._button("Path", lambda: self.set_mode("path"),
                                      "Draw the motion path (its drawing speed can time the "
                                      "keys: Act It Out)", True)
        self.figure_mode.setChecked(True)
        self.undo_stroke = self._button("Undo Stroke", self.undo_last_stroke)
        self.clear = self._button("Clear", self.clear_sketch)
        self.message = QLabel("Draw the torso first, then any bone from a joint")
        self.message.setWordWrap(True)
        self.accept = self._button("Accept", lambda: self.decide(True),
                                   "Use the pose check's correction")
        self.refuse = self._button("Refuse", lambda: self.decide(False),
                                   "Keep the pose as lifted")
        self.add = self._button("Add Key Pose", self.add_key,
                                "Make the figure a key pose at this frame (or after the last "
                                "key)")
        self.redraw = self._button("Redraw", self.redraw_key,
                                   "Take this frame's key pose back onto the stage to redraw")
        self.delete = self._button("Delete", self.delete_key, "Delete this frame's key pose")
        self.keys = QListWidget()
        self.keys.itemClicked.connect(
            lambda item: self.doc.set_frame(item.data(Qt.ItemDataRole.UserRole)))
        self.move_to = QSpinBox()
        self.move_to.setRange(1, 100000)
        self.move_to.setPrefix("frame ")
        self.move = self._button("Move", lambda: self.move_key(self.move_to.value() - 1),
                                 "Move this frame's key pose to the frame beside")
        self.spacing = QSlider(Qt.Orientation.Horizontal)
        self.spacing.setRange(2, 40)  # tenths of a second between keys
        self.spacing.setValue(10)
        self.spacing.setToolTip("Seconds between keys")
        self.spacing.sliderReleased.connect(lambda: self.time_evenly(self.spacing.value() / 10))
        self.spacing_label = QLabel("1.0 s a key")
        self.spacing.valueChanged.connect(
            lambda v: self.spacing_label.setText(f"{v / 10:.1f} s a key"))
        self.one_a_second = self._button("1 a Second", lambda: self.time_evenly(1.0),
                                         "One key pose a second (the default timing)")
        self.act_out = self._button("Act It Out", self.time_acted,
                                    "Time the keys by how fast the path was drawn")
        self.export = self._button("Export BVH…", self.choose_bvh,
                                   "Write the key poses' motion as a BVH file")
        grid = QGridLayout()
        for row, widgets in enumerate(((self.figure_mode, self.path_mode, self.undo_stroke,
                                        self.clear), (self.accept, self.refuse, self.add),
                                       (self.redraw, self.delete, self.move_to, self.move))):
            for column, w in enumerate(widgets):
                grid.addWidget(w, row, column)
        timing = QHBoxLayout()
        for w in (self.spacing, self.spacing_label, self.one_a_second, self.act_out):
            timing.addWidget(w)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(6, 6, 6, 6)
        layout.addWidget(self.message)
        layout.addLayout(grid)
        layout.addWidget(self.keys, 1)
        layout.addWidget(QLabel("Timing"))
        layout.addLayout(timing)
        layout.addWidget(self.export)

    # ------------------------------------------------------------------ the reference

    def _reference(self):
        """The character's skeleton at the stage's scale (canonical without a project)."""
        from sheetanim.skeleton import canonical_skeleton

        skeleton = self.doc.mesh().skeleton if self.doc.is_open else canonical_skeleton()
        return track.character_reference(skeleton, track.stage_scale(skeleton, STAGE_SIZE))

    def _reference_changed(self) -> None:
        joints, thickness = self.sketch.positions(), dict(self.sketch.thickness)
        self.stage.sketch = StickSketch.from_joints(self._reference(), joints, thickness)
        self._lift()

    # ------------------------------------------------------------------ drawing

    def set_mode(self, mode: str) -> None:
        """``'figure'`` (bones) or ``'path'`` (the motion path)."""
        self.stage.mode = mode
        self.figure_mode.setChecked(mode == "figure")
        self.path_mode.setChecked(mode == "path")

    def _stroke_added(self, got) -> None:
        self.status.emit(got.message or got.kind)
        if got.kind != "rejected":
            self._lift()
        if self.lifted is None:  # what the stroke was taken for, and what is left to draw
            rest = len(self.sketch.missing())
            self.message.setText((got.message or got.kind).replace("_", " ")
                                 + (f" · {rest} bones to go" if rest and self.sketch.bones
                                    else ""))

    def undo_last_stroke(self) -> None:
        """Take the last stroke off the stage."""
        if self.sketch.undo():
            self._lift()

    def clear_sketch(self) -> None:
        """Empty the stage (the key poses stay)."""
        self.sketch.clear()
        self.editing = None
        self._lift()

    def _lift(self) -> None:
        """Lift a complete figure; show its side view, ambiguous bones and the correction."""
        self.lifted, self.accepted = None, None
        stage = self.stage
        stage.lifted, stage.ambiguous, stage.corrected = {}, set(), set()
        if self.sketch.complete:
            frame = self._target_frame()
            try:
                self.lifted = track.lift(self.sketch, frame,
                                         track.previous_pose(self.doc.key_poses, frame))
            except InputError as error:
                self.message.setText(str(error))
        lifted = self.lifted
        if lifted is not None:
            stage.lifted = dict(zip(lifted.names, lifted.uncorrected, strict=True))
            stage.ambiguous = track.ambiguous_bones(self.sketch, lifted)
            stage.corrected = track.moved_by_correction(lifted)
            text = "Lifted to 3D"
            if stage.ambiguous:
                text += (f"; ambiguous (orange): {', '.join(sorted(stage.ambiguous))} — draw "
                         f"over the nearer end to settle")
            if lifted.corrections:
                text += "; the pose check offers: " + ", ".join(
                    f"{c.kind} {c.joint} ({c.degrees:.0f}° out of range)"
                    for c in lifted.corrections)
            self.message.setText(text.replace("_", " "))
        elif not self.sketch.complete and self.sketch.bones:
            self.message.setText(f"{len(self.sketch.missing())} bones to go")
        self.stage.caption = self._caption()
        self.refresh()
        self.stage.update()

    def decide(self, accept: bool) -> None:
        """Accept or refuse the pose check's correction."""
        if self.lifted is None or not self.lifted.corrections:
            return
        self.accepted = bool(accept)
        chosen = self.lifted.positions if accept else self.lifted.uncorrected
        self.stage.lifted = dict(zip(self.lifted.names, chosen, strict=True))
        self.stage.corrected = set()
        self.message.setText("Correction accepted" if accept else "Correction refused")
        self.refresh()
        self.stage.update()

    def set_path(self, points, seconds) -> None:
        """The motion path drawn on the stage (stage pixels, seconds as drawn)."""
        keys = self.doc.key_poses
        if keys is None:
            from sheetanim.project import SketchedMotion

            keys = SketchedMotion(pixels_per_metre=self.sketch.reference.pixels_per_metre)
        self._change(lambda: track.with_path(keys, np.asarray(points), np.asarray(seconds)),
                     "Draw motion path")

    # ------------------------------------------------------------------ key poses

    def _target_frame(self) -> int:
        if self.editing is not None:
            return self.editing
        return track.next_frame(self.doc.key_poses, self.doc.frame)

    def add_key(self) -> int | None:
        """Make the lifted figure a key pose; returns its frame (None when not lifted)."""
        if self.lifted is None:
            self.status.emit("Draw every bone of the figure first")
            return None
        frame = self._target_frame()
        pose = track.sketched_pose(self.sketch, self.lifted, frame, bool(self.accepted))
        ppm = self.sketch.reference.pixels_per_metre
        verb = "Redraw" if self.doc.key_poses is not None and \
            self.doc.key_poses.pose_at(frame) is not None else "Add"
        if not self._change(lambda: track.with_pose(self.doc.key_poses, pose, ppm),
                            f"{verb} key pose at frame {frame + 1}"):
            return None
        self.doc.set_frame(frame)
        self.sketch.clear()
        self.editing = None
        self._lift()
        return frame

    def redraw_key(self) -> bool:
        """Put the current frame's key pose on the stage to redraw it."""
        keys = self.doc.key_poses
        pose = None if keys is None else keys.pose_at(self.doc.frame)
        if pose is None:
            return False
        self.stage.sketch = track.sketch_of(pose, self.sketch.reference)
        self.editing = pose.frame
        self._lift()
        return True

    def delete_key(self) -> None:
        """Delete the current frame's key pose."""
        keys, frame = self.doc.key_poses, self.doc.frame
        if keys is not None and keys.pose_at(frame) is not None:
            self._change(lambda: track.without_pose(keys, frame),
                         f"Delete key pose at frame {frame + 1}")

    def move_key(self, to: int) -> None:
        """Move the current frame's key pose to frame ``to``."""
        keys, frame = self.doc.key_poses, self.doc.frame
        if keys is not None and keys.pose_at(frame) is not None and self._change(
                lambda: track.moved_pose(keys, frame, to),
                f"Move key pose to frame {to + 1}"):
            self.doc.set_frame(to)

    def time_evenly(self, seconds: float) -> None:
        """The keys ``seconds`` apart."""
        keys = self.doc.key_poses
        if keys is not None and keys.poses:
            self._change(lambda: track.evenly_timed(keys, seconds),
                         f"Time key poses {seconds:.1f} s apart")

    def time_acted(self) -> None:
        """The keys timed as the path was drawn."""
        keys = self.doc.key_poses
        if keys is not None:
            self._change(lambda: track.acted_timing(keys), "Act the timing out")

    def _change(self, make, text: str) -> bool:
        """Set the key poses ``make()`` returns; an InputError becomes an error dialog."""
        try:
            keys = make()
            self.doc.set_key_poses(keys, text)
        except InputError as error:
            self.error.emit("Cannot change the key poses", str(error))
            return False
        return True

    def export_bvh(self, path: str | Path) -> Path:
        """Write the key poses' motion (canonical skeleton) as the BVH file ``path``."""
        from sheetanim.io.bvh import write_bvh
        from sheetanim.motion import motion_to_bvh
        from sheetanim.skeleton import canonical_skeleton

        keys = self.doc.key_poses
        if keys is None or not keys.poses:
            raise InputError("sketch a key pose first", argument="key_poses")
        path = Path(path)
        write_bvh(path, motion_to_bvh(track.keys_motion(keys, canonical_skeleton())))
        return path

    def choose_bvh(self) -> None:
        """Ask for a BVH file and export the key poses' motion to it."""
        name, _ = QFileDialog.getSaveFileName(self, "Export key poses as BVH", "key_poses.bvh",
                                              "BVH motion (*.bvh)")
        if name:
            try:
                self.status.emit(f"Wrote {self.export_bvh(name)}")
            except (InputError, OSError) as error:
                self.error.emit("Cannot export the key poses", str(error))

    # ------------------------------------------------------------------ showing state

    def _caption(self) -> str:
        frame = self._target_frame()
        what = "redrawing the key" if self.editing is not None else "new key"
        return f"{what} at frame {frame + 1} · {len(self.sketch.bones)}/" \
               f"{len(self.sketch.reference.bones)} bones"

    def refresh(self) -> None:
        """Show the key poses, the path's key marks and which actions apply."""
        keys = self.doc.key_poses
        poses = () if keys is None else keys.poses
        self.keys.clear()
        for n, pose in enumerate(poses):
            item = QListWidgetItem(f"key {n + 1} · frame {pose.frame + 1}")
            item.setData(Qt.ItemDataRole.UserRole, pose.frame)
            self.keys.addItem(item)
            if pose.frame == self.doc.frame:
                item.setSelected(True)
        here = keys is not None and keys.pose_at(self.doc.frame) is not None
        for button in (self.redraw, self.delete, self.move):
            button.setEnabled(here)
        self.move_to.setValue(self.doc.frame + 1)
        self.add.setEnabled(self.lifted is not None)
        pending = self.lifted is not None and bool(self.lifted.corrections) \
            and self.accepted is None
        self.accept.setEnabled(pending)
        self.refuse.setEnabled(pending)
        self.act_out.setEnabled(keys is not None and len(keys.path) >= 2 and len(poses) >= 2)
        self.export.setEnabled(bool(poses))
        self.stage.path = np.zeros((0, 2)) if keys is None else np.asarray(keys.path)
        self.stage.path_keys = track.path_key_points(keys)
        self.stage.onion = track.drawing_before(keys, self._target_frame())
        self.stage.caption = self._caption()
        self.stage.update()
