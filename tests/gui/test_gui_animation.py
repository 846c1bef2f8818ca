"""Motion, joint mapping, timeline, preview, export, autosave recovery and screenshots."""

from __future__ import annotations

import sys

import imageio.v3 as iio
import numpy as np
import pytest
from PySide6.QtWidgets import QApplication

from sheetanim.io.project_file import load_project
from sheetanim.skeleton import CANONICAL_JOINTS
from tests.gui.gui_helpers import SHEET, WALK, close_window, make_window


def _shown_frames(window):
    frames = []
    window.preview.shown.connect(lambda r: frames.append(r.request.frame))
    return frames


def test_bundled_walk_loads_scrubs_and_previews(example, qtbot):
    frames = _shown_frames(example)
    assert example.files.load_motion(WALK)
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
    assert example.files.load_motion(path)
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
    example.controls.actions["undo"].trigger()
    assert "spine" in doc.motion_state.mapping.missing
    assert panel.combos["spine"].currentText() == "(none)"
    # A mapping retargeting cannot use (the neck's joint taken for the head) is refused.
    panel.select("head", "Neck")
    assert example.last_error[0] == "Cannot use this joint mapping"
    assert "neck" in example.last_error[1]
    assert doc.motion_state.mapping.mapping["head"] == "Head"
    assert panel.combos["head"].currentText() == "Head"


def _over_white(path):
    """(H, W, 3) int: an exported RGBA frame over white paper."""
    image = iio.imread(path).astype(float)
    alpha = image[..., 3:4] / 255.0 if image.shape[-1] == 4 else 1.0
    return (image[..., :3] * alpha + 255.0 * (1.0 - alpha)).round().astype(int)


def _shirt_colour():
    """The example sheet's shirt fill (front view, middle of the chest)."""
    return iio.imread(SHEET)[333, 390, :3].astype(int)


def test_export_needs_a_registered_character(example):
    example.files.load_motion(WALK)
    assert example.open_export() is None
    assert example.last_error[0] == "Register the character first"


def test_export_ten_frames_to_png_svg_and_mp4_with_the_sheet_colours(registered, qtbot,
                                                                      tmp_path):
    dialog = registered.open_export()
    dialog.first.setValue(3)
    dialog.last.setValue(12)
    dialog.size.setValue(256)
    dialog.folder.setText(str(tmp_path / "out"))
    assert dialog.formats["mp4"].isEnabled()  # imageio-ffmpeg is a dependency
    dialog.formats["mp4"].setChecked(True)
    exported = []
    dialog.exported.connect(exported.append)
    dialog.start()
    assert dialog.running and not dialog.export_button.isEnabled()
    qtbot.waitUntil(lambda: not dialog.running, timeout=120000)
    assert registered.last_error is None, registered.last_error
    out = tmp_path / "out"
    pngs = sorted((out / "frames").glob("*.png"))
    svgs = sorted((out / "svg").glob("*.svg"))
    assert [p.name for p in pngs] == [f"frame_{n:06d}.png" for n in range(2, 12)]
    assert len(svgs) == 10 and dialog.progress.value() == 10
    assert set(exported[0]) >= set(pngs) | set(svgs) | {out / "animation.mp4"}
    video = iio.imread(out / "animation.mp4")
    assert video.shape[0] == 10 and video.shape[1:3] == (256, 256)
    image = _over_white(pngs[0])
    assert image.shape == (256, 256, 3) and (image == 255).all(axis=-1).mean() > 0.6
    shirt = np.abs(image - _shirt_colour()).max(axis=-1) < 30
    assert shirt.sum() > 200  # the shirt is filled with the sheet's red, not just outlined
    assert (image.max(axis=-1) < 60).sum() > 50  # and the lines are still drawn
    text = svgs[0].read_text()
    assert text.count("<path") > 3 and 'viewBox="0 0 256 256"' in text
    assert (iio.imread(pngs[0]) != iio.imread(pngs[-1])).any()  # the figure moves
    dialog.close()


def test_painted_colours_reach_the_export(registered, qtbot, tmp_path):
    from sheetanim_gui.colour_layer import fill_patch

    doc = registered.doc
    sheet = doc.sheet_of("front")
    green = (40, 200, 60, 255)
    # Fill the front shirt (the region of the sheet's red around the chest point).
    doc.paint(sheet.key, fill_patch(sheet.pixels, doc.colours[sheet.key], (390, 333), green),
              "Fill")
    expected = np.array(green[:3])  # laid over the sheet: the colour picked, not muddied
    source = registered.export_source()
    assert np.abs(source.sheet_image["front"][333, 390].astype(int) - expected).max() <= 1
    dialog = registered.open_export()
    dialog.last.setValue(1)
    dialog.size.setValue(256)
    dialog.formats["svg"].setChecked(False)
    dialog.folder.setText(str(tmp_path / "painted"))
    dialog.start()
    qtbot.waitUntil(lambda: not dialog.running, timeout=60000)
    assert registered.last_error is None, registered.last_error
    image = _over_white(tmp_path / "painted" / "frames" / "frame_000000.png")
    painted = (np.abs(image - expected).max(axis=-1) < 30).sum()
    red = (np.abs(image - _shirt_colour()).max(axis=-1) < 30).sum()
    # The front of the shirt takes the paint; the side view's red still shows on the flank.
    assert painted > 200 and painted > 2 * red
    dialog.close()


