"""Atomic writes: readers see the old or the new file, never a part; modes follow the umask."""

from __future__ import annotations

import os
import stat
import threading

import pytest

from sheetanim.io.atomic import atomic_path, current_umask, write_atomically


@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield
    os.umask(old)


def test_mode_follows_umask_like_open(tmp_path, umask_027):
    """mkstemp makes 0o600; the saved file gets what open() would give (0o666 & ~umask)."""
    assert current_umask() == 0o027
    write_atomically(tmp_path / "a.json", lambda f: f.write(b"{}"))
    with open(tmp_path / "plain.json", "wb") as f:
        f.write(b"{}")
    mode = stat.S_IMODE(os.stat(tmp_path / "a.json").st_mode)
    assert mode == 0o640 == stat.S_IMODE(os.stat(tmp_path / "plain.json").st_mode)
    with atomic_path(tmp_path / "b.png") as tmp:
        tmp.write_bytes(b"x")
    assert stat.S_IMODE(os.stat(tmp_path / "b.png").st_mode) == 0o640


def test_failed_write_keeps_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "project.json"
    write_atomically(target, lambda f: f.write(b"old"))

    def fail(handle):
        handle.write(b"half")
        raise RuntimeError("disk gone")

    with pytest.raises(RuntimeError):
        write_atomically(target, fail)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["project.json"]


def test_concurrent_reader_never_sees_a_partial_or_missing_file(tmp_path):
    """A thread reads the file in a loop while it is saved 100 times with growing contents."""
    target = tmp_path / "project.json"
    versions = [(b"%03d" % i) * (1000 + 997 * i) for i in range(101)]
    write_atomically(target, lambda f: f.write(versions[0]))
    allowed = set(versions)
    bad, reads, done = [], [0], threading.Event()

    def reader():
        while not done.is_set():
            try:
                data = target.read_bytes()
            except FileNotFoundError:
                bad.append("missing")
                continue
            reads[0] += 1
            if data not in allowed:
                bad.append(f"partial: {len(data)} bytes")

    thread = threading.Thread(target=reader)
    thread.start()
    try:
        for data in versions[1:]:
            write_atomically(target, lambda f, d=data: f.write(d))
    finally:
        done.set()
        thread.join()
    assert bad == []
    assert reads[0] > 0
    assert target.read_bytes() == versions[-1]
    assert [p.name for p in tmp_path.iterdir()] == ["project.json"]
