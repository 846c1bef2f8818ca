"""GUI test fixtures: Qt offscreen, a main window with its own settings and recovery folder."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from tests.gui.gui_helpers import JOINTS, SHEET, close_window, make_window


@pytest.fixture
def window(qtbot, tmp_path):
    w = make_window(tmp_path)
    qtbot.addWidget(w)
    yield w
    qtbot.waitUntil(lambda: not w.jobs, timeout=60000)
    close_window(w)


@pytest.fixture
def example(window, qtbot):
    """The window with the example sheet open (front and side views, joints file)."""
    window.files.new_from_sheet(SHEET, joints=JOINTS)
    qtbot.waitUntil(lambda: window.doc.is_open or window.last_error, timeout=60000)
    assert window.last_error is None
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)
    return window




@pytest.fixture
def registered(example, qtbot):
    """The example sheet registered, with the bundled walk loaded."""
    from tests.gui.gui_helpers import WALK

    example.register()
    qtbot.waitUntil(lambda: not example.jobs, timeout=120000)
    assert example.last_error is None and example.doc.registration is not None
    assert example.files.load_motion(WALK)
    return example
