import numpy as np
import pytest

from sheetanim.animation._export import ExportOptions, export_animation, parse_frame_range
from sheetanim.animation._frames import (
    AnimationJob,
    automatic_chunk_frames,
    curve_strokes,
    iter_animation_frames,
    layers_from_geometry,
    scaled_style,
)
from sheetanim.errors import InputError
from sheetanim.io.frame_writers import frame_path, read_manifest
from tests.animation_fixtures import walk_job


def test_scaled_style_scales_geometry_and_keeps_the_capture():
    from sheetanim.strokes._styles import bundled_style

    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    contour = np.column_stack([200 + 80 * np.cos(t), 300 + 250 * np.sin(t)])
    style = bundled_style("short", contour)
    half = scaled_style(style, 0.5)
    assert np.allclose(half.contour, style.contour * 0.5) and half.spacing == style.spacing / 2
    a, b = style.strokes[3], half.strokes[3]
    assert np.allclose(b.stroke.points, a.stroke.points * 0.5)
    assert b.stroke.width == a.stroke.width / 2
    assert np.array_equal(b.sample_indices, a.sample_indices)
    assert half.average_overlap == style.average_overlap
    with pytest.raises(InputError):
        scaled_style(style, 0.0)


def test_frame_range_parsing():
    assert parse_frame_range(None, 50) == (0, 50)
    assert parse_frame_range("10:20", 50) == (10, 20)
    assert parse_frame_range(":5", 50) == (0, 5)
    assert parse_frame_range("-10:", 50) == (40, 50)
    assert parse_frame_range("0:999", 50) == (0, 50)
    for bad in ("a:b", "20:10", "60:70"):
        with pytest.raises(InputError):
            parse_frame_range(bad, 50)


def test_frames_have_lines_colour_and_details_on_the_figure(example):
    from sheetanim.cli.demo_command import glasses_strokes

    project, _image, renderer = example
    from sheetanim.render._camera_paths import CameraPath

    job = walk_job(example, frames=(0, 3), size=160, camera=CameraPath.fixed(20.0),
               details=[("front", glasses_strokes(project.joints))])
    timings = {}
    frames = list(iter_animation_frames(job, range(0, 3), renderer=renderer, timings=timings))
    assert [f.frame for f in frames] == [0, 1, 2]
    for f in frames:
        mask = f.geometry.buffers.mask
        assert f.lines.shape == (160, 160, 4) and f.lines[..., 3].any()
        assert not (f.colour[..., 3] > 0)[~mask].any()  # colour only on the figure
        assert f.colour[..., 3][mask].min() > 0
        assert f.details[..., 3].any() and f.detail_strokes
        assert f.composite[..., 3][mask].min() == 255
    # Frame 0 synthesizes everything; later frames reuse some bones.
    assert frames[0].reused_bones == 0 and frames[2].reused_bones > 0
    assert set(timings) >= {"geometry", "strokes", "colour", "details", "raster"}
    with pytest.raises(InputError):
        next(iter_animation_frames(job, range(0, 10, 2), renderer=renderer))


def test_plain_curves_without_a_style(example):
    _, _, renderer = example
    job = walk_job(example, frames=(0, 2), lines=False, colour=False)
    assert job.style is None and job.colours is None
    frame = next(iter_animation_frames(job, range(0, 1), renderer=renderer))
    assert len(frame.strokes) == len(curve_strokes(frame.geometry.curves))
    assert frame.composite[..., 3].any()


def test_job_checks_its_inputs(example):
    job = walk_job(example)
    with pytest.raises(InputError):
        AnimationJob(job.mesh, job.motion, job.camera, (128, 128), (5, 5))
    with pytest.raises(InputError):
        AnimationJob(job.mesh, job.motion, job.camera, (0, 128), (0, 5))
    assert [list(c) for c in job.chunks()] == [[0, 1, 2], [3, 4, 5], [6, 7]]


def _files(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("frame_*.png"))}


def test_two_workers_write_byte_identical_frames(example, tmp_path):
    job = walk_job(example)
    one = export_animation(job, tmp_path / "one", ExportOptions(layers=True), workers=1,
                           renderer=example[2])
    two = export_animation(job, tmp_path / "two", ExportOptions(layers=True), workers=2)
    a, b = _files(tmp_path / "one"), _files(tmp_path / "two")
    # frames, lines, colour and details (the sheet's own line art draws the example: its
    # inner lines are details)
    assert one.rendered == two.rendered == 8 and len(a) == 8 * 4
    assert a == b


def test_an_interrupted_export_resumes_where_it_stopped(example, tmp_path):
    job = walk_job(example)
    out = tmp_path / "resumed"
    calls = []

    def stop_after_four(done, total):
        calls.append(done)
        if done == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        export_animation(job, out, ExportOptions(), renderer=example[2],
                         progress=stop_after_four)
    manifest = read_manifest(out)
    assert manifest["done"] == {0, 1, 2, 3}
    assert not frame_path(out, "composite", 4).exists()
    assert not [p for p in out.rglob(".*") if p.is_file()]  # no temporaries left
    again = export_animation(job, out, ExportOptions(), renderer=example[2])
    assert again.rendered == 4 and read_manifest(out)["done"] == set(range(8))
    clean = export_animation(job, tmp_path / "clean", ExportOptions(), renderer=example[2])
    assert clean.rendered == 8
    assert _files(out) == _files(tmp_path / "clean")
    # Nothing left to do: a third run renders nothing.
    assert export_animation(job, out, ExportOptions(), renderer=example[2]).rendered == 0


