"""Stroke synthesis (SheetAnim 5.2, equations 3 to 9): each equation's part with known strokes,
fast == plain reference on random and template inputs, whole frames, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.strokes._rigid_fit import fit_rigid, rotation_matrix
from sheetanim.strokes._stroke import Stroke, StrokeStyle
from sheetanim.strokes._synthesis import (
    SynthesisTables,
    frame_boundaries,
    min_part_samples,
    synthesis_tables,
    synthesize_curve,
    synthesize_frame,
)
from sheetanim.strokes._synthesis_reference import synthesize_curve_reference
from tests.handmade_style import contour_style, mask_contour, resample_closed


def blob_contour(spacing: float = 2.0) -> np.ndarray:
    """A closed, asymmetric (no rigid self-copies) curve sampled at ``spacing``."""
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    x = 100 + 60 * np.cos(t) + 10 * np.cos(2 * t + 0.3)
    y = 100 + 40 * np.sin(t) + 8 * np.sin(3 * t + 1) + 5 * np.cos(2 * t)
    return resample_closed(np.stack([x, y], 1), spacing)


@pytest.fixture(scope="module")
def blob_style() -> StrokeStyle:
    return contour_style(blob_contour(), lengths=(10, 25), overlap=2, stroke_spacing=1.7)


def moved(points: np.ndarray, angle: float, shift) -> np.ndarray:
    return points @ rotation_matrix(angle).T + np.asarray(shift, dtype=np.float64)


def check_chain(result, n: int, overlap: int) -> None:
    """Pieces cover 0..n in order, consecutive ones sharing exactly ``overlap`` samples."""
    assert result.pieces[0][0] == 0 and result.pieces[-1][1] == n
    for (_, b0, _, _), (a1, _, _, _) in zip(result.pieces, result.pieces[1:], strict=False):
        assert a1 == b0 - overlap
    assert len(result.strokes) == len(result.pieces)


def test_exact_copy_of_one_window_is_that_stroke_moved(blob_style):
    i = int(np.argmax([s.segment_length for s in blob_style.strokes]))
    captured = blob_style.strokes[i]
    j, length = 3, captured.segment_length - 5
    window = blob_style.segment(captured)[j:j + length]
    boundary = moved(window, 0.9, [40.0, -25.0])
    for w_b in (0.0, 0.5, 1.0):
        result = synthesize_curve(boundary, blob_style, break_penalty=5.0,
                                  push_weight_boundary=w_b)
        assert result.pieces == [(0, length, i, j)]
        assert result.cost == pytest.approx(0.0, abs=1e-8)
        keep = (captured.sample_indices >= j) & (captured.sample_indices < j + length)
        expected = moved(captured.stroke.points[keep], 0.9, [40.0, -25.0])
        np.testing.assert_allclose(result.strokes[0].points, expected, atol=1e-6)
        np.testing.assert_array_equal(result.strokes[0].pressure,
                                      captured.stroke.pressure[keep])


def test_split_at_a_seam_depends_on_the_break_penalty():
    style = contour_style(blob_contour(), lengths=(45, 60), overlap=3, wobble=0.0)
    overlap = 3
    first = style.segment(style.strokes[0])[5:25]
    second = style.segment(style.strokes[2])[10:30]
    # The second part turns 70 degrees at the seam: no contour window has such a kink.
    a = moved(first, 0.2, [0.0, 0.0])
    step = a[-1] - a[-2]
    b_rel = (second - second[0]) @ rotation_matrix(0.2 + 1.2).T
    b = a[-1] + step @ rotation_matrix(1.2).T + b_rel
    boundary = np.vstack([a, b])
    n = len(boundary)
    # Parts must overlap by 3 samples, so one of them straddles the kink and pays for it;
    # a penalty well above that, and far below the kink's cost, buys exactly one split.
    cheap = synthesize_curve(boundary, style, break_penalty=40.0)
    check_chain(cheap, n, overlap)
    assert len(cheap.pieces) == 2  # (which windows: any part of the blob bending alike)
    seam_end = cheap.pieces[0][1]
    assert 20 <= seam_end <= 20 + overlap  # the first part ends at the seam
    assert cheap.pieces[1][0] == seam_end - overlap
    costly = synthesize_curve(boundary, style, break_penalty=1e9)
    assert len(costly.pieces) == 1 and costly.cost > cheap.cost
    reference = synthesize_curve_reference(boundary, style, break_penalty=40.0)
    assert reference.pieces == cheap.pieces


def test_push_weights_move_contour_samples_onto_the_boundary():
    # Strokes drawn exactly on the contour: stroke sample k is contour sample n_k.
    style = contour_style(blob_contour(), lengths=(40, 60), overlap=2, wobble=0.0)
    rng = np.random.default_rng(5)
    window = style.segment(style.strokes[1])[4:34]
    boundary = moved(window, -0.4, [10.0, 5.0]) + rng.normal(0, 0.3, window.shape)
    onto = synthesize_curve(boundary, style, break_penalty=1e9, push_weight_boundary=1.0)
    (a, b, i, j), = onto.pieces
    captured = style.strokes[i]
    keep = (captured.sample_indices >= j) & (captured.sample_indices < j + b - a)
    m = captured.sample_indices[keep] - j
    np.testing.assert_allclose(onto.strokes[0].points, boundary[a + m], atol=1e-9)
    rigid = synthesize_curve(boundary, style, break_penalty=1e9, push_weight_boundary=0.0)
    fit = fit_rigid(style.segment(captured)[j:j + b - a], boundary[a:b])
    np.testing.assert_allclose(rigid.strokes[0].points,
                               fit.apply(captured.stroke.points[keep]), atol=1e-9)
    off = synthesize_curve(boundary, style, break_penalty=1e9, smoothing=False)
    np.testing.assert_allclose(off.strokes[0].points, rigid.strokes[0].points)
    half = synthesize_curve(boundary, style, break_penalty=1e9, push_weight_boundary=0.5)
    np.testing.assert_allclose(half.strokes[0].points,
                               0.5 * (onto.strokes[0].points + rigid.strokes[0].points))


def random_curve(rng, n: int) -> np.ndarray:
    heading = np.cumsum(rng.normal(0, 0.15, n))
    return np.cumsum(2.0 * np.stack([np.cos(heading), np.sin(heading)], 1), axis=0)


@pytest.mark.parametrize("overlap", [0, 2, 5])
def test_fast_equals_reference_on_random_curves(overlap):
    rng = np.random.default_rng(overlap)
    style = contour_style(blob_contour(), lengths=(10, 25), overlap=overlap,
                          stroke_spacing=1.7, seed=overlap)
    for trial in range(4):
        boundary = random_curve(rng, int(rng.integers(12, 45)))
        for penalty in (0.5, 20.0):
            fast = synthesize_curve(boundary, style, break_penalty=penalty)
            reference = synthesize_curve_reference(boundary, style, break_penalty=penalty)
            assert fast.pieces == reference.pieces, (trial, penalty)
            assert fast.cost == pytest.approx(reference.cost, rel=1e-9, abs=1e-9)
            check_chain(fast, len(boundary), overlap)
            for stroke, ref in zip(fast.strokes, reference.strokes, strict=True):
                np.testing.assert_allclose(stroke.points, ref.points)


def test_closed_curve_wraps_with_the_overlap(blob_style):
    rng = np.random.default_rng(11)
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    boundary = np.stack([30 * np.cos(t), 22 * np.sin(t)], 1) + rng.normal(0, 0.2, (40, 2))
    boundary[7] += [3.0, 0.0]  # the sharpest turn: the cut
    fast = synthesize_curve(boundary, blob_style, break_penalty=10.0, closed=True)
    reference = synthesize_curve_reference(boundary, blob_style, break_penalty=10.0,
                                           closed=True)
    assert fast.pieces == reference.pieces
    assert fast.cost == pytest.approx(reference.cost, rel=1e-9)
    overlap = 2
    assert fast.pieces[0][0] == 7 and fast.pieces[-1][1] == 7 + 40 + overlap


def test_max_window_bounds_parts(blob_style):
    boundary = random_curve(np.random.default_rng(2), 40)
    result = synthesize_curve(boundary, blob_style, break_penalty=1e6, max_window=8)
    assert all(b - a <= 8 for a, b, _, _ in result.pieces)
    assert result.pieces == synthesize_curve_reference(boundary, blob_style, break_penalty=1e6,
                                                       max_window=8).pieces


@pytest.fixture(scope="module")
def template_scene():
    """A 256 px template frame's curves and a style cut from the front view's contour."""
    from sheetanim.camera import Camera
    from sheetanim.motion._default_motions import default_motion
    from sheetanim.render._bone_curves import extract_bone_curves
    from sheetanim.render._renderer import FrameRenderer, RenderUnavailableError
    from sheetanim.render._skinning import skin
    from sheetanim.template import load_template

    mesh = load_template()
    motion = default_motion("walk")
    posed = skin(mesh, motion.rotations[7], motion.root_positions[7])
    camera = Camera.framing(posed, 30.0, 10.0, 256, 256, 0.05)
    centre = 0.5 * (mesh.vertices.min(0) + mesh.vertices.max(0))
    front = Camera.orthographic_view(centre, camera.ymag, 0.0, 0.0, 256, 256)
    try:
        with FrameRenderer() as renderer:
            sheet = renderer.render(mesh.vertices, mesh.faces, mesh.face_bones, front)
            curves = extract_bone_curves(renderer.render(posed, mesh.faces, mesh.face_bones,
                                                         camera))
    except RenderUnavailableError as error:
        pytest.skip(f"no offscreen GL: {error}")
    style = contour_style(mask_contour(sheet.mask, 2.0), 2.0, lengths=(10, 30), overlap=2,
                          wobble=0.4, stroke_spacing=1.5, seed=1)
    return style, curves


def test_fast_equals_reference_on_template_curves(template_scene):
    style, curves = template_scene
    boundaries = sorted(frame_boundaries(curves, style), key=lambda bc: -len(bc[0]))[:3]
    assert boundaries and len(boundaries[0][0]) >= 15
    for boundary, closed in boundaries:
        fast = synthesize_curve(boundary, style, closed=closed)
        reference = synthesize_curve_reference(boundary, style, closed=closed)
        assert fast.pieces == reference.pieces
        assert fast.cost == pytest.approx(reference.cost, rel=1e-9, abs=1e-9)


def test_frame_strokes_follow_and_cover_the_boundary(template_scene):
    style, curves = template_scene
    strokes = synthesize_frame(curves, style)
    boundary = np.concatenate([b for b, _ in frame_boundaries(curves, style)])
    ink = np.concatenate([s.points for s in strokes])
    near_boundary = np.min(np.linalg.norm(ink[:, None] - boundary[None], axis=2), axis=1)
    near_ink = np.min(np.linalg.norm(boundary[:, None] - ink[None], axis=2), axis=1)
    assert np.mean(near_boundary <= 2.0) >= 0.95
    assert np.mean(near_ink <= 2.0) >= 0.95


def test_bad_input(blob_style):
    good = random_curve(np.random.default_rng(0), 20)
    with pytest.raises(InputError, match="finite"):
        synthesize_curve(np.vstack([good, [[np.nan, 1.0]]]), blob_style)
    with pytest.raises(InputError, match="at least"):
        synthesize_curve(good[:min_part_samples(2) - 1], blob_style)
    with pytest.raises(InputError, match="no captured strokes"):
        synthesize_curve(good, StrokeStyle(blob_style.contour, 2.0, ()))
    with pytest.raises(InputError, match="StrokeStyle"):
        synthesize_curve(good, "style")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="w_b"):
        synthesize_curve(good, blob_style, push_weight_boundary=1.5)
    with pytest.raises(InputError, match="break penalty"):
        synthesize_curve(good, blob_style, break_penalty=-1.0)
    with pytest.raises(InputError, match="windows"):
        synthesize_curve(good, blob_style, max_window=2)
    with pytest.raises(InputError, match="FrameCurves"):
        synthesize_frame([good], blob_style)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="boundary"):
        synthesize_curve(good[:, :1], blob_style)


def test_tables_describe_the_style(blob_style):
    tables = SynthesisTables.from_style(blob_style)
    assert tables.segment_offsets[-1] == sum(s.segment_length for s in blob_style.strokes)
    assert tables.longest == max(s.segment_length for s in blob_style.strokes)
    assert tables.overlap == 2
    assert isinstance(synthesize_curve(random_curve(np.random.default_rng(1), 30),
                                       blob_style).strokes[0], Stroke)


@pytest.mark.parametrize("share, every", [(1.0, 1), (0.0, 1000), (0.3, 2)])
def test_kernel_phases_choose_the_same_chain(blob_style, share, every):
    """Where the dense pass hands over to the survivor list, and how often it counts
    survivors, changes only which dominated parts are pruned: same chain, same cost."""
    from sheetanim.strokes._synthesis_kernels import chain_costs, window_costs

    tables = synthesis_tables(blob_style)
    w = tables.contour_windows
    lmin = min_part_samples(tables.overlap)
    boundary = random_curve(np.random.default_rng(5), 60)
    chains = []
    for options in ((), (share, every)):
        best = np.full((len(boundary), tables.longest + 1), np.inf)
        arg = np.full(best.shape, -1, np.int64)
        window_costs(boundary, w.steps_x, w.steps_y, w.sum_x, w.sum_y, w.moment, w.fit_moment,
                     w.placement, w.reach, w.alive, w.column, w.order, tables.longest, lmin,
                     tables.overlap, 2.0, best, arg, *options)
        cost, start = chain_costs(best, tables.longest, lmin, tables.overlap, 2.0)
        e, pieces = len(boundary), []
        while e > 0 and start[e] >= 0:
            pieces.append((int(start[e]), e, int(arg[start[e], e - start[e]])))
            e = 0 if start[e] == 0 else int(start[e]) + tables.overlap
        chains.append((pieces, cost[-1]))
    assert np.isfinite(chains[0][1]) and chains[0] == chains[1]
