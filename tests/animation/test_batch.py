"""A batch of shots on a two-worker LocalCluster against the same shots rendered one by one."""

import logging
from pathlib import Path

import pytest

from sheetanim.animation import check_shots, render_batch, render_project
from sheetanim.errors import InputError
from sheetanim.io.frame_writers import read_manifest
from sheetanim.io.shots_file import Shot
from tests.animation_fixtures import motion_file


@pytest.fixture(scope="module")
def project_folder(example, tmp_path_factory):
    from sheetanim.io.project_file import save_project

    project, _, _ = example
    return save_project(project, tmp_path_factory.mktemp("batch") / "hero.sheetanim")


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR,
                      env={"PYOPENGL_PLATFORM": "egl", "LP_NUM_THREADS": "1"}) as cluster, \
            Client(cluster) as client:
        yield client


def _shots(project: Path, folder: Path) -> list[Shot]:
    bvh = motion_file(folder, "run", fps=60.0)
    return [
        Shot("walk", project, "walk", folder / "walk", frames="0:4", camera="orbit:0:90",
             size=96, formats=("png", "mp4"), index=1),
        Shot("run", project, bvh, folder / "run", frames="1:4", camera="side",
             style="sketchy", size=96, fps=24, formats=("png", "gif", "sprite"), index=2),
        # A video alone: its frames go through PNGs between the workers, removed after.
        Shot("walk-follow", project, "walk", folder / "follow", frames="2:5", framing="follow",
             size=96, formats=("gif",), index=3),
    ]


def _one_by_one(shot: Shot, out: Path) -> None:
    """``shot`` as a single machine renders it, with ``render_project``."""
    from sheetanim.io.project_file import load_project
    from sheetanim.motion import default_motion

    project = load_project(shot.project)
    motion = shot.motion
    if isinstance(motion, str):
        motion = default_motion(motion, project.registered_mesh.skeleton)
    render_project(project, motion, out, size=shot.size, frames=shot.frames,
                   camera=shot.camera, framing=shot.framing, fps=shot.fps, style=shot.style,
                   formats=shot.formats)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_batch_gives_the_bytes_of_its_shots_rendered_one_by_one(project_folder, client,
                                                                  tmp_path):
    shots = _shots(project_folder, tmp_path / "batch")
    seen: dict[str, list[int]] = {}
    report = render_batch(shots, scheduler=client,
                          progress=lambda shot, done, total: seen.setdefault(
                              shot.name, []).append(done))
    assert report.workers == 2
    assert [(s.name, s.frames, s.rendered) for s in report.shots] == [
        ("walk", 4, 4), ("run", 3, 3), ("walk-follow", 3, 3)]
    assert report.shots[0].outputs == ("animation.mp4",)
    assert all(s.stages["setup"] > 0 for s in report.shots)  # each job built on a worker
    assert set(report.shots[1].outputs) == {"animation.gif", "sprite_sheet.png",
                                            "sprite_sheet.json"}
    assert sorted(p.name for p in shots[2].out.iterdir()) == ["animation.gif", "manifest.json"]
    assert {name: (done[0], done[-1]) for name, done in seen.items()} == {
        "walk": (0, 4), "run": (0, 3), "walk-follow": (0, 3)}
    for shot in shots:
        _one_by_one(shot, tmp_path / "single" / shot.out.name)
        batch, single = _files(shot.out), _files(tmp_path / "single" / shot.out.name)
        assert sorted(batch) == sorted(single), shot.name
        assert "manifest.json" in batch and len(batch) > 1
        for name in single:
            assert batch[name] == single[name], f"{shot.name}: {name}"


def test_an_interrupted_batch_keeps_its_finished_frames_and_resumes(project_folder, client,
                                                                    tmp_path):
    first, second = (Shot(name, project_folder, "walk", tmp_path / name, frames=frames,
                          size=64, formats=formats, index=i + 1)
                     for i, (name, frames, formats) in enumerate((
                         ("a", "0:3", ("png",)), ("b", "3:5", ("gif",)))))

    def interrupt(shot, done, total):
        if shot.name == "a" and done == total:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_batch([first, second], scheduler=client, progress=interrupt)
    assert read_manifest(first.out)["done"] == {0, 1, 2}
    assert sorted(p.name for p in (first.out / "frames").iterdir()) == [
        f"frame_{f:06d}.png" for f in range(3)]
    kept = _files(first.out / "frames")
    # The second shot's chunk ran beside the first's: it may have finished before Ctrl-C.
    before = read_manifest(second.out)
    finished = len(before["done"]) if before else 0
    report = render_batch([first, second], scheduler=client)
    assert [(s.frames, s.rendered) for s in report.shots] == [(3, 0), (2, 2 - finished)]
    assert _files(first.out / "frames") == kept
    # Whichever run assembled it (the interrupted one's assemble task may have run on), the
    # manifest records the finished GIF; frames are recorded only while their PNGs exist.
    manifest = read_manifest(second.out)
    assert manifest["outputs"] == ["animation.gif"] and manifest["done"] in ({3, 4}, set())
    gif = (second.out / "animation.gif").read_bytes()
    assert not (second.out / "frames").exists()
    # Run again once complete: nothing renders, the video is kept.
    report = render_batch([second], scheduler=client)
    assert report.shots[0].rendered == 0 and report.shots[0].outputs == ("animation.gif",)
    assert (second.out / "animation.gif").read_bytes() == gif


def test_a_shot_that_fails_on_a_worker_is_named(example, client, tmp_path):
    from sheetanim.io.project_file import save_project
    from sheetanim.project import Project

    project, _, _ = example
    bare = save_project(Project(project.name, dict(project.views), dict(project.joints)),
                        tmp_path / "bare.sheetanim")
    shot = Shot("bare", bare, "walk", tmp_path / "out", size=64, index=4,
                source=tmp_path / "SHOTS.toml")
    with pytest.raises(InputError, match=r"SHOTS.toml: shot 4 \('bare'\): .*register"):
        render_batch([shot], scheduler=client)


def test_shots_are_checked_before_a_cluster_starts(tmp_path):
    shot = Shot("a", tmp_path, "walk", tmp_path / "a", source=tmp_path / "SHOTS.toml")
    for bad, key in ((Shot("a", tmp_path, "walk", tmp_path / "a", camera="up"), "camera"),
                     (Shot("a", tmp_path, "walk", tmp_path / "a", style="ink"), "style")):
        with pytest.raises(InputError, match=rf"shot 1 \('a'\) {key}: "):
            check_shots([bad])
    with pytest.raises(InputError, match="at least one shot"):
        render_batch([])
    with pytest.raises(InputError, match="--workers"):
        render_batch([shot], scheduler="tcp://127.0.0.1:1", workers=2)
    with pytest.raises(InputError, match="--workers"):
        render_batch([shot], workers=0)
