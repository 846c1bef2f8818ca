import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sheetanim.cli import main
from sheetanim.io.bvh import read_bvh
from sheetanim.io.frame_writers import read_manifest
from tests.animation_fixtures import motion_file
from tests.shared_files import shared_bvh_files

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("render")
    folder = tmp / "hero.sheetanim"
    assert main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(folder), "--joints",
                 str(EXAMPLES / "hero_joints.json")]) == 0
    unregistered = tmp / "plain.sheetanim"
    assert main(["init", str(EXAMPLES / "hero_sheet.png"), "-o", str(unregistered),
                 "--joints", str(EXAMPLES / "hero_joints.json")]) == 0
    assert main(["register", str(folder)]) == 0
    return folder, unregistered


def _bvh(shared_data, name="makehuman/walk1.bvh"):
    return shared_data / "bvh" / name


def test_render_writes_every_format_and_json_last(project, shared_data, tmp_path, capsys):
    folder, _ = project
    out = tmp_path / "out"
    capsys.readouterr()
    assert main(["render", str(folder), "--motion", str(_bvh(shared_data)), "--out", str(out),
                 "--frames", "0:4", "--size", "96", "--format", "png,svg,mp4,gif,sprite",
                 "--layers", "--camera", "side", "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out.strip().splitlines()[-1])
    assert set(summary) == {"frames", "seconds", "fps", "stages"} and summary["frames"] == 4
    assert {"geometry", "strokes", "colour", "raster", "write"} <= set(summary["stages"])
    assert "4/4 frames" in captured.err  # the progress bar
    for sub in ("frames", "lines", "colour", "svg"):
        assert len(list((out / sub).iterdir())) == 4, sub
    for name in ("animation.mp4", "animation.gif", "sprite_sheet.png", "sprite_sheet.json"):
        assert (out / name).stat().st_size > 0
    atlas = json.loads((out / "sprite_sheet.json").read_text())
    assert [f["frame"]["w"] for f in atlas["frames"].values()] == [96] * 4  # the asked size
    assert read_manifest(out)["done"] == {0, 1, 2, 3}


def test_render_without_registration_says_to_register(project, shared_data, tmp_path, capsys):
    _, unregistered = project
    code = main(["render", str(unregistered), "--motion", str(_bvh(shared_data)), "--out",
                 str(tmp_path / "x")])
    assert code == 2
    assert "sheetanim register" in capsys.readouterr().err


def test_bad_arguments_are_input_errors(project, shared_data, tmp_path, capsys):
    folder, _ = project
    base = ["render", str(folder), "--motion", str(_bvh(shared_data)), "--out",
            str(tmp_path / "x")]
    for extra in (["--format", "png,avi"], ["--camera", "upside"], ["--frames", "9:3"],
                  ["--style", "crayon"], ["--size", "4"]):
        assert main(base + extra) == 2, extra
    assert "--format" in capsys.readouterr().err
    for fps in ("1e300", "1e-300", "nan", "0", "241"):  # 1e300 wrote an empty video, exit 0
        assert main([*base, "--format", "mp4", "--fps", fps]) == 2, fps
        assert "--fps: expected a video frame rate of 1 to 240" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def _command(folder, bvh, out, *extra):
    return [sys.executable, "-m", "sheetanim", "render", str(folder), "--motion", str(bvh),
            "--out", str(out), "--size", "128", "--no-progress", *extra]


def test_killed_render_completes_when_run_again(project, shared_data, tmp_path):
    folder, _ = project
    bvh = _bvh(shared_data, "cmu_01_01/01_01.bvh")
    out = tmp_path / "killed"
    env = {**os.environ, "PYOPENGL_PLATFORM": "egl"}
    proc = subprocess.Popen(_command(folder, bvh, out, "--frames", "0:40"), cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            manifest = read_manifest(out)
            if manifest is not None and len(manifest["done"]) >= 5:
                break
            if proc.poll() is not None:
                pytest.fail("the render finished before it could be interrupted")
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    partial = read_manifest(out)["done"]
    assert 5 <= len(partial) < 40
    rerun = subprocess.run(_command(folder, bvh, out, "--frames", "0:40", "--json"), cwd=REPO,
                           env=env, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert read_manifest(out)["done"] == set(range(40))
    assert not [p for p in out.rglob(".*") if p.is_file()]
    # The resumed frames are the frames of an uninterrupted run.
    fresh = tmp_path / "fresh"
    assert main(["render", str(folder), "--motion", str(bvh), "--out", str(fresh), "--size",
                 "128", "--no-progress", "--frames", "0:40"]) == 0
    for f in range(40):
        name = f"frame_{f:06d}.png"
        assert (out / "frames" / name).read_bytes() == (fresh / "frames" / name).read_bytes()


def test_two_workers_give_the_same_pngs(project, shared_data, tmp_path):
    folder, _ = project
    bvh = _bvh(shared_data, "cmu_01_01/01_01.bvh")
    runs = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        assert main(["render", str(folder), "--motion", str(bvh), "--out", str(out), "--size",
                     "96", "--frames", "0:30", "--workers", str(workers), "--layers",
                     "--no-progress"]) == 0
        runs[workers] = {p.relative_to(out): p.read_bytes() for p in out.rglob("*.png")}
    # frames, lines, colour, details (the sheet's line art's inner lines)
    assert len(runs[1]) == 30 * 4 and runs[1] == runs[2]


@pytest.mark.parametrize("bvh", shared_bvh_files(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shared_bvh_renders(project, shared_data, tmp_path, bvh):
    folder, _ = project
    out = tmp_path / "bvh"
    assert main(["render", str(folder), "--motion", str(bvh), "--out", str(out), "--size", "80",
                 "--frames", "0:3", "--no-progress"]) == 0
    frames = read_bvh(bvh).frames
    assert len(list((out / "frames").iterdir())) == min(3, frames)


def test_skeleton_corrections_in_the_project_apply_from_their_frame(project, tmp_path):
    import shutil

    import imageio.v3 as iio
    import numpy as np

    from sheetanim.io.project_file import load_project, save_project
    from sheetanim.motion import SkeletonEdit, retarget

    folder, _ = project
    walk = REPO / "motions" / "walk.bvh"
    edited = tmp_path / "edited.sheetanim"
    shutil.copytree(folder, edited)
    stored = load_project(edited)
    motion = retarget(read_bvh(walk), stored.registered_mesh.skeleton).motion
    wrist = motion.skeleton.index("left_wrist")
    target = motion.positions[2, wrist] + np.array([0.0, 0.35, 0.1])
    edit = SkeletonEdit(2, "left_wrist", target)
    save_project(stored.with_layers(edits=(edit,)), edited)
    outs = {}
    # Two ranges: the shot framing fits each range's frames, and the raised wrist of frames
    # 2-3 would reframe a range holding them all.
    for name, proj in (("plain", folder), ("edited", edited)):
        outs[name] = tmp_path / name
        for span in ("0:2", "2:4"):
            assert main(["render", str(proj), "--motion", str(walk), "--out",
                         str(outs[name] / span.replace(":", "_")), "--frames", span, "--size",
                         "96", "--no-smoothing", "--no-progress"]) == 0
    frames = sorted(p.relative_to(outs["plain"]) for p in outs["plain"].glob("*/frames/*"))
    same = [np.array_equal(iio.imread(outs["plain"] / f), iio.imread(outs["edited"] / f))
            for f in frames]
    assert same == [True, True, False, False]


@pytest.mark.parametrize("view", ["front", "side"])
def test_sheet_pose_lies_over_the_drawn_view(project, tmp_path, capsys, view):
    """--pose sheet: the view's registered pose through its own camera, the view's box in
    size; its silhouette covers the drawn one (the strokes along the outline stick out by
    half their width: 0.95 on the bundled example's front, the mesh alone 0.99)."""
    import imageio.v3 as iio
    import numpy as np

    from sheetanim.io.project_file import load_project

    folder, _ = project
    out = tmp_path / view
    assert main(["render", str(folder), "--pose", "sheet", "--camera", view, "--out", str(out),
                 "--layers", "--size", "64", "--no-progress"]) == 0
    sheet_view = load_project(folder).views[view]
    frames = sorted((out / "frames").iterdir())
    assert len(frames) == 1
    for sub in ("lines", "colour", "details"):
        assert len(list((out / sub).iterdir())) == 1, sub
    frame = iio.imread(frames[0])
    assert frame.shape[:2] == sheet_view.mask.shape  # --size is ignored
    # Covered: at least half a pixel (the strokes' antialiased rims are not the figure).
    drawn, ours = sheet_view.mask, frame[..., 3] >= 128
    iou = np.count_nonzero(drawn & ours) / np.count_nonzero(drawn | ours)
    assert iou >= 0.95, iou


def test_sheet_pose_names_the_views(project, tmp_path, capsys):
    folder, _ = project
    assert main(["render", str(folder), "--pose", "sheet", "--camera", "back", "--out",
                 str(tmp_path / "x")]) == 2
    assert "--camera" in capsys.readouterr().err
    assert main(["render", str(folder), "--out", str(tmp_path / "y")]) == 2
    assert "--motion" in capsys.readouterr().err


def test_a_120_fps_clip_at_24_fps_has_a_fifth_of_the_frames_and_its_duration(project,
                                                                             tmp_path):
    from PIL import Image

    folder, _ = project
    bvh = motion_file(tmp_path)
    source = read_bvh(bvh)
    out = tmp_path / "24"
    assert main(["render", str(folder), "--motion", str(bvh), "--out", str(out), "--fps", "24",
                 "--size", "64", "--format", "mp4,gif", "--no-progress"]) == 0
    assert not (out / "frames").exists()  # a video alone leaves no PNG
    start, frames = read_manifest(out)["frames"]
    assert start == 0 and frames == round(source.frames / 5)
    duration = source.frames * source.frame_time
    assert _mp4_rate_and_frames(out / "animation.mp4") == (24.0, frames)
    with Image.open(out / "animation.gif") as gif:
        delays = [gif.seek(n) or gif.info["duration"] for n in range(gif.n_frames)]
    assert min(delays) >= 20 and sum(delays) == pytest.approx(1000 * duration, abs=25)
    # On twos: half the drawings, each held two frames of the 24 fps video.
    twos = tmp_path / "twos"
    assert main(["render", str(folder), "--motion", str(bvh), "--out", str(twos), "--fps", "24",
                 "--on-twos", "--size", "64", "--format", "mp4", "--no-progress"]) == 0
    drawings = read_manifest(twos)["frames"][1]
    assert drawings == round(source.frames / 10)
    assert _mp4_rate_and_frames(twos / "animation.mp4") == (24.0, 2 * drawings)


def test_the_default_rate_is_the_bvh_rate_rounded_to_a_common_one(project, tmp_path):
    folder, _ = project
    bvh = motion_file(tmp_path, fps=120.0)
    out = tmp_path / "default"
    assert main(["render", str(folder), "--motion", str(bvh), "--out", str(out), "--size", "48",
                 "--format", "mp4", "--no-progress", "--no-smoothing"]) == 0
    rate, count = _mp4_rate_and_frames(out / "animation.mp4")
    assert rate == 60.0 and count == round(read_bvh(bvh).frames / 2)


def _mp4_rate_and_frames(path):
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    return meta["fps"], sum(1 for _ in reader)


def test_layered_ora_frames_and_an_xdts_sheet_of_the_cells(project, tmp_path):
    import zipfile

    import imageio.v3 as iio
    import numpy as np

    from sheetanim.io.xdts import read_xdts

    folder, _ = project
    out = tmp_path / "layered"
    assert main(["render", str(folder), "--motion", str(motion_file(tmp_path, fps=30.0)),
                 "--out", str(out), "--frames", "0:3", "--size", "64", "--format", "ora,xdts",
                 "--layers", "--on-twos", "--no-progress"]) == 0
    oras = sorted((out / "ora").iterdir())
    assert [p.name for p in oras] == [f"frame_{f:06d}.ora" for f in range(3)]
    assert read_manifest(out)["outputs"] == ["animation.xdts"]
    with zipfile.ZipFile(oras[1]) as ora:
        assert ora.infolist()[0].filename == "mimetype"
        assert ora.read("mimetype") == b"image/openraster"
        names = set(ora.namelist())
        assert {"stack.xml", "mergedimage.png", "Thumbnails/thumbnail.png",
                "data/lines.png", "data/colour.png"} <= names
        merged = iio.imread(ora.read("mergedimage.png"))
    assert np.array_equal(merged, iio.imread(out / "frames" / "frame_000001.png"))
    sheet = read_xdts(out / "animation.xdts")
    table = sheet["timeTables"][0]
    assert table["duration"] == 6  # three drawings on twos
    names = table["timeTableHeaders"][0]["names"]
    assert names[0] == "colour" and names[-1] == "lines"
    for name, track in zip(names, table["fields"][0]["tracks"], strict=True):
        cells = [(f["frame"], f["data"][0]["values"][0]) for f in track["frames"]]
        assert cells == [(0, "0"), (2, "1"), (4, "2"), (6, "SYMBOL_NULL_CELL")]
        for _, cell in cells[:-1]:  # every cell is a PNG of that column's folder
            assert (out / name / f"frame_{int(cell):06d}.png").is_file()


def test_the_progress_bar_counts_only_frames_rendered_now_and_shows_the_time_left():
    import io
    import re

    from sheetanim.cli.render_command import _ProgressBar

    stream = io.StringIO()
    bar = _ProgressBar(stream)
    bar(30, 40)  # a resumed render: 30 frames were complete already
    for done in range(31, 41):
        time.sleep(0.02)
        bar(done, 40)
    text = stream.getvalue()
    assert "40/40 frames" in text
    rates = [float(r) for r in re.findall(r"([0-9.]+)frame/s", text)]
    # Ten frames in about 0.2 s: tens a second, not (30 + n) / elapsed (hundreds).
    assert rates and max(rates) < 80, rates
    assert re.search(r"\[00:00<00:0\d", text)  # elapsed < remaining


def test_a_complete_render_run_again_reports_no_rate(project, tmp_path, capsys):
    folder, _ = project
    bvh = motion_file(tmp_path, fps=30.0)
    command = ["render", str(folder), "--motion", str(bvh), "--out", str(tmp_path / "again"),
               "--frames", "0:2", "--size", "48", "--no-progress"]
    assert main(command) == 0
    capsys.readouterr()
    assert main([*command, "--json"]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["fps"] is None
    assert main(command) == 0
    assert "all 2 frames were complete already" in capsys.readouterr().out


def test_a_streamed_render_over_two_processes_exits_without_a_traceback(project, tmp_path):
    """The worker's shared-memory frame ring leaves the resource tracker quiet at exit.

    Two chunks (2 x MIN_CHUNK_FRAMES frames), so the worker process renders one and hands its
    frames through the ring; the tracker reports at the command's exit, on its stderr.
    """
    folder, _ = project
    bvh = motion_file(tmp_path)
    out = tmp_path / "streamed"
    env = {**os.environ, "PYOPENGL_PLATFORM": "egl"}
    command = _command(folder, bvh, out, "--size", "64", "--frames", "0:48", "--format", "mp4",
                       "--workers", "2")
    # stderr stays open until the resource tracker (which inherits it) has exited too.
    run = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert (out / "animation.mp4").is_file()
    for word in ("Traceback", "resource_tracker", "leaked"):
        assert word not in run.stderr, run.stderr


@contextlib.contextmanager
def _tmpfs(folder, options):
    """A small tmpfs mounted on ``folder`` (root only; skips where mounting is refused)."""
    folder.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {mounted.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def _render_error(project, out, capsys, *extra):
    """The exit status and the one stderr line of a small render into ``out``."""
    folder, _ = project
    status = main(["render", str(folder), "--motion", str(REPO / "motions" / "walk.bvh"),
                   "--out", str(out), "--size", "64", "--frames", "0:3", "--no-progress",
                   *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def test_an_output_folder_under_a_file_is_one_line(project, tmp_path, capsys):
    (tmp_path / "a_file").write_text("not a folder")
    line = _render_error(project, tmp_path / "a_file" / "sub", capsys)
    assert line.startswith("sheetanim: error: ") and str(tmp_path / "a_file") in line
    assert "choose another path" in line
    line = _render_error(project, tmp_path / "a_file", capsys)  # the output is a file
    assert str(tmp_path / "a_file") in line and "not a folder" in line


def test_a_read_only_output_folder_is_one_line_naming_it(project, tmp_path, capsys):
    """chmod 0o500 for a user; root ignores modes, so there a read-only tmpfs."""
    if os.geteuid() == 0:
        with _tmpfs(tmp_path / "ro", "ro,size=64k") as folder:
            line = _render_error(project, folder / "out", capsys)
        assert "Read-only file system" in line and "writable disk" in line
    else:
        folder = tmp_path / "ro"
        folder.mkdir(mode=0o500)
        try:
            line = _render_error(project, folder / "out", capsys)
        finally:
            folder.chmod(0o700)
        assert "Permission denied" in line and "write to" in line
    assert str(folder / "out") in line


def test_a_full_disk_is_one_line_naming_the_output(project, tmp_path, capsys):
    """A 96 KiB tmpfs fills during the render: ENOSPC, one line naming the output folder."""
    with _tmpfs(tmp_path / "full", "size=96k") as folder:
        line = _render_error(project, folder / "out", capsys, "--frames", "0:40",
                             "--size", "128")
    assert "No space left on device" in line and "free some disk space" in line
    assert str(folder / "out") in line
