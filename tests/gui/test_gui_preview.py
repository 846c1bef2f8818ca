"""Progressive preview frames: a quick draft of the requested frame first, its styled frame
after (real widgets, the real pipeline)."""

from __future__ import annotations

import numpy as np
from sheetanim_gui.qt_images import rgb_array

FRAME = 14


def _record(preview):
    """Every frame the preview shows: (result, caption, image on screen as RGB)."""
    shown = []
    preview.shown.connect(lambda r: shown.append(
        (r, preview.display.caption, rgb_array(preview.display.image))))
    return shown


def _of(shown, serial):
    return [s for s in shown if s[0].request.serial == serial]


def test_a_requested_frame_shows_a_draft_then_its_styled_frame(registered, qtbot):
    preview = registered.preview
    assert preview.styled.isChecked()  # frames are drawn with strokes by default
    shown = _record(preview)
    preview.set_azimuth(-40)  # an angle not drawn yet: nothing of it is cached
    registered.doc.set_frame(FRAME)
    serial = preview._serial
    qtbot.waitUntil(lambda: any(s[0].styled for s in _of(shown, serial)), timeout=60000)
    (draft, draft_caption, draft_image), *rest = _of(shown, serial)
    styled, styled_caption, styled_image = next(s for s in rest if s[0].styled)
    assert draft.draft and not draft.styled and draft.request.frame == FRAME
    assert draft_caption == f"frame {FRAME + 1} · drafting strokes…"
    assert styled.styled and not styled.draft
    assert styled_caption == f"frame {FRAME + 1} · strokes"
    # The styled lines replace the draft's plain curves: the images differ where lines are.
    changed = np.abs(styled_image.astype(int) - draft_image.astype(int)).max(axis=-1) > 40
    assert changed.sum() > 500
    # Same pose: the draft's geometry is the styled frame's (so drawing over either binds the
    # same), and the colours under the lines are the same.
    a, b = draft.layers.geometry.buffers, styled.layers.geometry.buffers
    assert np.array_equal(a.mask, b.mask) and np.array_equal(a.bone_ids, b.bone_ids)
    assert np.array_equal(draft.layers.colour, styled.layers.colour)

    # Back on a styled frame already drawn: shown at once, in strokes, no draft first.
    registered.doc.set_frame(FRAME + 1)
    registered.doc.set_frame(FRAME)
    again = _of(shown, preview._serial)
    assert again and again[0][0].styled and again[0][1] == f"frame {FRAME + 1} · strokes"
    assert np.array_equal(again[0][2], styled_image)

    # Without strokes, frames are plain lines, never drafts.
    preview.styled.setChecked(False)
    serial = preview._serial
    qtbot.waitUntil(lambda: bool(_of(shown, serial)), timeout=60000)
    plain = _of(shown, serial)[0]
    assert not plain[0].draft and not plain[0].styled and plain[1] == f"frame {FRAME + 1}"


def test_scrubbing_fast_styles_only_the_last_frame(registered, qtbot):
    preview = registered.preview
    shown = _record(preview)
    preview.set_azimuth(-100)
    first = preview._serial
    for value in range(0, 13):  # faster than frames draw: stale requests are replaced
        registered.timeline.slider.setValue(value)
    last = preview._serial
    qtbot.waitUntil(lambda: any(s[0].styled for s in _of(shown, last)), timeout=60000)
    qtbot.wait(300)  # a late styled frame of an older request would arrive by now
    requests = {s[0].request.serial for s in shown if s[0].request.serial > first}
    assert len(requests) < 13
    assert {s[0].request.serial for s in shown if s[0].styled} == {last}
    assert shown[-1][0].request.frame == 12 and shown[-1][1] == "frame 13 · strokes"


def test_stepping_by_a_stride_draws_the_next_step_ahead(registered, qtbot):
    """After a step of 10 frames (beyond the ±8 drawn around every frame), the frame one
    more step on is drawn ahead while idle and shown at once, without a draft first."""
    preview = registered.preview
    renderer = preview.renderer
    shown = _record(preview)
    preview.set_azimuth(140)  # nothing of this angle is cached
    frames = registered.doc.frame_count()
    assert frames > 23
    for frame in (3, 13):
        registered.doc.set_frame(frame)
        serial = preview._serial
        qtbot.waitUntil(lambda serial=serial: any(s[0].styled for s in _of(shown, serial)),
                        timeout=60000)
    assert renderer.stride == 10
    request = renderer.last
    key = renderer.cache.key(request, 23)
    qtbot.waitUntil(lambda: renderer.cache.has(request.source, key, True), timeout=60000)
    registered.doc.set_frame(23)
    first = _of(shown, preview._serial)[0]
    assert first[0].styled and first[0].seconds == 0.0 and first[0].request.frame == 23


def test_over_white_puts_a_straight_alpha_layer_on_white_paper():
    from sheetanim_gui.frame_preview import over_white

    rng = np.random.default_rng(3)
    layer = np.zeros((64, 80, 4), np.uint8)
    layer[10:40, 20:70] = rng.integers(0, 256, (30, 50, 4), dtype=np.uint8)
    layer[50, 5] = (0, 0, 0, 255)  # a lone opaque black pixel far from the rest
    expected = 255 - np.rint((255 - layer[..., :3].astype(float))
                             * layer[..., 3:].astype(float) / 255)
    image = over_white(layer)
    assert image.shape == (64, 80, 3) and image.dtype == np.uint8
    assert np.abs(image.astype(int) - expected).max() <= 1
    assert (image[50, 5] == 0).all() and (image[:10] == 255).all()
    assert (over_white(np.zeros((8, 8, 4), np.uint8)) == 255).all()
