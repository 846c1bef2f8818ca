"""Where the shared third-party data lies, for parametrising tests at collection time.

Kept out of ``conftest.py`` so test modules import it by a unique name (``tests/gui`` has a
conftest of its own).
"""

from __future__ import annotations

import os
from pathlib import Path

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def shared_bvh_files() -> list[Path]:
    """Every BVH file in the shared data (empty when the folder is absent)."""
    root = Path(os.environ.get("SHEETANIM_SHARED_DATA", SHARED_DATA)) / "bvh"
    return sorted(root.rglob("*.bvh")) if root.is_dir() else []
