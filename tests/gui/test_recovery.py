"""Autosaves survive a crash at any moment of the next autosave (issue 16 item 5)."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import pytest
from sheetanim_gui import recovery as recovery_module
from sheetanim_gui.recovery import Recovery

from sheetanim.io.project_file import load_project

LEGACY = Path(__file__).resolve().parents[1] / "data" / "legacy_project" / "legacy.sheetanim"


@pytest.fixture
def project(tmp_path):
    shutil.copytree(LEGACY, tmp_path / "legacy.sheetanim")
    return load_project(tmp_path / "legacy.sheetanim")


def test_a_crash_during_an_autosave_keeps_the_last_one(project, tmp_path, monkeypatch):
    session = Recovery(tmp_path / "recovery")
    first = session.save(project, None)

    def crash(*args, **kwargs):
        raise OSError("killed while writing")

    monkeypatch.setattr(recovery_module, "save_project", crash)
    with pytest.raises(OSError):
        session.save(replace(project, name="renamed"), None)
    # What a new window finds after this session died here: the last complete autosave.
    entries = Recovery(tmp_path / "recovery").pending()
    assert [e.autosave for e in entries] == [first]
    assert Recovery.load(entries[0]).layers.style == project.layers.style


def test_each_autosave_replaces_the_last(project, tmp_path):
    session = Recovery(tmp_path / "recovery")
    session.save(project, None)
    newest = session.save(replace(project, name="renamed"), None)
    entries = Recovery(tmp_path / "recovery").pending()
    assert [e.autosave for e in entries] == [newest]
    assert sorted(p.name for p in (tmp_path / "recovery").iterdir()) == sorted(
        [newest.name, newest.with_suffix(".json").name])
    session.discard()
    assert Recovery(tmp_path / "recovery").pending() == []
