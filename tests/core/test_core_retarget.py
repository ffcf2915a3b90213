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


# The elbow's hinge: the upper arm and forearm turned about their own directions so that the
# target's forearm bends about its hinge alone, in the plane of the source's two bones.
HINGES = {"LeftForeArm": "LeftArm", "RightForeArm": "RightArm"}
Y = np.array([0.0, 1.0, 0.0])


def world_of(local, rest, parents):
    """World frames from local rotations (parents listed first), as Blender poses them."""
    world = {}
    for bone, matrix in local.items():
        parent = parents[bone]
        base = rest[bone] if parent is None else world[parent] @ rest[parent].T @ rest[bone]
        world[bone] = base @ matrix
    return world


def bent_target(rolls, a_degrees, bent_degrees, bend_axis_angle):
    """The target skeleton, its forearms' rests bent by ``bent_degrees`` about an axis across the
    upper arm (at ``bend_axis_angle`` in its x-z plane); their children carried along."""
    rest, _ = skeleton(rolls, a_degrees)
    for side in ("Left", "Right"):
        upper, fore = rest[f"{side}Arm"], f"{side}ForeArm"
        axis = math.cos(bend_axis_angle) * upper[:, 0] + math.sin(bend_axis_angle) * upper[:, 2]
        rest[fore] = rt.axis_angle_matrix(axis, math.radians(bent_degrees)) @ rest[fore]
    return rest


def source_with_bend(pose, rolls_source, bends, planes, twists):
    """Source world frames for the random world ``pose``, each elbow bent by ``bends[i]``
    radians in a plane at ``planes[i]`` about its upper arm, its forearm twisted by
    ``twists[i]``; ``bends`` etc. may be arrays (a stack of frames)."""
    world = {b: rotation(v) for b, v in zip(BONES, pose)}
    rest, roll = skeleton(rolls_source)
    frames = posed(world, roll)
    frames = {b: np.broadcast_to(m, np.shape(bends[0]) + (3, 3)).copy() for b, m in frames.items()}
    for i, side in enumerate(("Left", "Right")):
        upper = frames[f"{side}Arm"]
        axis = np.cos(planes[i])[..., None] * upper[..., :, 0] + np.sin(planes[i])[..., None] * upper[..., :, 2]
        relative = rest[f"{side}Arm"].T @ rest[f"{side}ForeArm"]
        frames[f"{side}ForeArm"] = (rt.axis_angle_matrix(axis, np.asarray(bends[i])) @ upper @ relative
                                    @ rt.axis_angle_matrix(Y, np.asarray(twists[i])))
    return rest, frames


