import numpy as np
from scipy.spatial.transform import Rotation

from sheetanim.render._skinning import skin
from sheetanim.rigged_mesh import RiggedMesh
from sheetanim.skeleton import canonical_skeleton


def _arm_points():
    """Points along the left arm, weighted to the upper arm or forearm, blended at the elbow."""
    sk = canonical_skeleton()
    sh, el, wr = (sk.rest_positions[sk.index(n)] for n in ("left_shoulder", "left_elbow",
                                                            "left_wrist"))
    xs = np.linspace(sh[0] + 0.02, wr[0] - 0.02, 21)
    verts = np.stack([xs, np.full_like(xs, sh[1] + 0.04), np.full_like(xs, sh[2])], axis=1)
    w = np.zeros((len(xs), len(sk)))
    t = np.clip((xs - (el[0] - 0.05)) / 0.1, 0, 1)  # linear blend over 10 cm around the elbow
    w[:, sk.index("left_shoulder")] = 1 - t
    w[:, sk.index("left_elbow")] = t
    faces = np.array([[0, 1, 2]])
    return sk, RiggedMesh(verts, faces, w, sk)


def test_identity_pose_gives_rest_vertices():
    sk, mesh = _arm_points()
    out = skin(mesh, sk.identity_rotations(), sk.rest_positions[0])
    np.testing.assert_allclose(out, mesh.vertices, atol=1e-12)


def test_rigid_parts_follow_their_bone_exactly():
    sk, mesh = _arm_points()
    rot = sk.identity_rotations()
    el = sk.index("left_elbow")
    rot[el] = Rotation.from_euler("y", -90, degrees=True).as_quat()  # bend the forearm forward
    out = skin(mesh, rot, sk.rest_positions[0])
    _, pos = sk.forward_kinematics(rot, sk.rest_positions[0])
    fore = mesh.weights[:, el] == 1
    upper = mesh.weights[:, sk.index("left_shoulder")] == 1
    np.testing.assert_allclose(out[upper], mesh.vertices[upper], atol=1e-12)
    # Forearm points keep their distance to the elbow and now lie in front of it (+Z).
    d_rest = np.linalg.norm(mesh.vertices[fore] - sk.rest_positions[el], axis=1)
    d_pose = np.linalg.norm(out[fore] - pos[el], axis=1)
    np.testing.assert_allclose(d_pose, d_rest, atol=1e-12)
    assert np.all(out[fore, 2] > pos[el, 2] + 0.02)


def test_batch_equals_single_poses():
    sk, mesh = _arm_points()
    rot = Rotation.random(4 * len(sk), random_state=3).as_quat().reshape(4, len(sk), 4)
    root = np.random.default_rng(1).normal(size=(4, 3))
    batch = skin(mesh, rot, root)
    for f in range(4):
        np.testing.assert_allclose(batch[f], skin(mesh, rot[f], root[f]), atol=1e-12)
