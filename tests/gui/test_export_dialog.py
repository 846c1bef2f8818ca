"""The export dialog's camera, frame rate and background, exported through the pipeline."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image
from PySide6.QtGui import QColor

from tests.gui.gui_helpers import SHEET


def _shirt(image):
    """Pixels of the sheet's shirt red in ``image`` (H, W, 3|4) uint8."""
    red = iio.imread(SHEET)[333, 390, :3].astype(int)
    return int((np.abs(image[..., :3].astype(int) - red).max(axis=-1) < 30).sum())


def _exported(dialog, qtbot, window, folder):
    dialog.folder.setText(str(folder))
    dialog.start()
    qtbot.waitUntil(lambda: not dialog.running, timeout=180000)
    assert window.last_error is None, window.last_error
    return sorted((folder / "frames").glob("*.png"))


def test_export_at_24_fps_resamples_the_30_fps_walk(registered, qtbot, tmp_path):
    from sheetanim_gui.export import output_motion, output_span

    assert abs(registered.doc.motion().fps - 30.0) < 1e-6
    dialog = registered.open_export()
    assert dialog.rate.currentText() == "30 fps"  # the motion's rate, rounded to a common one
    assert [dialog.rate.itemText(i) for i in range(dialog.rate.count())] == [
        "24 fps", "25 fps", "30 fps"]
    dialog.rate.setCurrentIndex(dialog.rate.findText("24 fps"))
    dialog.last.setValue(10)  # the motion's frames 1..10: a third of a second
    dialog.size.setValue(128)
    dialog.formats["svg"].setChecked(False)
    dialog.formats["gif"].setChecked(True)
    pngs = _exported(dialog, qtbot, registered, tmp_path / "at24")
    # 10 frames at 30 fps are 8 at 24 fps, over the same 1/3 s.
    assert [p.name for p in pngs] == [f"frame_{n:06d}.png" for n in range(8)]
    assert dialog.progress.value() == dialog.progress.maximum() == 8
    assert iio.imread(tmp_path / "at24" / "animation.gif").shape[0] == 8
    # On twos: drawings at 12 fps, each held two frames of the 24 fps videos.
    settings = dialog.settings()
    assert settings.fps == 24.0 and not settings.on_twos
    dialog.on_twos.setChecked(True)
    source = registered.export_source()
    _, twos = output_motion(source, dialog.settings())
    assert twos.fps == 12.0 and twos.frames == 13  # round(33 * 12 / 30)
    assert output_span(dialog.settings(), source.motion, twos) == (0, 4)
    pngs = _exported(dialog, qtbot, registered, tmp_path / "twos")
    assert len(pngs) == 4  # drawings
    with Image.open(tmp_path / "twos" / "animation.gif") as gif:
        delays = [gif.seek(n) or gif.info["duration"] for n in range(gif.n_frames)]
    assert sum(delays) == pytest.approx(1000 * 8 / 24, abs=25)  # still 8 frames at 24 fps
    dialog.close()


def test_camera_and_background_choices_reach_the_frames(registered, qtbot, tmp_path):
    dialog = registered.open_export()
    dialog.last.setValue(1)
    dialog.size.setValue(128)
    dialog.formats["svg"].setChecked(False)
    assert dialog.settings().camera == "" and dialog.settings().background is None
    front = iio.imread(_exported(dialog, qtbot, registered, tmp_path / "front")[0])
    assert front.shape == (128, 128, 4) and (front[..., 3] == 0).mean() > 0.5  # transparent
    dialog.camera.setCurrentIndex(dialog.camera.findData("side"))
    dialog.set_background_colour(QColor(20, 40, 200))
    assert dialog.settings().background == (20, 40, 200)
    assert dialog.colour_button.isEnabled()
    side = iio.imread(_exported(dialog, qtbot, registered, tmp_path / "side")[0])
    assert side.shape == (128, 128, 3)  # flattened onto the colour
    paper = (np.abs(side.astype(int) - (20, 40, 200)).max(axis=-1) <= 1)
    assert paper.mean() > 0.5 and paper[0, 0] and paper[-1, -1]
    # Seen from the side the shirt shows a flank (220 px) instead of its front (577 px).
    assert _shirt(side) < 0.6 * _shirt(front)
    dialog.background.setCurrentIndex(dialog.background.findText("White"))
    assert dialog.settings().background == (255, 255, 255)
    assert not dialog.colour_button.isEnabled()
    dialog.close()
