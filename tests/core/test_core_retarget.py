"""Rest-pose and roll independent retargeting: the same world pose on skeletons with T and A
rests and different bone rolls gives the same target local rotations."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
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
    upper arm (at ``bend_axis_angle`` in its x-z plane, so any way: forward, back, up, down)."""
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


def signed_angle(a, b, axis):
    return math.atan2(np.cross(a, b) @ axis, a @ b)


angle = st.floats(-math.pi, math.pi)
target_rests = st.tuples(rolls, st.sampled_from([0.0, 45.0]), st.sampled_from([0.0, 0.0, 1.5, 8.0, 20.0]), angle)
two_bends = st.lists(st.floats(math.radians(25.0), math.radians(170.0)), min_size=2, max_size=2)
two_angles = st.lists(angle, min_size=2, max_size=2)


@given(world_pose, rolls, target_rests, two_bends, two_angles, two_angles)
def test_a_bent_elbow_bends_about_the_targets_hinge_and_every_bone_points_where_the_sources_does(
        pose, rolls_source, target, bends, planes, twists):
    rest_target = bent_target(*target)
    source_rest, source = source_with_bend(pose, rolls_source, bends, planes, twists)
    names = {b: b for b in BONES}
    local = rt.retarget(source_rest, source, rest_target, PARENTS, names, hinges=HINGES)
    world = world_of(local, rest_target, PARENTS)
    today = world_of(rt.retarget(source_rest, source, rest_target, PARENTS, names), rest_target, PARENTS)
    for bone in BONES:
        assert angle_between(world[bone][:, 1], source[bone][:, 1]) < 1e-6, bone
    for i, (fore, upper) in enumerate(HINGES.items()):
        # Of the two turns that put the hinge across the bend, one pose takes the nearer: under
        # a quarter turn, and a little more for a hinge leaning along the upper arm (a slightly
        # bent rest's), whose two turns are not half a turn apart.
        lean = math.radians(target[2]) if target[2] < rt.HINGE_BENT_REST else 0.0
        leaning = min(1.0, math.tan(lean) / abs(math.tan(bends[i])))
        assert rotation_angle(today[upper].T @ world[upper]) <= math.pi / 2 + math.asin(leaning) + 1e-9
        along_u, along_f = rest_target[upper][:, 1], rest_target[fore][:, 1]
        axis = rt.hinge_axis(rest_target[upper], rest_target[fore])
        hinge = rest_target[fore] @ axis
        assert abs(hinge @ along_f) < 1e-9
        if target[2] >= rt.HINGE_BENT_REST:  # a bent rest: across the rest bones' plane
            np.testing.assert_allclose(abs(hinge @ np.cross(along_u, along_f)), np.linalg.norm(np.cross(along_u, along_f)))
        else:  # a straight one: across the upper arm and the front
            across = np.cross(along_u, rt.FRONT)
            across -= (across @ along_f) * along_f
            np.testing.assert_allclose(hinge, across / np.linalg.norm(across), atol=1e-9)
        front = np.cross(hinge, along_u) @ rt.FRONT
        assert front >= -1e-9 or target[2] >= rt.HINGE_BENT_REST  # flexing turns the forearm to the front
        np.testing.assert_allclose(local[fore] @ axis, axis, atol=1e-9)  # a turn about the hinge alone
        assert rt.off_hinge_angle(local[fore], axis) < 1e-7
        if target[2] == 0.0 or target[2] >= rt.HINGE_BENT_REST:
            # A hinge across both rest bones: the forearm turns from the upper arm by the source's
            # bend, one way or the other, its local rotation by that beyond the rest's own bend.
            flexion = signed_angle(world[upper][:, 1], world[fore][:, 1], world[fore] @ axis)
            assert abs(flexion) == pytest.approx(bends[i], abs=1e-7)
            rest_bend = signed_angle(along_u, along_f, hinge)
            np.testing.assert_allclose(local[fore], rt.axis_angle_matrix(axis, flexion - rest_bend), atol=1e-9)


@given(world_pose, rolls, target_rests, st.lists(st.floats(0.0, math.radians(9.99)), min_size=2, max_size=2),
       two_angles, two_angles)
def test_a_nearly_straight_elbow_gives_the_rest_correction_alone(pose, rolls_source, target, bends, planes, twists):
    rest_target = bent_target(*target)
    source_rest, source = source_with_bend(pose, rolls_source, bends, planes, twists)
    names = {b: b for b in BONES}
    kept = rt.retarget(source_rest, source, rest_target, PARENTS, names, hinges=HINGES)
    today = rt.retarget(source_rest, source, rest_target, PARENTS, names)
    for bone in BONES:
        np.testing.assert_allclose(kept[bone], today[bone], atol=1e-12)


