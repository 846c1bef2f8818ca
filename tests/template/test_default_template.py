"""load_template and where the default template comes from."""

from __future__ import annotations

from pathlib import Path

from sheetanim.template import generator_key, load_template
from sheetanim.template.default_template import cached_template_path, committed_template_path


def test_committed_file_is_small_and_current():
    path = committed_template_path()
    assert path.is_file()
    assert path.stat().st_size < 1_000_000
    mesh = load_template()
    assert 8000 <= len(mesh.faces) <= 20000


def test_cache_respects_xdg_cache_home(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cached_template_path() == tmp_path / "sheetanim" / f"template-{generator_key()}.npz"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cached_template_path().parent == Path.home() / ".cache" / "sheetanim"
