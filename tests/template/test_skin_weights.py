"""Skin weights of the template: partition of unity, smooth falloff, sensible bone regions."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.csgraph
import trimesh
from scipy.spatial.transform import Rotation

from sheetanim.render._skinning import skin
from sheetanim.skeleton import END_JOINTS
from sheetanim.template import load_template


@pytest.fixture(scope="module")
def template():
    return load_template()


def _edges(mesh):
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).edges_unique


def test_partition_of_unity_and_no_end_joint_weights(template):
    w = template.weights
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-6)
    assert np.all(w >= 0)
    ends = [template.skeleton.index(n) for n in END_JOINTS]
    assert np.all(w[:, ends] == 0)


def test_no_jumps_across_edges(template):
    e = _edges(template)
    jump = np.abs(template.weights[e[:, 0]] - template.weights[e[:, 1]]).max(axis=1)
    assert jump.max() < 0.35
    assert np.percentile(jump, 99) < 0.25


def test_elbow_falloff_is_monotone_band(template):
    sk = template.skeleton
    v, w = template.vertices, template.weights
    upper = w[:, sk.index("left_shoulder")]
    arm = (v[:, 0] > 0.3) & (v[:, 0] < 0.6)
    bins = np.linspace(0.3, 0.6, 16)
    which = np.digitize(v[arm, 0], bins)
    profile = np.array([upper[arm][which == b].mean() for b in range(1, len(bins))])
    assert profile[0] > 0.95 and profile[-1] < 0.05
    assert np.all(np.diff(profile) < 0.02)  # falls, never rises
    elbow_x = sk.rest_positions[sk.index("left_elbow"), 0]
    centres = (bins[1:] + bins[:-1]) / 2
    band = centres[(profile < 0.9) & (profile > 0.1)]
    # A blend band several edges wide, centred on the elbow.
    assert 0.04 < np.ptp(band) + (bins[1] - bins[0]) < 0.2
    assert abs(band.mean() - elbow_x) < 0.03


def test_every_bone_owns_one_connected_patch_near_it(template):
    sk = template.skeleton
    v, bones = template.vertices, template.vertex_bones
    e = _edges(template)
    axes_end = sk.rest_positions[np.maximum(sk.primary_child, 0)]
    for j, name in enumerate(sk.names):
        if name in END_JOINTS:
            continue
        mine = np.flatnonzero(bones == j)
        assert mine.size > 20, name
        keep = (bones[e[:, 0]] == j) & (bones[e[:, 1]] == j)
        graph = scipy.sparse.coo_matrix((np.ones(keep.sum()), (e[keep, 0], e[keep, 1])),
                                        shape=(len(v), len(v)))
        _, labels = scipy.sparse.csgraph.connected_components(graph, directed=False)
        assert len(np.unique(labels[mine])) == 1, name
        # Every vertex of the patch lies within 0.2 m of the bone segment.
        a, b = sk.rest_positions[j], axes_end[j]
        t = np.clip((v[mine] - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        dist = np.linalg.norm(v[mine] - (a + t[:, None] * (b - a)), axis=1)
        assert dist.max() < 0.2, name


def test_extremities_belong_to_their_bones(template):
    sk = template.skeleton
    v, bones = template.vertices, template.vertex_bones
    assert np.all(bones[v[:, 1] > 1.65] == sk.index("head"))
    assert np.all(bones[v[:, 0] > 0.80] == sk.index("left_wrist"))
    assert np.all(bones[v[:, 0] < -0.80] == sk.index("right_wrist"))
    toes = (v[:, 2] > 0.1) & (v[:, 1] < 0.06)
    assert np.all(bones[toes & (v[:, 0] > 0)] == sk.index("left_ankle"))
    assert np.all(bones[toes & (v[:, 0] < 0)] == sk.index("right_ankle"))


def test_bent_elbow_keeps_forearm_rigid_and_mesh_clean(template):
    sk = template.skeleton
    rotations = sk.identity_rotations()
    rotations[sk.index("left_elbow")] = Rotation.from_euler("y", -90, degrees=True).as_quat()
    posed = skin(template, rotations, sk.rest_positions[0])
    forearm = np.flatnonzero(template.weights[:, sk.index("left_elbow")] > 0.95)
    assert forearm.size > 50
    rest_d = np.linalg.norm(template.vertices[forearm, None] - template.vertices[None, forearm],
                            axis=-1)
    posed_d = np.linalg.norm(posed[forearm, None] - posed[None, forearm], axis=-1)
    assert np.abs(posed_d - rest_d).max() < 0.006
    # The hand has swung forward (+z) to in front of the elbow.
    tip = np.argmax(template.vertices[:, 0])
    elbow = sk.rest_positions[sk.index("left_elbow")]
    assert posed[tip, 2] - elbow[2] > 0.3 and abs(posed[tip, 0] - elbow[0]) < 0.08
    rest_volume = trimesh.Trimesh(template.vertices, template.faces, process=False).volume
    posed_mesh = trimesh.Trimesh(posed, template.faces, process=False)
    assert abs(posed_mesh.volume / rest_volume - 1) < 0.02
    # Self-intersection: points just outside the posed surface must be outside the mesh.
    outside = posed + 0.002 * posed_mesh.vertex_normals
    winding = igl.winding_number(posed, template.faces, outside)
    assert np.mean(winding > 0.5) < 0.005