def angle_between(a, b):
    """Angles (radians) between stacks of directions, from the chord (exact near 0)."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return 2.0 * np.arcsin(np.clip(np.linalg.norm(a - b, axis=-1) / 2.0, 0.0, 1.0))


def rotation_angle(m):
    return 2.0 * np.arcsin(np.clip(np.linalg.norm(rt.matrices_to_quaternions(m)[..., 1:], axis=-1), 0.0, 1.0))


angle = st.floats(-math.pi, math.pi)
target_rests = st.tuples(rolls, st.sampled_from([0.0, 45.0]), st.sampled_from([0.0, 0.0, 8.0, 20.0]), angle)


@given(world_pose, rolls, target_rests, st.lists(st.floats(math.radians(25.0), math.radians(170.0)), min_size=2, max_size=2),
       st.lists(angle, min_size=2, max_size=2), st.lists(angle, min_size=2, max_size=2))
def test_a_bent_elbow_bends_about_the_targets_hinge_and_every_bone_points_where_the_sources_does(
        pose, rolls_source, target, bends, planes, twists):
    rest_target = bent_target(*target)
    source_rest, source = source_with_bend(pose, rolls_source, bends, planes, twists)
    names = {b: b for b in BONES}
    local = rt.retarget(source_rest, source, rest_target, PARENTS, names, hinges=HINGES)
    world = world_of(local, rest_target, PARENTS)
    for bone in BONES:
        assert angle_between(world[bone][:, 1], source[bone][:, 1]) < 1e-6, bone
    rest_bend = math.radians(target[2])
    for i, (fore, upper) in enumerate(HINGES.items()):
        axis, sense = rt.hinge_axis(rest_target[upper], rest_target[fore])
        if target[2]:  # a bent rest: the hinge is across the rest bones' plane, flexing their way
            normal = np.cross(rest_target[upper][:, 1], rest_target[fore][:, 1])
            np.testing.assert_allclose(rest_target[fore] @ axis, normal / np.linalg.norm(normal), atol=1e-9)
            assert sense == 1.0
            # The forearm's local rotation is the flexion beyond the rest's, about the hinge.
            np.testing.assert_allclose(local[fore], rt.axis_angle_matrix(axis, bends[i] - rest_bend), atol=1e-9)
        else:  # a straight rest: the forearm's local X
            np.testing.assert_allclose(axis, [1.0, 0.0, 0.0])
            assert sense is None
            assert rotation_angle(local[fore]) == pytest.approx(bends[i], abs=1e-7)
        np.testing.assert_allclose(local[fore] @ axis, axis, atol=1e-9)  # a turn about the hinge alone
        assert rt.off_hinge_angle(local[fore], axis) < 1e-7


@given(world_pose, rolls, target_rests, st.lists(st.floats(0.0, math.radians(9.99)), min_size=2, max_size=2),
       st.lists(angle, min_size=2, max_size=2), st.lists(angle, min_size=2, max_size=2))
def test_a_nearly_straight_elbow_gives_the_rest_correction_alone(pose, rolls_source, target, bends, planes, twists):
    rest_target = bent_target(*target)
    source_rest, source = source_with_bend(pose, rolls_source, bends, planes, twists)
    names = {b: b for b in BONES}
    kept = rt.retarget(source_rest, source, rest_target, PARENTS, names, hinges=HINGES)
    today = rt.retarget(source_rest, source, rest_target, PARENTS, names)
    for bone in BONES:
        np.testing.assert_allclose(kept[bone], today[bone], atol=1e-12)


@given(world_pose, rolls, target_rests, st.lists(angle, min_size=2, max_size=2), st.lists(angle, min_size=2, max_size=2))
def test_the_result_is_continuous_in_the_bend_through_the_blend(pose, rolls_source, target, planes, twists):
    """The elbow bent from straight to 32 degrees in 0.025 degree steps (one clip): no bone's
    frame jumps. Each step turns a bone by at most the bend's step plus the blend's share of
    its twist (under half a turn each for the upper arm and forearm, weight rising by at most
    1.5 / 15 a degree)."""
    rest_target = bent_target(*target)
    step = math.radians(0.025)
    bends = np.arange(0.0, math.radians(32.0), step)
    source_rest, source = source_with_bend(pose, rolls_source, [bends, bends],
                                           [np.full_like(bends, p) for p in planes], [np.full_like(bends, t) for t in twists])
    local = rt.retarget(source_rest, source, rest_target, PARENTS, {b: b for b in BONES}, hinges=HINGES)
    world = world_of(local, rest_target, PARENTS)
    bound = step * (1.0 + 1.5 / math.radians(15.0) * 2.0 * math.pi) + 1e-9
    for bone in ("LeftArm", "LeftForeArm", "RightArm", "RightForeArm"):
        steps = rotation_angle(np.swapaxes(world[bone][:-1], -1, -2) @ world[bone][1:])
        assert steps.max() < bound, bone
    for fore, upper in HINGES.items():
        axis, _ = rt.hinge_axis(rest_target[upper], rest_target[fore])
        off = rt.off_hinge_angle(local[fore], axis)
        assert np.all(off[bends >= math.radians(25.0)] < 1e-7)


@given(world_pose, rolls, rolls, rolls, st.floats(20.0, 60.0), st.sampled_from([0.0, 45.0]),
       st.lists(st.floats(0.0, math.radians(150.0)), min_size=2, max_size=2), st.lists(angle, min_size=2, max_size=2))
def test_the_hinge_does_not_depend_on_the_sources_rest_or_rolls(pose, rolls_t, rolls_a, rolls_target, a_degrees,
                                                                target_a_degrees, bends, planes):
    world = {b: rotation(v) for b, v in zip(BONES, pose)}
    for i, side in enumerate(("Left", "Right")):
        upper = world[f"{side}Arm"] @ frame_along(BONES[f"{side}Arm"][1])
        axis = math.cos(planes[i]) * upper[:, 0] + math.sin(planes[i]) * upper[:, 2]
        world[f"{side}ForeArm"] = rt.axis_angle_matrix(axis, bends[i]) @ world[f"{side}Arm"]
    rest_t, roll_t = skeleton(rolls_t)
    rest_a, roll_a = skeleton(rolls_a, a_degrees)
    rest_target, _ = skeleton(rolls_target, target_a_degrees)
    names = {b: b for b in BONES}
    from_t = rt.retarget(rest_t, posed(world, roll_t), rest_target, PARENTS, names, hinges=HINGES)
    from_a = rt.retarget(rest_a, posed(world, roll_a), rest_target, PARENTS, names, hinges=HINGES)
    for bone in BONES:
        np.testing.assert_allclose(from_t[bone], from_a[bone], atol=1e-8)


@given(world_pose, rolls, rolls, st.lists(st.floats(math.radians(25.0), math.radians(170.0)), min_size=2, max_size=2),
       st.lists(angle, min_size=2, max_size=2), st.lists(angle, min_size=2, max_size=2))
def test_on_a_straight_rest_one_pose_takes_the_sense_nearer_the_rest_corrections_twist(pose, rolls_source, rolls_target,
                                                                                        bends, planes, twists):
    rest_target, _ = skeleton(rolls_target)
    source_rest, source = source_with_bend(pose, rolls_source, bends, planes, twists)
    names = {b: b for b in BONES}
    kept = world_of(rt.retarget(source_rest, source, rest_target, PARENTS, names, hinges=HINGES), rest_target, PARENTS)
    today = world_of(rt.retarget(source_rest, source, rest_target, PARENTS, names), rest_target, PARENTS)
    for upper in HINGES.values():
        assert rotation_angle(today[upper].T @ kept[upper]) <= math.pi / 2 + 1e-9


def test_keep_hinge_on_a_clip_takes_one_sense_for_all_its_frames():
    """Two bent frames whose nearer senses differ: the clip's sense is the one most of its
    (bend-weighted) frames prefer, so neither frame's upper arm swings half a turn."""
    rest, _ = skeleton([0.0] * 6)
    upper_rest, fore_rest = rest["LeftArm"], rest["LeftForeArm"]
    axis, sense = rt.hinge_axis(upper_rest, fore_rest)
    assert sense is None
    hinge_world = upper_rest @ axis  # the hinge at rest, across the arm
    bends = np.radians([90.0, 30.0])
    # Frame 0 bends about the hinge turned 80 degrees, frame 1 about it turned 100 degrees.
    turns = np.radians([80.0, 100.0])
    along = upper_rest[:, 1]
    upper = np.stack([upper_rest, upper_rest])
    fore = np.stack([rt.axis_angle_matrix(rt.axis_angle_matrix(along, t) @ hinge_world, b) @ fore_rest
                     for t, b in zip(turns, bends)])
    kept_upper, kept_fore = rt.keep_hinge(upper, fore, upper_rest, fore_rest, axis)
    turned = np.degrees(rt.twist_angle(upper_rest.T @ kept_upper))
    np.testing.assert_allclose(turned, [80.0, 100.0], atol=1e-9)  # frame 1 turns past the quarter
    alone = [np.degrees(rt.twist_angle(upper_rest.T @ rt.keep_hinge(upper[i], fore[i], upper_rest, fore_rest, axis)[0]))
             for i in range(2)]
    np.testing.assert_allclose(alone, [80.0, -80.0], atol=1e-9)  # alone, the nearer sense
    for sense, expected in ((1.0, [80.0, 100.0]), (-1.0, [-100.0, -80.0])):
        forced = rt.keep_hinge(upper, fore, upper_rest, fore_rest, axis, sense)[0]
        np.testing.assert_allclose(np.degrees(rt.twist_angle(upper_rest.T @ forced)), expected, atol=1e-9)