def test_export_cancel_and_gif_sprites(registered, qtbot, tmp_path):
    dialog = registered.open_export()
    dialog.size.setValue(128)
    dialog.formats["svg"].setChecked(False)
    dialog.formats["gif"].setChecked(True)
    dialog.formats["sprites"].setChecked(True)
    dialog.last.setValue(4)
    dialog.folder.setText(str(tmp_path / "anim"))
    dialog.start()
    qtbot.waitUntil(lambda: not dialog.running, timeout=60000)
    assert registered.last_error is None, registered.last_error
    assert iio.imread(tmp_path / "anim" / "animation.gif").shape[0] == 4
    assert iio.imread(tmp_path / "anim" / "sprite_sheet.png").shape[0] >= 128
    dialog.last.setValue(33)
    dialog.formats["gif"].setChecked(False)
    dialog.formats["sprites"].setChecked(False)
    dialog.folder.setText(str(tmp_path / "cancelled"))
    dialog.start()
    dialog.cancel_button.click()
    qtbot.waitUntil(lambda: not dialog.running, timeout=60000)
    assert dialog.message.text() == "Export cancelled."
    assert len(list((tmp_path / "cancelled" / "frames").glob("*.png"))) < 33
    dialog.close()


def test_autosave_recovers_after_a_crash(example, qtbot, tmp_path):
    doc = example.doc
    doc.move_joint("front", "head", doc.joints["front"].get("head") + (7, 0))
    moved = doc.joints["front"].get("head").copy()
    example.files.load_motion(WALK)
    job = example.files.autosave()
    assert job is not None
    qtbot.waitUntil(lambda: not example.jobs, timeout=60000)
    assert example.files.autosave() is None  # nothing new to save
    entries = list((tmp_path / "recovery").glob("*.json"))
    assert len(entries) == 1
    # Crash: the window goes away without closing (its autosave stays behind).
    example.files.autosave_timer.stop()
    example.preview.shutdown()
    again = make_window(tmp_path / "next", recovery_folder=tmp_path / "recovery")
    try:
        # While the first window holds its lock, its autosave is not offered: one line says so.
        offered = []
        assert not again.files.offer_recovery(ask=lambda entry: offered.append(entry) or True)
        note = again.statusBar().currentMessage()
        assert offered == [] and "hero_sheet" in note and "still open" in note, note
        # The crashed process's lock goes with it.
        for lock in (tmp_path / "recovery").glob("*.lock"):
            lock.unlink()
        assert again.files.offer_recovery(ask=lambda entry: offered.append(entry) or True)
        assert offered[0].name == "hero_sheet" and offered[0].project is None
        assert np.allclose(again.doc.joints["front"].get("head"), moved)
        assert again.doc.frame_count() == 33
        assert again.files.is_modified and "hero_sheet" in again.windowTitle()
        assert again.files.save_as(tmp_path / "saved.sheetanim"), again.last_error
        assert not again.files.is_modified
        assert load_project(tmp_path / "saved.sheetanim").layers.motion.path == str(WALK)
    finally:
        close_window(again)
    assert list((tmp_path / "recovery").glob("*.json")) == []


def test_screenshot_command(example, qtbot, tmp_path):
    example.files.load_motion(WALK)
    assert example.files.save_as(tmp_path / "hero.sheetanim")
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


def test_a_missing_chain_end_is_not_reported_unmapped(example, shared_data):
    """FAIR's rig has no joint above the head: the head top follows the head, so the panel
    does not ask the user to map it (the spine of the same rig would be)."""
    path = shared_data / "bvh" / "animateddrawings" / "fair1_dab.bvh"
    assert example.files.load_motion(path)
    mapping, panel = example.doc.motion_state.mapping, example.motion_panel
    assert "head_top" in mapping.missing
    row = list(CANONICAL_JOINTS).index("head_top")
    assert "head top" not in panel.unmapped.text().split("<br>")[0]
    assert panel.table.item(row, 0).foreground().color() == panel.palette().text().color()
    assert "chain end" in panel.table.item(row, 0).toolTip()


def test_views_on_two_images_of_different_sizes_export_each_from_its_own(window, qtbot,
                                                                         tmp_path):
    from sheetanim.io.sheet_image import read_sheet_image
    from tests.animation_fixtures import two_image_sheet
    from tests.gui.gui_helpers import WALK

    front, side, joints = two_image_sheet(tmp_path)
    window.files.new_from_sheet(front, side, joints=joints)
    qtbot.waitUntil(lambda: window.doc.is_open or window.last_error, timeout=60000)
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)
    window.register()
    qtbot.waitUntil(lambda: not window.jobs, timeout=120000)
    assert window.last_error is None and window.files.load_motion(WALK)
    source = window.export_source()
    assert set(source.project.views) == {"front", "side"}   # the side no longer left out
    for name, path in (("front", front), ("side", side)):
        assert source.sheet_image[name].shape[:2] == read_sheet_image(path).shape[:2]
