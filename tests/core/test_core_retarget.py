"""Rest-pose and roll independent retargeting: the same world pose on skeletons with T and A
rests and different bone rolls gives the same target local rotations."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_addon.core import quaternion as qn
from kimono_addon.core import retarget as rt

# A small CMU-named skeleton: bone -> (parent, rest direction in the T pose).
BONES = {
    "Hips": (None, (0.0, 0.0, 1.0)),
    "Spine": ("Hips", (0.0, 0.0, 1.0)),
    "LeftArm": ("Spine", (1.0, 0.0, 0.0)),
    "LeftForeArm": ("LeftArm", (1.0, 0.0, 0.0)),
    "RightArm": ("Spine", (-1.0, 0.0, 0.0)),
    "RightForeArm": ("RightArm", (-1.0, 0.0, 0.0)),
}
PARENTS = {b: p for b, (p, _) in BONES.items()}


def frame_along(direction, roll=0.0):
    """A bone frame whose y axis is ``direction``, turned by ``roll`` about it."""
    y = np.asarray(direction, float) / np.linalg.norm(direction)
    helper = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    base = np.stack([x, y, z], axis=-1)
    return base @ rt.axis_angle_matrix(np.array([0.0, 1.0, 0.0]), roll)


def a_pose_turn(bone, degrees):
    """The arm bones of the A rest: turned down about the forward axis (world Y)."""
    if "Arm" not in bone:
        return np.eye(3)
    sign = 1.0 if bone.startswith("Left") else -1.0
    return rt.axis_angle_matrix(np.array([0.0, 1.0, 0.0]), sign * math.radians(degrees))


def skeleton(rolls, a_degrees=0.0):
    """Rest frames, and the limb frames at rest (without the skeleton's roll)."""
    limb = {b: a_pose_turn(b, a_degrees) @ frame_along(d) for b, (_, d) in BONES.items()}
    roll = {b: rt.axis_angle_matrix(np.array([0.0, 1.0, 0.0]), r) for b, r in zip(BONES, rolls)}
    rest = {b: limb[b] @ roll[b] for b in BONES}
    return rest, roll


def rotation(v):
    v = np.asarray(v, float)
    angle = np.linalg.norm(v)
    return np.eye(3) if angle < 1e-12 else rt.axis_angle_matrix(v / angle, angle)


rolls = st.lists(st.floats(-math.pi, math.pi), min_size=len(BONES), max_size=len(BONES))
rotvec = st.lists(st.floats(-2.5, 2.5), min_size=3, max_size=3)
world_pose = st.lists(rotvec, min_size=len(BONES), max_size=len(BONES))


def posed(world, roll):
    """The skeleton's posed world frames for the limb frames ``world``: F O."""
    return {b: world[b] @ roll[b] for b in BONES}


@given(world_pose, rolls, rolls, rolls, st.floats(20.0, 60.0), st.sampled_from([0.0, 45.0]))
def test_same_world_pose_on_t_and_a_skeletons_with_other_rolls_gives_same_locals(
        pose, rolls_t, rolls_a, rolls_target, a_degrees, target_a_degrees):
    world = {b: rotation(v) for b, v in zip(BONES, pose)}
    rest_t, roll_t = skeleton(rolls_t)
    rest_a, roll_a = skeleton(rolls_a, a_degrees)
    rest_target, _ = skeleton(rolls_target, target_a_degrees)
    names = {b: b for b in BONES}
    from_t = rt.retarget(rest_t, posed(world, roll_t), rest_target, PARENTS, names)
    from_a = rt.retarget(rest_a, posed(world, roll_a), rest_target, PARENTS, names)
    for bone in BONES:
        np.testing.assert_allclose(from_t[bone], from_a[bone], atol=1e-9)
        qa, qb = rt.matrices_to_quaternions(from_t[bone]), rt.matrices_to_quaternions(from_a[bone])
        assert qn.pose_distance(qa, qb) < 1e-12


@given(world_pose, rolls)
def test_onto_the_same_skeleton_gives_the_sources_own_local_rotations(pose, rolls_t):
    world = {b: rotation(v) for b, v in zip(BONES, pose)}
    rest, roll = skeleton(rolls_t)
    source_pose = posed(world, roll)
    local = rt.retarget(rest, source_pose, rest, PARENTS, {b: b for b in BONES})
    for bone, (parent, _) in BONES.items():
        parent_rest = np.eye(3) if parent is None else rest[parent]
        parent_pose = np.eye(3) if parent is None else source_pose[parent]
        expected = rest[bone].T @ parent_rest @ parent_pose.T @ source_pose[bone]
        np.testing.assert_allclose(local[bone], expected, atol=1e-9)


def test_a_t_posed_source_leaves_a_t_rest_target_at_rest_even_from_an_a_rest():
    rest_a, roll_a = skeleton([0.3, -1.0, 2.0, 0.5, -2.5, 1.2], 40.0)
    rest_t, roll_t = skeleton([0.0] * 6)
    t_pose_on_a = posed({b: frame_along(d) for b, (_, d) in BONES.items()}, roll_a)
    local = rt.retarget(rest_a, t_pose_on_a, rest_t, PARENTS, {b: b for b in BONES})
    for bone in BONES:
        np.testing.assert_allclose(local[bone], np.eye(3), atol=1e-9)


def test_bone_map_renames_and_unmapped_bones_stay_at_rest_carrying_children():
    rest, roll = skeleton([0.0] * 6)
    src = {f"src_{b}": m for b, m in rest.items()}
    turn = rotation([0.0, 0.0, 0.7])
    pose = {f"src_{b}": (turn @ m if b != "Hips" else m) for b, m in rest.items()}
    mapping = {f"src_{b}": b for b in BONES if b != "Spine"}
    local = rt.retarget(src, pose, rest, PARENTS, mapping)
    np.testing.assert_allclose(local["Spine"], np.eye(3), atol=1e-12)
    # LeftArm turned in the world by ``turn`` while its parent chain stayed at rest.
    np.testing.assert_allclose(rest["LeftArm"] @ local["LeftArm"], turn @ rest["LeftArm"], atol=1e-9)
    np.testing.assert_allclose(local["LeftForeArm"], np.eye(3), atol=1e-9)


def test_stacks_of_frames_are_handled_at_once():
    rest, roll = skeleton([0.1] * 6)
    rng = np.random.default_rng(3)
    frames = 7
    world = {b: np.stack([rotation(v) for v in rng.normal(size=(frames, 3))]) for b in BONES}
    pose = {b: world[b] @ roll[b] for b in BONES}
    stacked = rt.retarget(rest, pose, rest, PARENTS, {b: b for b in BONES})
    for f in range(frames):
        single = rt.retarget(rest, {b: m[f] for b, m in pose.items()}, rest, PARENTS, {b: b for b in BONES})
        for b in BONES:
            np.testing.assert_allclose(stacked[b][f], single[b], atol=1e-12)


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3), st.lists(st.floats(-1, 1), min_size=3, max_size=3))
def test_shortest_rotation_turns_a_onto_b_about_their_common_normal(a, b):
    a, b = np.array(a), np.array(b)
    if np.linalg.norm(a) < 1e-3 or np.linalg.norm(b) < 1e-3:
        return
    r = rt.shortest_rotation(a, b)
    np.testing.assert_allclose(r @ (a / np.linalg.norm(a)), b / np.linalg.norm(b), atol=1e-9)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-9)
    normal = np.cross(a, b)
    if np.linalg.norm(normal) > 1e-6:
        np.testing.assert_allclose(r @ normal, normal, atol=1e-9)