def test_keep_hinges_looks_through_a_bone_at_rest_between_but_not_a_posed_one():
    """A twist bone between upper arm and forearm (Daz's ShldrTwist): at rest relative to its
    parent, the forearm still bends about its hinge alone; posed, the pair is left as it was."""
    bones = dict(BONES)
    bones["LeftTwist"] = ("LeftArm", (1.0, 0.0, 0.0))
    parents = {b: p for b, (p, _) in bones.items()}
    parents["LeftForeArm"] = "LeftTwist"
    order = ["Hips", "Spine", "LeftArm", "LeftTwist", "LeftForeArm", "RightArm", "RightForeArm"]
    rest = {b: frame_along(bones[b][1], 0.3 * i) for i, b in enumerate(order)}
    rest = {b: rest[b] for b in order}
    parents = {b: parents[b] for b in order}
    upper = rt.axis_angle_matrix(np.array([0.0, 1.0, 0.0]), 0.4) @ rest["LeftArm"]
    fore = rt.axis_angle_matrix(np.array([0.3, 0.2, 0.9]), 1.1) @ rest["LeftForeArm"]
    posed_world = {"LeftArm": upper, "LeftForeArm": fore}
    kept = rt.keep_hinges(posed_world, rest, parents, {"LeftForeArm": "LeftArm"})
    local = rt.local_rotations(rest, parents, kept)
    axis, _ = rt.hinge_axis(rest["LeftArm"], rest["LeftForeArm"])
    assert rt.off_hinge_angle(local["LeftForeArm"], axis) < 1e-9
    assert rt.off_hinge_angle(rt.local_rotations(rest, parents, posed_world)["LeftForeArm"], axis) > 0.1
    posed_world["LeftTwist"] = rest["LeftTwist"]
    left = rt.keep_hinges(posed_world, rest, parents, {"LeftForeArm": "LeftArm"})
    for bone in posed_world:
        np.testing.assert_array_equal(left[bone], posed_world[bone])


