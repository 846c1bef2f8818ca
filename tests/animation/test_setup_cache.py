"""The render set-up kept between runs: a hit gives the very job a fresh set-up gives, a
changed project or image makes a new entry, an entry that does not read back is made again."""

import numpy as np
import pytest

from sheetanim.animation._export import ExportOptions, job_fingerprint
from sheetanim.animation._setup_cache import ENTRY_SUFFIX, cached, fingerprint
from tests.animation_fixtures import walk_job


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("SHEETANIM_CACHE", str(folder))
    return folder


def _entries(folder):
    return sorted(folder.glob(f"*{ENTRY_SUFFIX}")) if folder.is_dir() else []


def test_a_second_set_up_reads_the_first_and_gives_the_same_job(example, cache, monkeypatch):
    monkeypatch.setenv("SHEETANIM_CACHE", "off")
    fresh = job_fingerprint(walk_job(example), ExportOptions())
    monkeypatch.setenv("SHEETANIM_CACHE", str(cache))
    first = walk_job(example)
    entries = _entries(cache)
    assert len(entries) == 2  # the sheet's set-up and the camera fit
    stamps = [p.read_bytes() for p in entries]
    second = walk_job(example)
    assert [p.read_bytes() for p in _entries(cache)] == stamps  # read, not made again
    assert job_fingerprint(first, ExportOptions()) == fresh
    assert job_fingerprint(second, ExportOptions()) == fresh
    # Another image (one pixel) or style is another set-up: a new entry, never the old one.
    project, image, renderer = example
    changed = image.copy()
    changed[image.shape[0] // 2, image.shape[1] // 3, :3] ^= 0x40
    other = walk_job((project, changed, renderer))
    assert len(_entries(cache)) == 3
    monkeypatch.setenv("SHEETANIM_CACHE", "off")
    assert job_fingerprint(other, ExportOptions()) == job_fingerprint(
        walk_job((project, changed, renderer)), ExportOptions())


def test_an_entry_that_does_not_read_back_is_made_again(cache):
    calls = []

    def make():
        calls.append(1)
        return {"texture": np.arange(6.0)}

    stats = {}
    key = fingerprint("test", np.arange(3))
    assert cached(key, make, stats)["texture"][5] == 5.0
    assert cached(key, make, stats)["texture"][5] == 5.0
    assert stats == {"miss": 1, "hit": 1} and len(calls) == 1
    (entry,) = _entries(cache)
    entry.write_bytes(entry.read_bytes()[: len(entry.read_bytes()) // 2])  # cut short
    assert cached(key, make, stats)["texture"][5] == 5.0
    assert stats == {"miss": 2, "hit": 1, "unreadable": 1} and len(calls) == 2
    assert cached(key, make, stats)["texture"][5] == 5.0 and stats["hit"] == 2


def test_the_cache_can_be_turned_off(monkeypatch, tmp_path):
    monkeypatch.setenv("SHEETANIM_CACHE", "off")
    stats = {}
    assert cached(fingerprint("x"), lambda: 1, stats) == 1
    assert cached(fingerprint("x"), lambda: 2, stats) == 2 and stats == {"miss": 2}


def test_the_fingerprint_follows_every_value_and_not_set_order():
    base = fingerprint({"a": np.zeros(3), "b": {"x", "y", "z"}})
    assert base == fingerprint({"b": {"z", "y", "x"}, "a": np.zeros(3)})
    assert base != fingerprint({"a": np.array([0.0, 0.0, 1e-12]), "b": {"x", "y", "z"}})
    assert base != fingerprint({"a": np.zeros(3, np.float32), "b": {"x", "y", "z"}})
    assert fingerprint((1, 2)) != fingerprint([1, 2]) != fingerprint("[1, 2]")