def test_shortest_rotation_of_opposite_directions_is_a_half_turn():
    r = rt.shortest_rotation(np.array([1.0, 0, 0]), np.array([-1.0, 0, 0]))
    np.testing.assert_allclose(r @ [1.0, 0, 0], [-1.0, 0, 0], atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_matrices_to_quaternions_matches_the_single_conversion():
    rng = np.random.default_rng(5)
    ms = np.stack([rotation(v) for v in rng.normal(size=(50, 3)) * 2])
    ms[0] = rotation([math.pi, 0, 0])  # a half turn: w = 0
    q = rt.matrices_to_quaternions(ms)
    for m, qq in zip(ms, q):
        assert qn.pose_distance(qn.from_matrix(m), qq) < 1e-20 + 1e-14
        np.testing.assert_allclose(qn.to_matrix(qq), m, atol=1e-9)


def test_continuous_quaternions_never_jump_hemisphere():
    q = np.array([[1.0, 0, 0, 0], [-0.99, 0.1, 0, 0], [0.98, -0.2, 0, 0]])
    out = rt.continuous_quaternions(q)
    assert np.all(np.sum(out[1:] * out[:-1], -1) > 0)


def test_swing_onto_points_the_rest_frame_along_the_direction_without_twist():
    rest = frame_along([1.0, 0, 0], 0.4)
    direction = np.array([[0.7, 0.0, -0.7], [0.0, 0.0, -1.0]])
    out = rt.swing_onto(rest, direction)
    np.testing.assert_allclose(out[..., :, 1], direction / np.linalg.norm(direction, axis=-1, keepdims=True), atol=1e-12)