@settings(max_examples=25)
@given(world_pose, rolls, target_rests, two_angles, two_angles)
def test_the_result_is_continuous_in_the_bend_through_the_blend(pose, rolls_source, target, planes, twists):
    """The elbow bent from straight to 32 degrees in 0.025 degree steps (one clip): no bone's
    frame jumps. Each step turns a bone by at most the bend's step plus the blend's share of its
    twist (under half a turn, the weight rising by at most 1.5 / 15 a degree)."""
    rest_target = bent_target(*target)
    step = math.radians(0.025)
    bends = np.arange(0.0, math.radians(32.0), step)
    source_rest, source = source_with_bend(pose, rolls_source, [bends, bends],
                                           [np.full_like(bends, p) for p in planes], [np.full_like(bends, t) for t in twists])
    local = rt.retarget(source_rest, source, rest_target, PARENTS, {b: b for b in BONES}, hinges=HINGES)
    world = world_of(local, rest_target, PARENTS)
    bound = step * (1.0 + 1.5 / math.radians(15.0) * math.pi) + 1e-9
    for bone in ("LeftArm", "LeftForeArm", "RightArm", "RightForeArm"):
        steps = rotation_angle(np.swapaxes(world[bone][:-1], -1, -2) @ world[bone][1:])
        assert steps.max() < bound, bone
    for fore, upper in HINGES.items():
        off = rt.off_hinge_angle(local[fore], rt.hinge_axis(rest_target[upper], rest_target[fore]))
        assert np.all(off[bends >= math.radians(25.0)] < 1e-7)


@given(world_pose, rolls, rolls, rolls, st.floats(20.0, 60.0), st.sampled_from([0.0, 45.0]),
       st.lists(st.floats(0.0, math.radians(150.0)), min_size=2, max_size=2), two_angles)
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


@given(rolls, rolls, st.floats(math.radians(32.0), math.radians(120.0)), st.floats(math.radians(25.0), math.radians(60.0)),
       st.floats(-1.2, 1.2))
def test_in_a_clip_a_hyperextended_frame_keeps_the_arms_twist(rolls_source, rolls_target, flexion, hyperextension, offset):
    """A clip that mostly flexes, one frame bent the other way in the same plane: every frame's
    upper arm takes the same turn (a straightening elbow does not swing it half a turn), and the
    odd frame bends the negative way about the hinge. ``offset``: how far (under a quarter
    turn) the source's bend plane is from where the rest correction puts the target's hinge."""
    rest_target, _ = skeleton(rolls_target)
    source_rest, source = source_with_bend([[0.0, 0.0, 0.0]] * len(BONES), rolls_source, [np.zeros(4)] * 2,
                                           [np.zeros(4)] * 2, [np.zeros(4)] * 2)
    names = {b: b for b in BONES}
    today = world_of(rt.retarget(source_rest, source, rest_target, PARENTS, names), rest_target, PARENTS)
    upper_rest, fore_rest = rest_target["LeftArm"], rest_target["LeftForeArm"]
    axis = rt.hinge_axis(upper_rest, fore_rest)
    hinge = today["LeftArm"][0] @ (upper_rest.T @ fore_rest @ axis)  # as the rest correction carries it
    along = today["LeftArm"][0][:, 1]
    bend_axis = rt.axis_angle_matrix(along, offset) @ hinge
    bends = np.array([flexion, flexion * 0.8, -hyperextension, flexion * 0.9])
    upper = np.broadcast_to(today["LeftArm"][0], (4, 3, 3))
    fore = rt.axis_angle_matrix(bend_axis, bends) @ today["LeftForeArm"][0]
    kept_upper, kept_fore = rt.keep_hinge(upper, fore, upper_rest, fore_rest, axis)
    np.testing.assert_allclose(kept_upper, np.broadcast_to(kept_upper[0], (4, 3, 3)), atol=1e-9)
    np.testing.assert_allclose(kept_upper[0], rt.axis_angle_matrix(along, offset) @ upper[0], atol=1e-9)
    local = (upper_rest.T @ fore_rest).T @ np.swapaxes(kept_upper, -1, -2) @ kept_fore
    np.testing.assert_allclose(local, rt.axis_angle_matrix(axis, bends), atol=1e-9)


