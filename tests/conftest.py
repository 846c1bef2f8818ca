"""Shared fixtures. Real third-party data is read only through ``shared_data``."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

_SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` beside the checkout; skips the test when it is absent."""
    root = Path(os.environ.get("SHEETANIM_SHARED_DATA", _SHARED))
    if not root.is_dir():
        pytest.skip(f"shared data not found at {root}")
    return root


def shared_bvh_files() -> list[Path]:
    """Every BVH file in the shared data (empty when the folder is absent)."""
    root = Path(os.environ.get("SHEETANIM_SHARED_DATA", _SHARED)) / "bvh"
    return sorted(root.rglob("*.bvh")) if root.is_dir() else []
