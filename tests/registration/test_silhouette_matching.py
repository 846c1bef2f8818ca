"""Silhouette vertices of a rendered mesh and the dynamic-programming contour match."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.registration._silhouette_matching import (
    MeshEdges,
    SilhouetteVertices,
    hidden_partner_targets,
    mask_edge_outline,
    match_contour,
    outer_outline,
    resample_closed,
    signed_area,
    silhouette_vertices,
)


def test_mesh_edges_of_a_closed_mesh():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    edges = MeshEdges(sphere.faces)
    assert len(edges.edges) == 3 * len(sphere.faces) // 2
    # Each edge's two faces really hold both its vertices.
    for (a, b), (f, g) in zip(edges.edges[:50], edges.edge_faces[:50], strict=True):
        assert {a, b} <= set(sphere.faces[f]) and {a, b} <= set(sphere.faces[g])


def test_sphere_silhouette_lies_on_the_rim(renderer):
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.5)
    v = np.asarray(sphere.vertices) + [0.3, 0.0, 0.0]
    v[:, 2] += 0.2  # a second, hidden sphere behind must not contribute
    hidden = np.asarray(sphere.vertices) * 0.6 + [0.3, 0.0, -0.8]
    both = np.vstack([v, hidden])
    faces = np.vstack([sphere.faces, sphere.faces + len(v)])
    cam = Camera.orthographic_view(np.zeros(3), 1.0, 0.0, width=300, height=300)
    buffers = renderer.render(both, faces, np.zeros(len(faces), int), cam)
    sil = silhouette_vertices(both, MeshEdges(faces), cam, buffers)
    assert len(sil.indices) > 40
    assert np.all(sil.indices < len(v))
    centre = cam.project(np.array([[0.3, 0.0, 0.2]]))[0]
    radius_px = 0.5 * 150
    np.testing.assert_allclose(np.linalg.norm(sil.pixels - centre, axis=1), radius_px, atol=1.5)
    assert np.all(np.diff(sil.outline_position) >= 0)


def test_outline_helpers():
    mask = np.zeros((40, 50), bool)
    mask[10:30, 5:25] = True
    out = outer_outline(mask)
    assert signed_area(out) > 0  # counter-clockwise on screen
    edge = mask_edge_outline(mask)
    # On the pixel edges of the square, x in [5, 25], y in [10, 30].
    assert edge[:, 0].min() == pytest.approx(5.0) and edge[:, 0].max() == pytest.approx(25.0)
    assert edge[:, 1].min() == pytest.approx(10.0) and edge[:, 1].max() == pytest.approx(30.0)
    ring = resample_closed(out, 64)
    steps = np.linalg.norm(np.diff(np.vstack([ring, ring[:1]]), axis=0), axis=1)
    assert steps.max() - steps.min() < 1e-6 + 0.5


def _circle(n, radius, phase=0.0, centre=(100.0, 100.0)):
    a = -(np.arange(n) / n) * 2 * np.pi + phase  # counter-clockwise on screen (y down)
    return np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)])


def test_dp_matches_in_order_and_avoids_jumps():
    # Silhouette: 60 vertices on a circle of radius 50; contour: radius 54, 240 samples.
    verts = _circle(60, 50.0)
    pos = np.arange(60) * (2 * np.pi * 50 / 60)
    sil = SilhouetteVertices(np.arange(60), verts, pos, 2 * np.pi * 50)
    mesh3d = np.column_stack([verts, np.zeros(60)])
    samples = _circle(240, 54.0)
    m = match_contour(samples, sil, mesh3d)
    assert len(m.vertices) == 240
    assert np.all(m.distances < 5.0)
    # Matched vertex index runs around in order (mod 60), never backwards.
    step = (np.diff(m.vertices) + 30) % 60 - 30
    assert np.all(step >= 0)
    targets_v, _targets = m.targets()
    assert len(targets_v) == 60


def test_dp_smoothness_prefers_the_connected_part():
    # Two overlapping strands in the image, far apart in depth: proximity alone alternates
    # between them, the smoothness term keeps one strand.
    x = np.linspace(0, 100, 50)
    a = np.column_stack([x, np.full(50, 10.0)])
    b = np.column_stack([x + 1.0, np.full(50, 10.4)])
    pixels = np.vstack([a, b])
    depth = np.concatenate([np.zeros(50), np.full(50, 300.0)])
    sil = SilhouetteVertices(np.arange(100), pixels, np.concatenate([x, x]), 200.0)
    mesh3d = np.column_stack([pixels, depth])
    samples = np.column_stack([np.linspace(0, 100, 200), np.full(200, 10.2)])
    samples = np.vstack([samples, samples[::-1] + [0, 5.0]])  # a closed thin loop
    chain = match_contour(samples[:200], sil, mesh3d, continuity=0.0)
    strands = chain.vertices >= 50
    assert strands.all() or (~strands).all()
    greedy = match_contour(samples[:200], sil, mesh3d, smoothness=0.0, continuity=0.0)
    assert 0 < np.count_nonzero(greedy.vertices >= 50) < 200


def test_bad_samples_raise():
    sil = SilhouetteVertices(np.arange(3), np.zeros((3, 2)), np.zeros(3), 1.0)
    with pytest.raises(InputError, match="samples"):
        match_contour(np.zeros((2, 2)), sil, np.zeros((3, 3)))


def test_far_leg_behind_the_near_one_takes_its_targets(renderer):
    """Side view of the T-posed template: the right (far) leg hides exactly behind the left."""
    from sheetanim.template import load_template

    mesh = load_template()
    sk = mesh.skeleton
    cam = Camera.framing(mesh.vertices, 90.0, 0.0, 300, 400, 0.05)
    buffers = renderer.render(mesh.vertices, mesh.faces, mesh.face_bones, cam)
    sil = silhouette_vertices(mesh.vertices, MeshEdges(mesh.faces), cam, buffers, mesh.weights)
    px = cam.project(mesh.vertices)
    bones = mesh.vertex_bones
    legs = {sk.index(f"{s}_{p}") for s in ("left", "right") for p in ("hip", "knee")}
    hidden_legs = [b for b in bones[sil.hidden] if b in legs]
    assert hidden_legs, "the far leg's rim is hidden on the outline"
    outline = mask_edge_outline(buffers.mask)
    samples = resample_closed(outline, 600)
    scaled = np.column_stack([px, cam.view_depth(mesh.vertices) * 200.0])
    match = match_contour(samples, sil, scaled)
    mirror = np.arange(len(sk))
    for j, name in enumerate(sk.names):
        for a, b in (("left_", "right_"), ("right_", "left_")):
            if name.startswith(a):
                mirror[j] = sk.index(b + name[len(a):])
    vertices, targets = hidden_partner_targets(sil, match, px, bones, mirror, max_distance=2.0)
    assert len(vertices) > 20
    # Each takes a target on the contour beside it, and belongs to the partner of a bone the
    # match used.
    assert np.all(np.linalg.norm(targets - px[vertices], axis=1) <= 4.0)
    matched_bones = set(bones[match.vertices])
    assert all(mirror[b] in matched_bones and mirror[b] != b for b in bones[vertices])
    assert not set(vertices) & set(match.vertices)
    # Without partners nothing is added.
    none, _ = hidden_partner_targets(sil, match, px, bones, np.arange(len(sk)), 2.0)
    assert len(none) == 0
