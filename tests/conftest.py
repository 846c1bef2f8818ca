"""Shared fixtures. Real third-party data is read only through ``shared_data``."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.shared_files import SHARED_DATA

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
# Renders in tests set up afresh and leave nothing in the user's cache (tests of the cache
# name their own folder).
os.environ.setdefault("SHEETANIM_CACHE", "off")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` beside the checkout; skips the test when it is absent."""
    root = Path(os.environ.get("SHEETANIM_SHARED_DATA", SHARED_DATA))
    if not root.is_dir():
        pytest.skip(f"shared data not found at {root}")
    return root


@pytest.fixture(scope="session")
def renderer():
    """One offscreen renderer for the whole session; skips where no EGL context can be made."""
    from sheetanim.render._renderer import FrameRenderer, RenderUnavailableError

    try:
        r = FrameRenderer()
    except RenderUnavailableError as exc:
        pytest.skip(str(exc))
    yield r
    r.close()


@pytest.fixture(scope="module")
def example():
    """``(project, sheet_image, renderer)``: the bundled example registered, once per module
    (tests/gui has its own ``example``: the main window with the sheet open)."""
    from sheetanim.render._renderer import FrameRenderer
    from tests.animation_fixtures import registered_example

    with FrameRenderer() as renderer:
        project, image = registered_example(renderer)
        yield project, image, renderer
