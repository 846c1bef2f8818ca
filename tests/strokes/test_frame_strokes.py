"""Frame strokes on the bundled example character: every bundled style on frames of the default
motions (fidelity, coverage, style distance), exactness at the default rate, curve joining, the
sheet-scale camera, rendering and bad input."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.render._bone_curves import BoneCurve, FrameCurves
from sheetanim.strokes._capture import capture_strokes
from sheetanim.strokes._frame_strokes import (
    frame_strokes,
    joined_curves,
    render_frame_strokes,
    sheet_scale_camera,
)
from sheetanim.strokes._metrics import coverage, fidelity, style_distance
from sheetanim.strokes._sampling import resample_polyline
from sheetanim.strokes._stroke import Stroke
from sheetanim.strokes._styles import BREAK_PENALTIES, STYLE_NAMES, bundled_style
from sheetanim.strokes._synthesis import sampled_boundaries, synthesize_curve
from sheetanim.strokes._synthesis_reference import synthesize_curve_reference

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SIZE = 1024  # the sheet's pixel scale: the figure is ~850 px tall, so frames are 1024 px
FRAMES = {"walk": 5, "run": 10, "jump": 30, "dance": 40}


@pytest.fixture(scope="module")
def example():
    """The registered example sheet, its four bundled styles and one frame per motion."""
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.sheet_image import read_sheet_image
    from sheetanim.motion._default_motions import default_motion
    from sheetanim.registration._register import register_sheet
    from sheetanim.render._frame_geometry import iter_frame_geometry
    from sheetanim.render._renderer import FrameRenderer, RenderUnavailableError
    from sheetanim.sheet._tracing import trace_views

    image = read_sheet_image(EXAMPLES / "hero_sheet.png")
    views = trace_views(image)
    try:
        renderer = FrameRenderer()
    except RenderUnavailableError as error:
        pytest.skip(f"no offscreen GL: {error}")
    with renderer:
        reg = register_sheet(views, read_joints_file(EXAMPLES / "hero_joints.json"),
                             renderer=renderer)
        sheet_camera = reg.poses["front"].camera

        def camera(frame, vertices):
            centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
            return sheet_scale_camera(sheet_camera, centre, SIZE, SIZE, azimuth_deg=25.0)

        frames = []
        for name, frame in FRAMES.items():
            motion = default_motion(name, reg.mesh.skeleton)
            frames += list(iter_frame_geometry(reg.mesh, motion, camera, frames=[frame],
                                               renderer=renderer))
    contour = views["front"].contour
    styles = {name: bundled_style(name, contour, image=image) for name in STYLE_NAMES}
    outputs = {name: [frame_strokes(g, style) for g in frames]
               for name, style in styles.items()}
    return sheet_camera, styles, frames, outputs


@pytest.mark.parametrize("name", STYLE_NAMES)
def test_strokes_follow_and_cover_every_frame(example, name):
    _, _, frames, outputs = example
    for geometry, strokes in zip(frames, outputs[name], strict=True):
        assert strokes and all(isinstance(s, Stroke) for s in strokes)
        assert fidelity(strokes, geometry.curves) >= 0.95, (name, geometry.frame)
        assert coverage(strokes, geometry.curves) >= 0.95, (name, geometry.frame)


def pooled_style_distance(example, name):
    """Length differences over every test frame's strokes; overlap averaged over frames."""
    _, styles, frames, outputs = example
    style = styles[name]
    lengths = np.array([s.length for out in outputs[name] for s in out])
    captured = np.array([c.stroke.length for c in style.strokes])
    overlaps = [style_distance(out, g.curves, style) for out, g in
                zip(outputs[name], frames, strict=True)]
    out_overlap = np.mean([d.mean_overlap_output for d in overlaps])
    cap_overlap = overlaps[0].mean_overlap_captured
    return (abs(np.median(lengths) - np.median(captured)) / np.median(captured),
            abs(lengths.mean() - captured.mean()) / captured.mean(),
            abs(out_overlap - cap_overlap) / max(cap_overlap, 2.0))


@pytest.mark.parametrize("name", STYLE_NAMES)
def test_stroke_lengths_and_overlap_stay_within_15_percent(example, name):
    median, mean, overlap = pooled_style_distance(example, name)
    assert median <= 0.15 and mean <= 0.15 and overlap <= 0.15, (median, mean, overlap)


