"""Write the bundled example model sheet into this folder.

    .venv/bin/python examples/make_example_sheet.py [OUT_DIR]

Writes ``hero_sheet.png`` (the hand-drawn front + side sheet), ``hero_joints.json``
(``{"front": {joint: [x, y]}, "side": {...}}`` in sheet pixels, the layout
``sheetanim init --joints`` reads) and ``hero_masks/front.png``, ``side.png`` (each view's true
silhouette, white on black, sheet-sized). Try it with
``sheetanim init examples/hero_sheet.png --joints examples/hero_joints.json -o hero.sheetanim``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402

from sheetanim.examples import BUNDLED_EXAMPLE_FILES, bundled_example_sheet  # noqa: E402
from sheetanim.io.images import write_png  # noqa: E402
from sheetanim.io.joints_file import write_joints_file  # noqa: E402
from sheetanim.sheet import ViewJoints  # noqa: E402


def main(out_dir: Path) -> None:
    sheet = bundled_example_sheet()
    write_png(out_dir / BUNDLED_EXAMPLE_FILES["sheet"], sheet.image)
    # Rounded to 1/1000 px so the committed file reads well and compares exactly.
    write_joints_file(out_dir / BUNDLED_EXAMPLE_FILES["joints"],
                      {view: ViewJoints(view, joints.names, np.round(joints.positions, 3))
                       for view, joints in sheet.joints.items()})
    for view in ("front", "side"):
        write_png(out_dir / BUNDLED_EXAMPLE_FILES[f"{view}_mask"],
                  sheet.masks[view].astype("uint8") * 255)
    for key in BUNDLED_EXAMPLE_FILES.values():
        path = out_dir / key
        print(f"{path}  {path.stat().st_size / 1024:.0f} KiB")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