def test_a_run_of_bent_frames_takes_one_of_the_two_turns_and_a_straight_frame_ends_the_run():
    """Frames bending about the carried hinge turned by 80 and by 100 degrees: in one run of bent
    frames both take the turn most of the run is nearer (80, 100), alone each takes its nearer
    (80, -80), and a straight frame between them starts a new run."""
    rest, _ = skeleton([0.0] * 6)
    upper_rest, fore_rest = rest["LeftArm"], rest["LeftForeArm"]
    axis = rt.hinge_axis(upper_rest, fore_rest)
    hinge, along = fore_rest @ axis, upper_rest[:, 1]

    def clip(turns, bends):
        fore = np.stack([rt.axis_angle_matrix(rt.axis_angle_matrix(along, math.radians(t)) @ hinge, math.radians(b))
                         @ fore_rest for t, b in zip(turns, bends)])
        kept = rt.keep_hinge(np.broadcast_to(upper_rest, fore.shape), fore, upper_rest, fore_rest, axis)[0]
        return np.degrees(rt.twist_angle(upper_rest.T @ kept))

    np.testing.assert_allclose(clip([80.0, 100.0], [90.0, 30.0]), [80.0, 100.0], atol=1e-9)
    np.testing.assert_allclose(clip([80.0, 100.0, 100.0], [90.0, 0.0, 30.0]), [80.0, 0.0, -80.0], atol=1e-9)
    for turn in (80.0, 100.0):
        np.testing.assert_allclose(clip([turn], [60.0]), [80.0 if turn < 90 else -80.0], atol=1e-9)


@settings(max_examples=20)
@given(rolls, rolls, st.floats(math.radians(12.0), math.radians(150.0)), angle, st.sampled_from([1.0, -1.0]))
def test_a_bend_plane_turning_all_the_way_round_moves_the_arm_without_a_pop(rolls_source, rolls_target, bend, start,
                                                                            direction):
    """A bent elbow whose bending plane turns a full turn about the upper arm, in 0.2 degree
    steps (the upper arm's own twist fixed): the upper arm turns with it, continuously, never
    half a turn at once where the plane passes across the hinge it carried, nor (bent within
    the blend, the turns part kept) where a turn passes half a turn."""
    rest_target, _ = skeleton(rolls_target)
    planes = start + direction * np.radians(np.arange(0.0, 360.0, 0.2))
    bends = np.full_like(planes, bend)
    source_rest, source = source_with_bend([[0.0, 0.0, 0.0]] * len(BONES), rolls_source, [bends, bends],
                                           [planes, planes], [np.zeros_like(planes)] * 2)
    local = rt.retarget(source_rest, source, rest_target, PARENTS, {b: b for b in BONES}, hinges=HINGES)
    world = world_of(local, rest_target, PARENTS)
    for bone in ("LeftArm", "LeftForeArm", "RightArm", "RightForeArm"):
        steps = rotation_angle(np.swapaxes(world[bone][:-1], -1, -2) @ world[bone][1:])
        assert steps.max() < math.radians(0.5), bone
        assert angle_between(world[bone][..., :, 1], source[bone][..., :, 1]).max() < 1e-6
    if bend >= math.radians(rt.HINGE_BLEND[1]):
        for fore, upper in HINGES.items():
            assert rt.off_hinge_angle(local[fore], rt.hinge_axis(rest_target[upper], rest_target[fore])).max() < 1e-7


def test_the_hinge_of_a_t_rest_arm_is_vertical_and_flexes_forward():
    """On a T rest facing Blender's front (the sample rig's), whatever the bones' rolls: the left
    elbow flexes about world -Z, the right about +Z, as the sample kimono's elbow examples do."""
    for rolls_target in ([0.0] * 6, [0.3, -1.0, 2.0, 0.5, -2.5, 1.2]):
        rest, _ = skeleton(rolls_target)
        for side, expected in (("Left", [0.0, 0.0, -1.0]), ("Right", [0.0, 0.0, 1.0])):
            axis = rt.hinge_axis(rest[f"{side}Arm"], rest[f"{side}ForeArm"])
            np.testing.assert_allclose(rest[f"{side}ForeArm"] @ axis, expected, atol=1e-12)
    # Another front (from the skeleton's feet) turns the hinge with it; an arm pointing to the
    # front has no axis across it and falls back to the forearm's local X.
    rest, _ = skeleton([0.0] * 6, 45.0)
    front = np.array([1.0, 0.0, 0.0])
    axis = rt.hinge_axis(rest["RightArm"], rest["RightForeArm"], front)
    along = rest["RightArm"][:, 1]
    np.testing.assert_allclose(rest["RightForeArm"] @ axis, np.cross(along, front) / np.linalg.norm(np.cross(along, front)))
    np.testing.assert_allclose(rt.hinge_axis(rest["LeftArm"], rest["LeftForeArm"], rest["LeftArm"][:, 1]), [1.0, 0.0, 0.0])