def test_strokes_longer_than_a_posed_outline_allows_come_out_shorter(example):
    """The known limit: captured strokes of 350 px (the sheet's outline cut in even pieces) are
    longer than any rigid copy that follows a posed body within 2 px, so at the long style's
    b_p the output covers the frame with strokes about a third as long."""
    _, styles, frames, _ = example
    loop = resample_polyline(styles["long"].contour, 1.0, closed=True)
    starts = np.arange(0, len(loop) - 350, 340)
    strokes = [Stroke.from_points(loop[a:a + 350]) for a in starts]
    style = dataclasses.replace(capture_strokes(strokes, loop, spacing=5.0),
                                break_penalty=BREAK_PENALTIES["long"])
    out = frame_strokes(frames[0], style)
    lengths = np.array([s.length for s in out])
    assert np.median(lengths) < 0.5 * 350
    assert coverage(out, frames[0].curves) >= 0.95


def test_fast_equals_reference_at_the_default_rate(example):
    _, styles, frames, _ = example
    style = styles["short"]
    boundaries = sampled_boundaries(joined_curves(frames[0].curves), style)
    short = sorted(boundaries, key=lambda bc: len(bc[0]))[len(boundaries) // 2:][:2]
    for boundary, _ in short:
        boundary = boundary[:40]
        fast = synthesize_curve(boundary, style)
        reference = synthesize_curve_reference(boundary, style)
        assert fast.pieces == reference.pieces
        assert fast.cost == pytest.approx(reference.cost, rel=1e-9, abs=1e-9)


def test_sheet_scale_camera_keeps_metres_per_pixel(example):
    sheet_camera = example[0]
    camera = sheet_scale_camera(sheet_camera, np.zeros(3), 300, 200)
    assert 2 * camera.ymag / camera.height == pytest.approx(
        2 * sheet_camera.ymag / sheet_camera.height)
    assert camera.width == 300 and camera.is_orthographic
    with pytest.raises(InputError, match="orthographic"):
        sheet_scale_camera(Camera.perspective_view(np.zeros(3), 3.0), np.zeros(3), 10, 10)


def test_joined_curves_chain_continuations_only():
    t = np.linspace(0, 1, 20)[:, None]
    a = np.hstack([40 * t, 0 * t])
    b = np.hstack([41 + 40 * t, 0 * t])  # continues a (1 px gap)
    corner = np.hstack([81 + 0 * t, 1 + 40 * t])  # turns 90 degrees after b
    chains = joined_curves([(corner, False), (b, False), (a, False)])
    lengths = sorted(len(p) for p, _ in chains)
    assert lengths == [20, 40] and not any(c for _, c in chains)
    square = [np.hstack([40 * t, 0 * t]), np.hstack([40 + 0 * t, 40 * t]),
              np.hstack([40 - 40 * t, 40 + 0 * t]), np.hstack([0 * t, 40 - 40 * t])]
    (loop, closed), = joined_curves([(p, False) for p in square], max_turn_deg=95.0)
    assert closed and len(loop) == 80
    curves = FrameCurves((BoneCurve(1, "silhouette", a, False),
                          BoneCurve(2, "silhouette", b, False)), 100, 100)
    (chain, closed), = joined_curves(curves)
    assert len(chain) == 40 and not closed


def test_render_frame_strokes_layer_and_background(example):
    _, _, _frames, outputs = example
    strokes = outputs["long"][0]
    layer = render_frame_strokes(strokes, (SIZE, SIZE), scale=0.5)
    assert layer.shape == (SIZE // 2, SIZE // 2, 4)
    ink = np.concatenate([s.points for s in strokes]) * 0.5
    x, y = np.clip(np.round(ink - 0.5).astype(int), 0, SIZE // 2 - 1).T
    assert np.mean(layer[y, x, 3] > 0) > 0.95  # drawn where the strokes run
    assert np.mean(layer[..., 3] > 0) < 0.05  # and transparent elsewhere
    white = np.full((SIZE // 2, SIZE // 2, 3), 255, np.uint8)
    over = render_frame_strokes(strokes, (SIZE, SIZE), scale=0.5, background=white)
    assert over[..., 3].min() == 255 and over[0, 0, :3].tolist() == [255, 255, 255]
    with pytest.raises(InputError, match="background"):
        render_frame_strokes(strokes, (SIZE, SIZE), background=white)


def test_bad_input(example):
    _, styles, frames, _ = example
    with pytest.raises(InputError, match="FrameGeometry"):
        frame_strokes([np.zeros((5, 2))], styles["short"])  # type: ignore[arg-type]
    with pytest.raises(InputError, match="StrokeStyle"):
        frame_strokes(frames[0], "short")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="positive length"):
        frame_strokes(frames[0], styles["short"], max_part_px=0.0)
    with pytest.raises(InputError, match="finite"):
        joined_curves([(np.array([[0.0, 0.0], [np.nan, 1.0]]), False)])
    with pytest.raises(InputError, match="worker"):
        frame_strokes(frames[0], styles["short"], workers=0)
