"""The demo's pictures stay byte-identical unless a change means to alter them.

``tests/data/demo_128.sha256`` holds the SHA-256 of every PNG that ``sheetanim demo --size 128
--cycles 1`` wrote (overlays, contact sheets, each frame's composite and layers). A change that
is meant to change the pictures rewrites the file (``sha256sum`` over the PNGs, paths relative
to the output folder) and says so in its commit.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from sheetanim.cli import main

HASHES = Path(__file__).resolve().parents[1] / "data" / "demo_128.sha256"


def _expected() -> dict[str, str]:
    pairs = (line.split(maxsplit=1) for line in HASHES.read_text().splitlines() if line.strip())
    return {name.strip(): digest for digest, name in pairs}


def test_demo_pictures_are_byte_identical(tmp_path, renderer):
    assert main(["demo", "--out", str(tmp_path), "--size", "128", "--cycles", "1"]) == 0
    got = {p.relative_to(tmp_path).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
           for p in sorted(tmp_path.rglob("*.png"))}
    expected = _expected()
    assert sorted(got) == sorted(expected)
    changed = [name for name in expected if got[name] != expected[name]]
    assert not changed, f"{len(changed)} of {len(expected)} pictures changed, e.g. {changed[:3]}"
