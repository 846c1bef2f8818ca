"""Autosaves survive a crash at any moment of the next autosave (issue 16 item 5)."""

from __future__ import annotations

import gc
import os
import shutil
import signal
import subprocess
import sys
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
    del session  # the session ends here without a clean close: its lock goes with it
    gc.collect()
    # What a new window finds after this session died here: the last complete autosave.
    entries = Recovery(tmp_path / "recovery").pending()
    assert [e.autosave for e in entries] == [first]
    assert Recovery.load(entries[0]).layers.style == project.layers.style


def test_each_autosave_replaces_the_last(project, tmp_path):
    session = Recovery(tmp_path / "recovery")
    session.save(project, None)
    newest = session.save(replace(project, name="renamed"), None)
    assert sorted(p.name for p in (tmp_path / "recovery").iterdir()
                  if p.suffix != ".lock") == sorted([newest.name, newest.with_suffix(".json").name])
    session.discard()
    assert Recovery(tmp_path / "recovery").pending() == []


def test_an_open_windows_autosave_is_not_offered_nor_deleted(project, tmp_path):
    """A second window in the same process sees the first one's autosave as open, not a
    crash (it used to offer it, and "No" deleted it), and says so in one line."""
    first = Recovery(tmp_path / "recovery")
    autosave = first.save(project, None)
    second = Recovery(tmp_path / "recovery")
    assert second.pending() == []
    note = second.describe_open_elsewhere()
    assert note.count("\n") == 0 and f"process {os.getpid()}" in note
    assert "legacy" in note and "still open" in note
    assert autosave.is_dir() and autosave.with_suffix(".json").is_file()


CHILD = """
import sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[3])
from sheetanim_gui.recovery import Recovery
from sheetanim.io.project_file import load_project
session = Recovery(Path(sys.argv[1]))
session.save(load_project(sys.argv[2]), None)
print("saved", flush=True)
time.sleep(120)
"""


def test_another_processs_autosave_waits_while_it_lives_and_is_offered_once_killed(
        project, tmp_path):
    """The autosave of a live process is left alone; after kill -9 its lock is taken over and
    its autosave offered to one window only."""
    gui = str(Path(__file__).resolve().parents[2] / "gui")
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path / "recovery"),
                              str(tmp_path / "legacy.sheetanim"), gui],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "saved"
        window = Recovery(tmp_path / "recovery")
        assert window.pending() == []
        assert f"process {child.pid}" in window.describe_open_elsewhere()
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
        child.stdout.close()
    entries = window.pending()
    assert [e.name for e in entries] == ["legacy"] and window.describe_open_elsewhere() is None
    assert Recovery(tmp_path / "recovery").pending() == []  # claimed by the first window
    assert Recovery.load(entries[0]).name == "legacy"
    window.forget(entries[0])
    assert Recovery(tmp_path / "recovery").pending() == []
    assert sorted(p.suffix for p in (tmp_path / "recovery").iterdir()) == []
