"""Write meshes/template.npz, the committed default template character.

Run from the repository root: ``.venv/bin/python meshes/make_template.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

from sheetanim.io.rigged_mesh_npz import write_rigged_mesh_npz
from sheetanim.template import generate_template, generator_key


def main() -> None:
    start = time.perf_counter()
    mesh = generate_template()
    seconds = time.perf_counter() - start
    path = Path(__file__).resolve().parent / "template.npz"
    write_rigged_mesh_npz(path, mesh, {"generator_key": generator_key()})
    print(f"{path}: {len(mesh.vertices)} vertices, {len(mesh.faces)} triangles, "
          f"generated in {seconds:.1f} s, {path.stat().st_size / 1024:.0f} KiB")


if __name__ == "__main__":
    main()