def test_keep_hinges_looks_through_a_bone_at_rest_between_but_not_a_posed_one():
    """A twist bone between upper arm and forearm (Daz's ShldrTwist): at rest relative to its
    parent, the forearm still bends about its hinge alone; posed, the pair is left as it was."""
    bones = dict(BONES)
    bones["LeftTwist"] = ("LeftArm", (1.0, 0.0, 0.0))
    parents = {b: p for b, (p, _) in bones.items()}
    parents["LeftForeArm"] = "LeftTwist"
    order = ["Hips", "Spine", "LeftArm", "LeftTwist", "LeftForeArm", "RightArm", "RightForeArm"]
    rest = {b: frame_along(bones[b][1], 0.3 * i) for i, b in enumerate(order)}
    parents = {b: parents[b] for b in order}
    upper = rt.axis_angle_matrix(np.array([0.0, 1.0, 0.0]), 0.4) @ rest["LeftArm"]
    fore = rt.axis_angle_matrix(np.array([0.3, 0.2, 0.9]), 1.1) @ rest["LeftForeArm"]
    posed_world = {"LeftArm": upper, "LeftForeArm": fore}
    kept = rt.keep_hinges(posed_world, rest, parents, {"LeftForeArm": "LeftArm"})
    local = rt.local_rotations(rest, parents, kept)
    axis = rt.hinge_axis(rest["LeftArm"], rest["LeftForeArm"])
    assert rt.off_hinge_angle(local["LeftForeArm"], axis) < 1e-9
    assert rt.off_hinge_angle(rt.local_rotations(rest, parents, posed_world)["LeftForeArm"], axis) > 0.1
    posed_world["LeftTwist"] = rest["LeftTwist"]
    left = rt.keep_hinges(posed_world, rest, parents, {"LeftForeArm": "LeftArm"})
    for bone in posed_world:
        np.testing.assert_array_equal(left[bone], posed_world[bone])


def test_off_hinge_and_twist_angles_of_known_rotations():
    axis = np.array([1.0, 0.0, 0.0])
    assert rt.off_hinge_angle(rt.axis_angle_matrix(axis, 1.2), axis) < 1e-12
    # A turn about an axis 30 degrees off the hinge: off by 2 asin(sin(angle / 2) sin 30), and
    # no turn about the hinge is nearer.
    tilted = rt.axis_angle_matrix(np.array([math.cos(math.radians(30)), 0.0, math.sin(math.radians(30))]), 1.2)
    assert rt.off_hinge_angle(tilted, axis) == pytest.approx(2 * math.asin(math.sin(0.6) * 0.5), abs=1e-12)
    turns = rt.axis_angle_matrix(axis, np.linspace(-math.pi, math.pi, 2001))
    nearest = rotation_angle(np.swapaxes(turns, -1, -2) @ tilted).min()
    assert nearest - 1e-5 <= rt.off_hinge_angle(tilted, axis) <= nearest + 1e-12
    assert rt.twist_angle(rt.axis_angle_matrix(Y, -2.0)) == pytest.approx(-2.0)
    assert rt.twist_angle(rt.axis_angle_matrix(axis, 0.7) @ rt.axis_angle_matrix(Y, 0.5)) == pytest.approx(0.5)


def test_the_front_the_hinge_takes_is_the_feet_toes_or_blenders():
    """``presets.facing``, the front ``hinge_axis`` is given for a skeleton: the mean step from
    each foot to its toe, else Blender's -Y."""
    from kimono_addon.core import presets

    parents = {"Hips": None, "Spine": "Hips", "LeftArm": "Spine", "RightArm": "Spine", "LeftLeg": "Hips",
               "LeftFoot": "LeftLeg", "LeftToe": "LeftFoot", "RightLeg": "Hips", "RightFoot": "RightLeg",
               "RightToe": "RightFoot"}
    heads = {"Hips": (0, 0, 1.0), "Spine": (0, 0, 1.2), "LeftArm": (0, 0.2, 1.4), "RightArm": (0, -0.2, 1.4),
             "LeftLeg": (0, 0.1, 0.9), "LeftFoot": (0, 0.1, 0.1), "LeftToe": (0.15, 0.12, 0.0),
             "RightLeg": (0, -0.1, 0.9), "RightFoot": (0, -0.1, 0.1), "RightToe": (0.15, -0.12, 0.0)}
    np.testing.assert_allclose(presets.facing(list(parents), parents, heads), [1.0, 0.0, 0.0], atol=1e-12)
    no_feet = {b: p for b, p in parents.items() if "Leg" not in b and "Foot" not in b and "Toe" not in b}
    np.testing.assert_allclose(presets.facing(list(no_feet), no_feet, heads), [0.0, -1.0, 0.0])
    assert presets.facing([], {}, {}).tolist() == [0.0, -1.0, 0.0]
