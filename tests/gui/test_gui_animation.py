"""Motion, joint mapping, timeline, preview, export, autosave recovery and screenshots."""

from __future__ import annotations

import sys

import imageio.v3 as iio
import numpy as np
import pytest
from PySide6.QtWidgets import QApplication

from sheetanim.io.project_file import load_project
from tests.gui.gui_helpers import WALK, close_window, make_window


def _shown_frames(window):
    frames = []
    window.preview.shown.connect(lambda r: frames.append(r.request.frame))
    return frames


def test_bundled_walk_loads_scrubs_and_previews(example, qtbot):
    frames = _shown_frames(example)
    assert example.load_motion(WALK)
    doc = example.doc
    assert doc.frame_count() == 33 and doc.motion_state.mapping.missing == ()
    assert example.timeline.slider.maximum() == 32
    assert doc.undo_stack.undoText() == "Load walk.bvh"
    for value in range(0, 13):  # scrub fast: stale frames are not queued
        example.timeline.slider.setValue(value)
    assert doc.frame == 12 and example.timeline.label.text() == "frame 13 / 33"
    qtbot.waitUntil(lambda: bool(frames) and frames[-1] == 12, timeout=30000)
    assert len(frames) < 13
    image = example.preview.display.image
    assert image is not None and image.width() == 512
    example.preview.set_azimuth(90)
    qtbot.waitUntil(lambda: len(frames) >= 2 and bool(example.preview.display.caption),
                    timeout=30000)


def test_shared_bvh_mapping_can_be_fixed(example, qtbot, shared_data):
    path = shared_data / "bvh" / "cmu_01_01" / "01_01.bvh"
    assert example.load_motion(path)
    doc, panel = example.doc, example.motion_panel
    mapping = doc.motion_state.mapping
    assert "pelvis" in mapping.mapping and doc.frame_count() > 100
    assert "Unused motion joints" in panel.unmapped.text()
    assert "spine" in mapping.missing and "LowerBack" in mapping.unmapped
    assert "spine" in panel.unmapped.text()
    panel.select("spine", "LowerBack")  # the user fixes the unmapped spine
    assert doc.motion_state.mapping.mapping["spine"] == "LowerBack"
    assert "spine" not in doc.motion_state.mapping.missing
    assert doc.undo_stack.undoText() == "Map spine"
    assert panel.combos["spine"].currentText() == "LowerBack"
    example.actions["undo"].trigger()
    assert "spine" in doc.motion_state.mapping.missing
    assert panel.combos["spine"].currentText() == "(none)"
    # A mapping retargeting cannot use (the neck's joint taken for the head) is refused.
    panel.select("head", "Neck")
    assert example.last_error[0] == "Cannot use this joint mapping"
    assert "neck" in example.last_error[1]
    assert doc.motion_state.mapping.mapping["head"] == "Head"
    assert panel.combos["head"].currentText() == "Head"


def test_export_ten_frames_to_png_and_svg(example, qtbot, tmp_path):
    example.load_motion(WALK)
    dialog = example.open_export()
    dialog.first.setValue(3)
    dialog.last.setValue(12)
    dialog.size.setValue(256)
    dialog.folder.setText(str(tmp_path / "frames"))
    assert not dialog.formats["mp4"].isEnabled() or dialog.formats["mp4"].isChecked() is False
    dialog.start()
    assert dialog.running and not dialog.export_button.isEnabled()
    qtbot.waitUntil(lambda: not dialog.running, timeout=120000)
    assert example.last_error is None, example.last_error
    pngs = sorted((tmp_path / "frames").glob("*.png"))
    svgs = sorted((tmp_path / "frames").glob("*.svg"))
    assert [p.name for p in pngs] == [f"frame_{n:04d}.png" for n in range(3, 13)]
    assert len(svgs) == 10 and dialog.progress.value() == 10
    image = iio.imread(pngs[0])
    assert image.shape == (256, 256, 3) and (image < 100).any() and (image == 255).mean() > 0.8
    text = svgs[0].read_text()
    assert text.count("<path") > 3 and 'viewBox="0 0 256 256"' in text
    first, last = iio.imread(pngs[0]), iio.imread(pngs[-1])
    assert (first != last).any()  # the figure moves
    dialog.close()