def test_automatic_chunks_are_long_and_depend_on_the_range_only():
    assert automatic_chunk_frames(10) == 24 and automatic_chunk_frames(192) == 24
    assert automatic_chunk_frames(1000) == 125 and automatic_chunk_frames(1001) == 126


def test_a_cancelled_frame_stops_at_once(example):
    from sheetanim.animation._frames import FrameCancelled

    renderer = example[2]
    job = walk_job(example)
    asked = []

    def cancelled():
        asked.append(1)
        return len(asked) > 3  # let a few bones through, then stop

    with pytest.raises(FrameCancelled):
        next(iter_animation_frames(job, range(0, 1), renderer=renderer, cancelled=cancelled))
    assert len(asked) == 4
    # Not cancelled: the very same frame as without the callback.
    plain = next(iter_animation_frames(job, range(0, 1), renderer=renderer))
    again = next(iter_animation_frames(job, range(0, 1), renderer=renderer,
                                       cancelled=lambda: False))
    assert np.array_equal(plain.composite, again.composite)


def test_layers_from_a_drafts_geometry_equal_the_frame_rendered_whole(example):
    from dataclasses import replace

    job = walk_job(example, size=96)
    renderer = example[2]
    whole = next(iter_animation_frames(job, range(5, 6), renderer=renderer))
    draft = next(iter_animation_frames(replace(job, style=None), range(5, 6),
                                       renderer=renderer))
    timings = {}
    styled = layers_from_geometry(job, draft.geometry, timings=timings)
    np.testing.assert_array_equal(styled.composite, whole.composite)
    assert len(styled.strokes) == len(whole.strokes) and timings["strokes"] > 0
    assert all(np.array_equal(a.points, b.points)
               for a, b in zip(styled.strokes, whole.strokes, strict=True))
    with pytest.raises(InputError, match="FrameGeometry"):
        layers_from_geometry(job, draft)
    with pytest.raises(InputError, match="within"):
        layers_from_geometry(replace(job, frame_range=(0, 3)), draft.geometry)


def test_a_turned_arms_colour_regions_cover_the_figure_in_its_colours(example):
    """The forearm folded in front of the shirt: regions without seams, in the PNG's colours."""
    from scipy.spatial.transform import Rotation

    from sheetanim.animation._setup import job_from_project
    from sheetanim.animation._sheet_pose import sheet_pose_motion
    from sheetanim.motion import Motion
    from sheetanim.render._camera_paths import CameraPath
    from tests.render.test_region_outlines import raster

    project, image, renderer = example
    pose = sheet_pose_motion(project, "front")
    rotations = pose.rotations.copy()
    for joint, euler in (("left_shoulder", (0, 0, -20)), ("left_elbow", (0, -110, 0))):
        j = pose.skeleton.names.index(joint)
        turn = Rotation.from_euler("xyz", euler, degrees=True)
        rotations[0, j] = (Rotation.from_quat(rotations[0, j]) * turn).as_quat()
    motion = Motion(pose.skeleton, rotations, pose.root_positions, pose.fps)
    job = job_from_project(project, motion, size=(256, 256), camera=CameraPath.fixed(0.0),
                           sheet_image=image, smoothing=None, renderer=renderer)
    frame = next(iter_animation_frames(job, range(1), renderer=renderer))
    regions = frame.colour_regions
    drawn = raster(regions, (256, 256))
    inside = frame.colour[..., 3] >= 128
    interior = cv2_erode(inside)
    assert not (drawn >= 250).all(axis=2)[interior].any()  # no seam between regions
    palette = {tuple(c) for c in job.palette.colours.tolist()}
    assert {tuple(c) for c in regions.colours.tolist()} <= palette
    # Where a region is painted, the PNG frame's colour layer has that colour (within the
    # palette's merging of shades, Delta E 8).
    png = frame.colour[..., :3].astype(int)
    for colour in regions.colours[1:]:
        here = (drawn == colour).all(axis=2) & interior
        if here.sum() > 50:
            assert np.median(np.abs(png[here] - colour).max(axis=1)) <= 24, colour
    skin = next(c for c in regions.colours[1:] if c[0] > 200 and c[1] > 150)
    shirt = next(c for c in regions.colours[1:] if c[0] > 150 and c[1] < 90)
    rows, cols = np.nonzero((drawn == shirt).all(axis=2))
    box = (drawn[rows.min():rows.max(), cols.min():cols.max()] == skin).all(axis=2)
    assert box.sum() > 100  # the forearm over the shirt is its own region


def cv2_erode(mask):
    import cv2

    return cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
