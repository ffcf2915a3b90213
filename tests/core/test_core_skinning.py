"""Linear-blend skinning as Blender's Armature modifier does it, and its per-vertex inverse."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import quaternion as qn
from kimono_addon.core import skinning


def translation(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def rotation(axis, radians):
    return skinning.rotation_matrix4(qn.from_axis_angle(axis, radians))


def apply(m, p):
    return (m @ np.r_[p, 1.0])[:3]


# A chain along +Y: upper arm at the origin, forearm 2 up, hand 1.5 further, as bone.matrix_local.
REST = np.stack([translation(0, 0, 0), translation(0, 2, 0), translation(0, 3.5, 0)])
PARENTS = [-1, 0, 1]


def test_rotation_matrix4():
    m = skinning.rotation_matrix4([0.0, 0.0, 0.0, 2.0])  # 180 deg about Z, not unit
    np.testing.assert_allclose(m, np.diag([-1.0, -1.0, 1.0, 1.0]), atol=1e-15)


def test_forward_kinematics_rest_pose_is_rest():
    pose = skinning.forward_kinematics(REST, PARENTS, np.stack([np.eye(4)] * 3))
    np.testing.assert_allclose(pose, REST)


def test_forward_kinematics_three_bone_chain_by_hand():
    local = np.stack([rotation([0, 0, 1], np.pi / 2), rotation([0, 0, 1], np.pi / 2), translation(0.1, 0, 0)])
    pose = skinning.forward_kinematics(REST, PARENTS, local)
    # Upper arm turns +Y to -X: the forearm's head (0, 2, 0) goes to (-2, 0, 0) ...
    np.testing.assert_allclose(pose[0], rotation([0, 0, 1], np.pi / 2), atol=1e-15)
    np.testing.assert_allclose(apply(pose[1], [0, 0, 0]), [-2, 0, 0], atol=1e-12)
    # ... and the forearm turns a further 90 deg, so it points along -Y: the hand at (-2, -1.5, 0)
    np.testing.assert_allclose(pose[1][:3, :3], rotation([0, 0, 1], np.pi)[:3, :3], atol=1e-12)
    # the hand's local +X offset of 0.1 is, after a half turn, -X in armature space
    np.testing.assert_allclose(apply(pose[2], [0, 0, 0]), [-2 - 0.1, -1.5, 0], atol=1e-12)
    np.testing.assert_allclose(pose[2][:3, :3], -np.diag([1.0, 1.0, -1.0]), atol=1e-12)


def test_forward_kinematics_with_rolled_rest_frames():
    # Bone rest frames with rotation (roll): the pose is parent_pose @ parent_rest^-1 @ rest @ local.
    rng = np.random.default_rng(3)
    rest = np.stack([translation(*rng.normal(size=3)) @ skinning.rotation_matrix4(rng.normal(size=4)) for _ in range(3)])
    local = np.stack([skinning.rotation_matrix4(rng.normal(size=4)) for _ in range(3)])
    pose = skinning.forward_kinematics(rest, PARENTS, local)
    np.testing.assert_allclose(pose[0], rest[0] @ local[0])
    np.testing.assert_allclose(pose[1], pose[0] @ np.linalg.inv(rest[0]) @ rest[1] @ local[1])
    np.testing.assert_allclose(pose[2], pose[1] @ np.linalg.inv(rest[1]) @ rest[2] @ local[2])


def test_forward_kinematics_rejects_children_before_parents():
    with pytest.raises(ValueError, match="parent"):
        skinning.forward_kinematics(REST, [-1, 2, 0], np.stack([np.eye(4)] * 3))


def test_deform_matrices_take_rest_to_pose():
    local = np.stack([rotation([1, 0, 0], 0.3), rotation([0, 0, 1], 0.7), np.eye(4)])
    pose = skinning.forward_kinematics(REST, PARENTS, local)
    deform = skinning.deform_matrices(REST, pose)
    for b in range(3):
        np.testing.assert_allclose(deform[b] @ REST[b], pose[b], atol=1e-12)


def test_object_to_armature_consistency():
    # Deforming the garment's own coordinates must agree with deforming in armature space.
    rng = np.random.default_rng(7)
    local = np.stack([skinning.rotation_matrix4(rng.normal(size=4)) for _ in range(3)])
    pose = skinning.forward_kinematics(REST, PARENTS, local)
    to_arm = translation(0.5, -1, 2) @ rotation([0, 1, 1], 0.8) @ np.diag([2.0, 2.0, 2.0, 1.0])
    in_object = skinning.deform_matrices(REST, pose, to_arm)
    in_armature = skinning.deform_matrices(REST, pose)
    points = rng.normal(size=(10, 3))
    for b in range(3):
        for p in points:
            np.testing.assert_allclose(
                apply(to_arm, apply(in_object[b], p)), apply(in_armature[b], apply(to_arm, p)), atol=1e-12
            )
    np.testing.assert_allclose(skinning.deform_matrices(REST, pose, np.eye(4)), in_armature, atol=1e-12)


def test_blend_matrices_normalises_weights():
    deform = np.stack([translation(1, 0, 0), translation(0, 1, 0)])
    weights = np.array([[2.0, 2.0], [0.3, 0.0], [0.25, 0.75], [0.5, 1.5]])
    blended = skinning.blend_matrices(weights, deform)
    np.testing.assert_allclose(blended[0], translation(0.5, 0.5, 0))
    np.testing.assert_allclose(blended[1], translation(1, 0, 0))
    np.testing.assert_allclose(blended[2], translation(0.25, 0.75, 0))
    np.testing.assert_allclose(blended[3], translation(0.25, 0.75, 0))


def test_blend_matrices_leaves_unweighted_vertices_alone():
    deform = np.stack([translation(1, 0, 0), rotation([0, 0, 1], 1.0)])
    weights = np.array([[0.0, 0.0], [5e-5, 5e-5], [1e-4, 0.0], [1e-4, 1e-5]])
    blended = skinning.blend_matrices(weights, deform)
    for v in range(3):  # total weight <= 1e-4: Blender's modifier does not move the vertex
        np.testing.assert_array_equal(blended[v], np.eye(4))
    # just above the limit the weights are normalised like any other
    np.testing.assert_allclose(blended[3], (1e-4 * deform[0] + 1e-5 * deform[1]) / 1.1e-4)
    rest = np.array([[1.0, 2.0, 3.0]] * 4)
    np.testing.assert_array_equal(skinning.skin(rest, blended)[:3], rest[:3])
    np.testing.assert_array_equal(skinning.unskin(rest, blended)[:3], rest[:3])


component = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
quaternions = st.lists(component, min_size=4, max_size=4).map(np.array).filter(lambda q: np.linalg.norm(q) > 0.1)


@st.composite
def rigs(draw):
    """A random chain of 3 bones, each posed within 45 deg of its parent (so no two bones are more
    than 90 deg apart and every blend of them stays well-conditioned), and weighted vertices."""
    count = draw(st.integers(min_value=1, max_value=12))
    rng = np.random.default_rng(draw(st.integers(min_value=0, max_value=2**32 - 1)))
    local = np.stack([
        translation(*rng.normal(scale=0.1, size=3)) @ rotation(rng.normal(size=3), rng.uniform(-np.pi / 4, np.pi / 4))
        for _ in range(3)
    ])
    pose = skinning.forward_kinematics(REST, PARENTS, local)
    weights = rng.uniform(0.0, 1.0, size=(count, 3)) ** 3
    weights[rng.random(size=(count, 3)) < 0.3] = 0.0
    weights[0] = 0.0  # one vertex is not skinned at all
    positions = rng.normal(scale=2.0, size=(count, 3))
    return skinning.deform_matrices(REST, pose), weights, positions


@settings(max_examples=80)
@given(rigs())
def test_unskin_inverts_skin(rig):
    deform, weights, positions = rig
    blended = skinning.blend_matrices(weights, deform)
    assert np.all(np.abs(np.linalg.det(blended[:, :3, :3])) > 1e-3)
    posed = skinning.skin(positions, blended)
    np.testing.assert_allclose(skinning.unskin(posed, blended), positions, atol=1e-8)
    np.testing.assert_allclose(skinning.skin(skinning.unskin(positions, blended), blended), positions, atol=1e-8)
    np.testing.assert_array_equal(posed[0], positions[0])


@settings(max_examples=40)
@given(q=quaternions, weight=st.floats(min_value=0.01, max_value=10.0))
def test_single_bone_skin_is_the_bone_transform(q, weight):
    deform = np.stack([translation(1, 2, 3) @ skinning.rotation_matrix4(q)])
    blended = skinning.blend_matrices(np.array([[weight]]), deform)
    p = np.array([[0.3, -0.2, 0.9]])
    np.testing.assert_allclose(skinning.skin(p, blended)[0], apply(deform[0], p[0]), atol=1e-12)


def test_skin_matches_blender_modifier_formula():
    # Blender: co + sum_b w_b (M_b co - co) / sum_b w_b, for total weight above 1e-4.
    rng = np.random.default_rng(11)
    deform = np.stack([translation(*rng.normal(size=3)) @ skinning.rotation_matrix4(rng.normal(size=4)) for _ in range(4)])
    weights = rng.uniform(0, 1, size=(20, 4))
    positions = rng.normal(size=(20, 3))
    expected = np.array([
        p + sum(w[b] * (apply(deform[b], p) - p) for b in range(4)) / w.sum() for w, p in zip(weights, positions)
    ])
    np.testing.assert_allclose(skinning.skin(positions, skinning.blend_matrices(weights, deform)), expected, atol=1e-12)