def test_export_cancel_and_gif_sprites(example, qtbot, tmp_path):
    example.load_motion(WALK)
    dialog = example.open_export()
    dialog.size.setValue(128)
    dialog.formats["png"].setChecked(False)
    dialog.formats["svg"].setChecked(False)
    dialog.formats["gif"].setChecked(True)
    dialog.formats["sprites"].setChecked(True)
    dialog.last.setValue(4)
    dialog.folder.setText(str(tmp_path / "anim"))
    dialog.start()
    qtbot.waitUntil(lambda: not dialog.running, timeout=60000)
    assert iio.imread(tmp_path / "anim" / "animation.gif").shape[0] == 4
    assert iio.imread(tmp_path / "anim" / "sprite_sheet.png").shape[:2] == (256, 256)
    dialog.last.setValue(33)
    dialog.folder.setText(str(tmp_path / "cancelled"))
    dialog.formats["png"].setChecked(True)
    dialog.start()
    dialog.cancel_button.click()
    qtbot.waitUntil(lambda: not dialog.running, timeout=60000)
    assert dialog.message.text() == "Export cancelled."
    assert len(list((tmp_path / "cancelled").glob("*.png"))) < 33
    dialog.close()


def test_autosave_recovers_after_a_crash(example, qtbot, tmp_path):
    doc = example.doc
    doc.move_joint("front", "head", doc.joints["front"].get("head") + (7, 0))
    moved = doc.joints["front"].get("head").copy()
    example.load_motion(WALK)
    job = example.autosave()
    assert job is not None
    qtbot.waitUntil(lambda: not example.jobs, timeout=60000)
    assert example.autosave() is None  # nothing new to save
    entries = list((tmp_path / "recovery").glob("*.json"))
    assert len(entries) == 1
    # Crash: the window goes away without closing (its autosave stays behind).
    example.autosave_timer.stop()
    example.preview.shutdown()

    again = make_window(tmp_path / "next", recovery_folder=tmp_path / "recovery")
    try:
        offered = []
        assert again.offer_recovery(ask=lambda entry: offered.append(entry) or True)
        assert offered[0].name == "hero_sheet" and offered[0].project is None
        assert np.allclose(again.doc.joints["front"].get("head"), moved)
        assert again.doc.frame_count() == 33
        assert again.is_modified and "hero_sheet" in again.windowTitle()
        assert again.save_as(tmp_path / "saved.sheetanim"), again.last_error
        assert not again.is_modified
        assert load_project(tmp_path / "saved.sheetanim").extras["motion"]["bvh"] == str(WALK)
    finally:
        close_window(again)
    assert list((tmp_path / "recovery").glob("*.json")) == []


def test_screenshot_command(example, qtbot, tmp_path):
    example.load_motion(WALK)
    assert example.save_as(tmp_path / "hero.sheetanim")
    from sheetanim_gui.app import main

    hook = sys.excepthook
    try:
        out = tmp_path / "shot.png"
        assert main(["--screenshot", str(out), "--project", str(tmp_path / "hero.sheetanim"),
                     "--frame", "5"]) == 0
    finally:
        sys.excepthook = hook
    shot = iio.imread(out)
    assert shot.shape[0] >= 600 and shot.shape[1] >= 1000
    assert shot.std() > 10
    QApplication.processEvents()


@pytest.mark.parametrize("bad", ["--frame"])
def test_screenshot_needs_arguments(bad):
    from sheetanim_gui.app import main

    with pytest.raises(SystemExit):
        main(["--screenshot", "x.png", bad])
