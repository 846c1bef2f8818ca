"""Warm render workers: several exports through one set of processes, byte-identical to one
process, new processes after an interrupted export."""

import pytest

from sheetanim.animation._export import ExportOptions, export_animation
from sheetanim.animation._workers import RenderWorkers
from sheetanim.errors import InputError
from tests.animation_fixtures import walk_job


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