def test_off_hinge_and_twist_angles_of_known_rotations():
    axis = np.array([1.0, 0.0, 0.0])
    bend = rt.axis_angle_matrix(axis, 1.2)
    assert rt.off_hinge_angle(bend, axis) < 1e-12
    # A turn about an axis 30 degrees off the hinge: off by 2 asin(sin(angle / 2) sin 30).
    tilted = rt.axis_angle_matrix(np.array([math.cos(math.radians(30)), 0.0, math.sin(math.radians(30))]), 1.2)
    assert rt.off_hinge_angle(tilted, axis) == pytest.approx(2 * math.asin(math.sin(0.6) * 0.5), abs=1e-12)
    # The nearest turn about the hinge is the distance: no turn about it is nearer.
    turns = rt.axis_angle_matrix(axis, np.linspace(-math.pi, math.pi, 2001))
    assert rt.off_hinge_angle(tilted, axis) <= rotation_angle(np.swapaxes(turns, -1, -2) @ tilted).min() + 1e-12
    assert rt.off_hinge_angle(tilted, axis) == pytest.approx(rotation_angle(np.swapaxes(turns, -1, -2) @ tilted).min(),
                                                             abs=1e-5)
    twist = rt.axis_angle_matrix(Y, -2.0) @ rt.axis_angle_matrix(axis, 0.0)
    assert rt.twist_angle(twist) == pytest.approx(-2.0)
    swing_then_twist = rt.axis_angle_matrix(axis, 0.7) @ rt.axis_angle_matrix(Y, 0.5)
    assert rt.twist_angle(swing_then_twist) == pytest.approx(0.5)
