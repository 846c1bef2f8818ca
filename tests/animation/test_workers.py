"""Warm render workers: several exports through one set of processes, byte-identical to one
process, new processes after an interrupted export, none left running when the parent is
killed."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sheetanim.animation._export import ExportOptions, export_animation
from sheetanim.animation._workers import RenderWorkers
from sheetanim.errors import InputError
from sheetanim.io.frame_writers import read_manifest
from sheetanim.io.project_file import save_project
from tests.animation_fixtures import walk_job

REPO = Path(__file__).resolve().parents[2]


def _files(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("frame_*.png"))}


def test_warm_workers_serve_several_exports_and_recover_from_an_interruption(example,
                                                                             tmp_path):
    job = walk_job(example)
    reference = _files_after(export_animation(job, tmp_path / "one", ExportOptions(),
                                              renderer=example[2]), tmp_path / "one")
    with RenderWorkers(1) as warm:
        first = warm._procs[0]
        for name in ("a", "b"):
            report = export_animation(job, tmp_path / name, ExportOptions(), workers=warm,
                                      renderer=example[2])
            assert report.rendered == 8 and _files(tmp_path / name) == reference
        assert warm._procs == [first] and first.is_alive()  # the same process, still warm

        def stop_after_two(done, total):
            if done == 2:
                raise KeyboardInterrupt

        with pytest.raises(KeyboardInterrupt):
            export_animation(job, tmp_path / "c", ExportOptions(), workers=warm,
                             renderer=example[2], progress=stop_after_two)
        assert not first.is_alive()  # maybe mid-chunk: ended
        report = export_animation(job, tmp_path / "c", ExportOptions(), workers=warm,
                                  renderer=example[2])
        assert report.rendered < 8 and _files(tmp_path / "c") == reference
        assert warm._procs[0] is not first
    assert warm._procs == []
    with pytest.raises(InputError, match="worker"):
        RenderWorkers(0)


def _files_after(report, folder):
    assert report.rendered == 8
    return _files(folder)


def _children(pid):
    """Pids whose parent is ``pid`` (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _running(pid):
    try:  # a zombie has ended: it only waits to be reaped
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_workers_end_within_seconds_when_the_render_is_killed(example, tmp_path):
    folder = save_project(example[0], tmp_path / "hero.sheetanim")
    out = tmp_path / "out"
    command = [sys.executable, "-m", "sheetanim", "render", str(folder), "--motion",
               str(REPO / "motions" / "walk.bvh"), "--out", str(out), "--size", "128",
               "--workers", "2", "--no-progress"]
    render = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    workers = []
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and render.poll() is None:
            manifest = read_manifest(out)
            if manifest is not None and len(manifest["done"]) >= 4:
                break
            time.sleep(0.2)
        assert render.poll() is None, render.stderr.read().decode()[-2000:]
        workers = _children(render.pid)
        assert len(workers) >= 2  # two render workers (and multiprocessing's tracker)
        render.send_signal(signal.SIGKILL)
        render.wait()
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and any(_running(p) for p in workers):
            time.sleep(0.1)
        assert not [p for p in workers if _running(p)]
    finally:  # nothing left behind, whatever failed
        render.kill()
        for pid in workers + _children(render.pid):
            if _running(pid):
                os.kill(pid, signal.SIGKILL)
