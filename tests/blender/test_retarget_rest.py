"""One motion on two source skeletons that differ in rest pose (T versus A), bone roll, bone names
(Rigify versus Mixamo) and object transform, retargeted onto the example's armature: the joint
rotations read for the ratios, and the ratios, agree on every frame; baked and live agree too."""
import math

import bpy
import numpy as np
import pytest
from helpers import set_world_rotation
from mathutils import Matrix, Vector

from kimono_addon.blender import compat
from kimono_addon.blender import garment as garment_model
from kimono_addon.blender.drive import pose_reading
from kimono_addon.blender.retarget import transfer
from kimono_addon.core import presets

FRAMES = range(1, 25)
SHOULDER = 1.4

# role -> (Rigify name, Mixamo name, parent role, head, tail) in the T pose, world, facing -Y.
BONES = {
    "hips": ("spine", "mixamorig:Hips", None, (0, 0, 0.95), (0, 0, 1.1)),
    "belly": ("spine.001", "mixamorig:Spine", "hips", (0, 0, 1.1), (0, 0, 1.2)),
    "spine": ("spine.002", "mixamorig:Spine1", "belly", (0, 0, 1.2), (0, 0, 1.3)),
    "chest": ("spine.003", "mixamorig:Spine2", "spine", (0, 0, 1.3), (0, 0, SHOULDER)),
    "arm.L": ("upper_arm.L", "mixamorig:LeftArm", "chest", (0.18, 0, SHOULDER), (0.46, 0, SHOULDER)),
    "fore.L": ("forearm.L", "mixamorig:LeftForeArm", "arm.L", (0.46, 0, SHOULDER), (0.72, 0, SHOULDER)),
    "arm.R": ("upper_arm.R", "mixamorig:RightArm", "chest", (-0.18, 0, SHOULDER), (-0.46, 0, SHOULDER)),
    "fore.R": ("forearm.R", "mixamorig:RightForeArm", "arm.R", (-0.46, 0, SHOULDER), (-0.72, 0, SHOULDER)),
}
ROLLS_A = {"hips": 0.4, "belly": -0.3, "spine": 2.0, "chest": -1.0, "arm.L": 0.9, "fore.L": -2.2, "arm.R": 1.7, "fore.R": 0.5}


def _a_turn(role, degrees=45.0):
    """The A rest: arms turned down about the forward axis."""
    if not role.startswith(("arm", "fore")):
        return Matrix.Identity(3)
    sign = 1.0 if role.endswith(".L") else -1.0
    return Matrix.Rotation(math.radians(sign * degrees), 3, "Y")


def _names(column):
    """Role -> bone name: column 0 Rigify, 1 Mixamo, or a preset's name (its own names, the
    extra "belly" bone none of them maps)."""
    if isinstance(column, int):
        return {role: names[column] for role, names in BONES.items()}
    preset = presets.PRESETS[column]
    prefix = preset.prefixes[0]
    roles = {"hips": "SpineBase", "spine": "SpineMid", "chest": "SpineShoulder", "arm.L": "ShoulderLeft",
             "fore.L": "ElbowLeft", "arm.R": "ShoulderRight", "fore.R": "ElbowRight"}
    return {role: prefix + (preset.roles[roles[role]] if role in roles else "belly_extra") for role in BONES}


def _build(name, column, a_pose, object_matrix):
    data = bpy.data.armatures.new(name)
    rig = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(rig)
    rig.matrix_world = object_matrix
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    inverse = object_matrix.inverted()
    names = _names(column)
    for role, (_, _, parent, head, tail) in BONES.items():
        bone = data.edit_bones.new(names[role])
        turn = _a_turn(role) if a_pose else Matrix.Identity(3)
        origin = Vector(BONES["arm.L" if role.endswith(".L") else "arm.R"][3]) if role[:3] in ("arm", "for") else Vector(head)
        h, t = origin + turn @ (Vector(head) - origin), origin + turn @ (Vector(tail) - origin)
        bone.head, bone.tail = inverse @ h, inverse @ t
        bone.roll = ROLLS_A[role] if a_pose else 0.0
        if parent:
            bone.parent = data.edit_bones[names[parent]]
    bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"
    return rig


def _motion(role, frame):
    """World rotation G(t) of each limb away from its T rest (the same motion for both skeletons)."""
    s = (frame - 1) / (len(FRAMES) - 1)
    hips = Matrix.Rotation(math.radians(35 * s), 3, "Z")
    bend = hips @ Matrix.Rotation(math.radians(12 * s), 3, "X")
    if role in ("hips", "belly"):
        return hips
    if role in ("spine", "chest"):
        return bend
    left = role.endswith(".L")
    drop = Matrix.Rotation(math.radians((60 if left else -75) * s), 3, "Y")
    forward = Matrix.Rotation(math.radians((20 if left else -10) * s), 3, "Z")
    arm = bend @ forward @ drop
    axis = Vector((1.0 if left else -1.0, 0.0, 0.0))
    twist = Matrix.Rotation(math.radians(25 * s), 3, axis)
    if role.startswith("arm"):
        return arm @ twist
    return arm @ twist @ Matrix.Rotation(math.radians((50 if left else 35) * s), 3, "Z")


def _animate(rig, column, a_pose):
    """Key every bone so its world frame is G(t) F_T_rest O (the skeleton's own roll and rest)."""
    names = _names(column)
    by_name = {names[role]: role for role in BONES}
    world = rig.matrix_world.to_3x3().normalized()
    for frame in FRAMES:
        for role in BONES:  # parents first
            name = names[role]
            rest_world = world @ rig.data.bones[name].matrix_local.to_3x3()
            # F_A_rest = turn F_T_rest, so G F_T_rest O = G turn^-1 R_rest.
            turn = _a_turn(role) if a_pose else Matrix.Identity(3)
            target = _motion(role, frame) @ turn.inverted() @ rest_world
            set_world_rotation(rig, rig.pose.bones[name], target)
        for pose_bone in rig.pose.bones:
            pose_bone.keyframe_insert("rotation_quaternion", frame=frame)
    assert set(by_name) == set(rig.pose.bones.keys())


@pytest.fixture
def driven_example(example):
    assert example.import_targets() == {"FINISHED"}
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES[0], FRAMES[-1]
    example.rig.animation_data_clear()
    t_rig = _build("SourceT", 0, False, Matrix.Identity(4))
    a_rig = _build("SourceA", 1, True, Matrix.Translation((2.0, 1.0, 0.0)) @ Matrix.Rotation(math.radians(90), 4, "Z"))
    _animate(t_rig, 0, False)
    _animate(a_rig, 1, True)
    return example, t_rig, a_rig


def _read(example):
    scene = bpy.context.scene
    database = garment_model.database_of(example.garment)
    rotations, ratios = [], []
    for frame in FRAMES:
        scene.frame_set(frame)
        evaluated = example.rig.evaluated_get(bpy.context.evaluated_depsgraph_get())
        q = {j.name: pose_reading.local_rotation(evaluated, j.bone) for j in database.joints}
        rotations.append(q)
        ratios.append(np.array(database.evaluate(q).ratios, dtype=float))
        keys = example.key_values()
        assert all(math.isfinite(v) for v in keys.values())
    return rotations, np.array(ratios)


def _rotation_gap(a, b):
    """Largest angle (degrees) between the same joint's rotations, from the chord (acos of a dot
    product near 1 would turn float32 rounding into hundredths of a degree)."""
    def angle(p, q):
        p, q = np.asarray(p, float), np.asarray(q, float)
        chord = min(np.linalg.norm(p - q), np.linalg.norm(p + q))
        return math.degrees(4 * math.asin(min(1.0, chord / 2)))
    return max(angle(x[j], y[j]) for x, y in zip(a, b) for j in x)


def test_same_world_pose_on_t_and_a_rest_skeletons_gives_the_same_ratios(driven_example, capsys):
    example, t_rig, a_rig = driven_example
    scene = bpy.context.scene
    bones_t = transfer.bake_retarget(scene, t_rig, example.rig, FRAMES[0], FRAMES[-1])
    assert {"LeftArm", "RightArm", "LeftForeArm", "RightForeArm", "Hips", "Spine"} <= set(bones_t)
    rotations_t, ratios_t = _read(example)
    transfer.bake_retarget(scene, a_rig, example.rig, FRAMES[0], FRAMES[-1])
    rotations_a, ratios_a = _read(example)
    gap = np.max(np.abs(ratios_t - ratios_a))
    with capsys.disabled():
        print(f"\n  T vs A rest: largest ratio gap {gap:.2e}, "
              f"largest joint rotation gap {_rotation_gap(rotations_t, rotations_a):.2e} deg")
    assert gap < 1e-3
    assert _rotation_gap(rotations_t, rotations_a) < 0.01
    # The motion really moves the ratios: the arms come down from T.
    assert np.max(np.abs(ratios_t[-1] - ratios_t[0])) > 0.5


CONVENTIONS = [p for p in presets.PRESETS if p not in ("RIGIFY", "MIXAMO")]  # those two: above


@pytest.mark.parametrize("a_rest", [False, True], ids=["T", "A"])
@pytest.mark.parametrize("convention", CONVENTIONS)
def test_every_convention_on_either_rest_gives_the_t_rest_rigify_ratios(driven_example, convention, a_rest):
    example, t_rig, _ = driven_example
    scene = bpy.context.scene
    transfer.bake_retarget(scene, t_rig, example.rig, FRAMES[0], FRAMES[-1])
    _, ratios_t = _read(example)
    other = _build(f"Source{convention}", convention, a_rest,
                   Matrix.Translation((-1.0, 2.0, 0.0)) @ Matrix.Rotation(math.radians(-30), 4, "Z"))
    _animate(other, convention, a_rest)
    assert transfer.detect(other).preset == convention
    transfer.bake_retarget(scene, other, example.rig, FRAMES[0], FRAMES[-1])
    _, ratios = _read(example)
    assert np.max(np.abs(ratios - ratios_t)) < 1e-5


def test_live_constraints_follow_like_the_bake(driven_example):
    example, t_rig, a_rig = driven_example
    scene = bpy.context.scene
    transfer.bake_retarget(scene, a_rig, example.rig, FRAMES[0], FRAMES[-1])
    baked, baked_ratios = _read(example)
    bones = transfer.constrain_live(a_rig, example.rig)
    assert example.rig.animation_data.action is None and example.rig.kimono_retarget.live
    assert all(example.rig.pose.bones[b].constraints[transfer.CONSTRAINT_NAME] for b in bones)
    live, live_ratios = _read(example)
    assert _rotation_gap(baked, live) < 0.01
    assert np.max(np.abs(baked_ratios - live_ratios)) < 1e-3
    transfer.remove_live(example.rig)
    assert not any(len(pb.constraints) for pb in example.rig.pose.bones)


def test_world_directions_match_the_source_on_every_frame(driven_example):
    example, t_rig, a_rig = driven_example
    scene = bpy.context.scene
    transfer.bake_retarget(scene, a_rig, example.rig, FRAMES[0], FRAMES[-1])
    pairs = {"mixamorig:LeftArm": "LeftArm", "mixamorig:RightForeArm": "RightForeArm", "mixamorig:Spine1": "Spine"}
    for frame in FRAMES[::5]:
        scene.frame_set(frame)
        source = transfer.world_pose(a_rig, pairs)
        target = transfer.world_pose(example.rig, pairs.values())
        for s, t in pairs.items():
            np.testing.assert_allclose(target[t][:, 1], source[s][:, 1], atol=1e-4)


def test_a_broken_source_frame_is_held_not_passed_on(driven_example):
    example, t_rig, a_rig = driven_example
    scene = bpy.context.scene
    curves = compat.action_fcurves(a_rig.animation_data)
    w = curves.find('pose.bones["mixamorig:LeftArm"].rotation_quaternion', index=0)
    point = [p for p in w.keyframe_points if p.co[0] == 5][0]
    point.co[1] = float("nan")
    w.update()
    scene.frame_set(5)
    assert not np.all(np.isfinite(np.array(a_rig.pose.bones["mixamorig:LeftArm"].matrix)))
    transfer.bake_retarget(scene, a_rig, example.rig, FRAMES[0], FRAMES[-1])
    held = {}
    for frame in (4, 5):
        scene.frame_set(frame)
        held[frame] = transfer.world_pose(example.rig, ["LeftArm"])["LeftArm"]  # the world frame is held
        assert all(math.isfinite(v) for v in example.key_values().values())
    np.testing.assert_allclose(held[5], held[4], atol=1e-5)


# The elbow's hinge on a kimono rig of any convention: found from the rig's rest and front
# (``core.retarget.hinge_axis``), whatever its names, rolls or rest. A skeleton with hands, so
# that the structure finds its arms too: role -> (parent role, head, tail), T pose, facing -Y.
TARGET = {
    "SpineBase": (None, (0, 0, 0.95), (0, 0, 1.1)),
    "SpineMid": ("SpineBase", (0, 0, 1.1), (0, 0, 1.25)),
    "SpineShoulder": ("SpineMid", (0, 0, 1.25), (0, 0, SHOULDER)),
    "Neck": ("SpineShoulder", (0, 0, SHOULDER), (0, 0, 1.55)),
    "ShoulderLeft": ("SpineShoulder", (0.18, 0, SHOULDER), (0.46, 0, SHOULDER)),
    "ElbowLeft": ("ShoulderLeft", (0.46, 0, SHOULDER), (0.72, 0, SHOULDER)),
    "WristLeft": ("ElbowLeft", (0.72, 0, SHOULDER), (0.8, 0, SHOULDER)),
    "ShoulderRight": ("SpineShoulder", (-0.18, 0, SHOULDER), (-0.46, 0, SHOULDER)),
    "ElbowRight": ("ShoulderRight", (-0.46, 0, SHOULDER), (-0.72, 0, SHOULDER)),
    "WristRight": ("ElbowRight", (-0.72, 0, SHOULDER), (-0.8, 0, SHOULDER)),
}
SOURCE_TILT = 30.0  # degrees: the source's elbows bend about an axis this far round the arm from the rig's hinge


def _target_rig(convention, a_rest):
    """A kimono rig named by ``convention`` (a preset, or "STRUCTURE": names no preset knows), on
    the T rest with no roll or on an A rest (arms 45 degrees down) with other rolls, its object
    turned and moved (the character with it: it faces the object's -Y)."""
    if convention == "STRUCTURE":
        names = {role: f"Xb{i:02d}" for i, role in enumerate(TARGET)}
    else:
        preset = presets.PRESETS[convention]
        names = {role: preset.prefixes[0] + preset.roles[role] for role in TARGET}
    object_matrix = (Matrix.Translation((1.0, -2.0, 0.0)) @ Matrix.Rotation(math.radians(25), 4, "Z") if a_rest
                     else Matrix.Identity(4))
    data = bpy.data.armatures.new(f"Kimono{convention}")
    rig = bpy.data.objects.new(data.name, data)
    bpy.context.scene.collection.objects.link(rig)
    rig.matrix_world = object_matrix
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    for i, (role, (parent, head, tail)) in enumerate(TARGET.items()):
        bone = data.edit_bones.new(names[role])
        side = "Left" if role.endswith("Left") else "Right" if role.endswith("Right") else None
        turn = Matrix.Rotation(math.radians(45.0 if side == "Left" else -45.0), 3, "Y") if a_rest and side else Matrix.Identity(3)
        origin = Vector(TARGET[f"Shoulder{side}"][1]) if side else Vector(head)
        bone.head, bone.tail = (origin + turn @ (Vector(p) - origin) for p in (head, tail))
        bone.roll = 0.6 * (i % 4) - 0.7 if a_rest else 0.0
        if parent:
            bone.parent = data.edit_bones[names[parent]]
    bpy.ops.object.mode_set(mode="OBJECT")
    return rig, names


def _source_off_the_hinge():
    """A T-rest source (Rigify names) whose arms drop, twist and bend, each forearm about an axis
    ``SOURCE_TILT`` degrees round its upper arm from the rig's hinge (as CMU's elbows are about
    28 degrees from the sample rig's), to 80 degrees."""
    rig = _build("SourceHinge", 0, False, Matrix.Identity(4))
    names = _names(0)
    for frame in FRAMES:
        s = (frame - 1) / (len(FRAMES) - 1)
        for role in BONES:
            motion = _motion(role, frame)
            if role.startswith("fore"):
                left = role.endswith(".L")
                along = Vector((1.0 if left else -1.0, 0.0, 0.0))
                hinge = Matrix.Rotation(math.radians(SOURCE_TILT), 3, along) @ Vector((0.0, 0.0, -1.0 if left else 1.0))
                motion = _motion(f"arm.{role[-1]}", frame) @ Matrix.Rotation(math.radians(80.0 * s), 3, hinge)
            set_world_rotation(rig, rig.pose.bones[names[role]], motion @ rig.data.bones[names[role]].matrix_local.to_3x3())
        for pose_bone in rig.pose.bones:
            pose_bone.keyframe_insert("rotation_quaternion", frame=frame)
    return rig


def _arms(rig, names):
    """Per frame of ``FRAMES``: role -> world frame of the rig's arm bones."""
    roles = ("ShoulderLeft", "ElbowLeft", "ShoulderRight", "ElbowRight")
    frames = []
    for frame in FRAMES:
        bpy.context.scene.frame_set(frame)
        posed = transfer.world_pose(rig, [names[r] for r in roles])
        frames.append({r: posed[names[r]] for r in roles})
    return {r: np.array([f[r] for f in frames]) for r in roles}


def _off_hinge(rig, names, arms):
    """Side -> (off-hinge angle, elbow bend) per frame in degrees, and the hinge at rest (world)."""
    from kimono_addon.core import retarget as rt

    rest = transfer.world_rest(rig)
    out = {}
    for side in ("Left", "Right"):
        upper, fore = names[f"Shoulder{side}"], names[f"Elbow{side}"]
        axis = rt.hinge_axis(rest[upper], rest[fore], transfer.facing(rig))
        u, f = arms[f"Shoulder{side}"], arms[f"Elbow{side}"]
        local = (rest[upper].T @ rest[fore]).T @ np.swapaxes(u, -1, -2) @ f
        bend = np.arctan2(np.linalg.norm(np.cross(u[:, :, 1], f[:, :, 1]), axis=-1), np.sum(u[:, :, 1] * f[:, :, 1], axis=-1))
        out[side] = (np.degrees(rt.off_hinge_angle(local, axis)), np.degrees(bend), rest[fore] @ axis)
    return out


@pytest.mark.parametrize("a_rest", [False, True], ids=["T", "A"])
@pytest.mark.parametrize("convention", list(presets.PRESETS) + ["STRUCTURE"])
def test_every_convention_as_the_kimono_rig_keeps_its_elbows_hinge(blank, convention, a_rest):
    source = _source_off_the_hinge()
    rig, names = _target_rig(convention, a_rest)
    found = transfer.detect(rig)
    assert found.preset == convention and found.bones["ElbowLeft"] == names["ElbowLeft"]
    world = np.array(rig.matrix_world.to_3x3().normalized())
    source_names = _names(0)
    scene = bpy.context.scene
    offs = {}
    for keep in (False, True):
        transfer.bake_retarget(scene, source, rig, FRAMES[0], FRAMES[-1], keep_hinge=keep)
        arms = _arms(rig, names)
        source_arms = _arms(source, {"ShoulderLeft": source_names["arm.L"], "ElbowLeft": source_names["fore.L"],
                                     "ShoulderRight": source_names["arm.R"], "ElbowRight": source_names["fore.R"]})
        for role, frames in arms.items():  # every arm bone points where the source's does
            chord = np.linalg.norm(frames[:, :, 1] - source_arms[role][:, :, 1], axis=-1)
            assert np.degrees(2 * np.arcsin(np.clip(chord / 2, 0, 1))).max() < 0.03, (keep, role)
        offs[keep] = _off_hinge(rig, names, arms)
    for side, sign in (("Left", -1.0), ("Right", 1.0)):
        (before, bend, hinge), (after, _, _) = offs[False][side], offs[True][side]
        # The hinge at rest: vertical on the T, turned down with the arm on the A, whatever the
        # rolls, and turned with the object (its front, -Y): the elbow flexes forward.
        turn = Matrix.Rotation(math.radians(45.0 if side == "Left" else -45.0), 3, "Y") if a_rest else Matrix.Identity(3)
        np.testing.assert_allclose(hinge, world @ np.array(turn @ Vector((0.0, 0.0, sign))), atol=1e-6)
        full = bend >= 25.0
        assert full.sum() >= len(FRAMES) // 2
        assert before[full].min() > 5.0  # the source's bend is off the rig's hinge
        assert after[full].max() < 0.01, side


def test_directions_alone_keep_the_hinge_too(blank):
    """A source of joint positions only (a Kinect table): each bone swung from its rest without
    twist, then the elbows put on the hinge, the directions unchanged."""
    source = _source_off_the_hinge()
    rig, names = _target_rig("STRUCTURE", True)
    source_names = _names(0)
    roles = {"ShoulderLeft": "arm.L", "ElbowLeft": "fore.L", "ShoulderRight": "arm.R", "ElbowRight": "fore.R"}
    source_arms = _arms(source, {role: source_names[r] for role, r in roles.items()})
    directions = {names[role]: frames[:, :, 1] for role, frames in source_arms.items()}
    offs = {}
    for keep in (False, True):
        transfer.bake_directions(bpy.context.scene, rig, directions, FRAMES[0], keep_hinge=keep)
        arms = _arms(rig, names)
        for role, frames in arms.items():
            np.testing.assert_allclose(frames[:, :, 1], source_arms[role][:, :, 1], atol=5e-4)
        offs[keep] = _off_hinge(rig, names, arms)
    for side in ("Left", "Right"):
        (before, bend, _), (after, _, _) = offs[False][side], offs[True][side]
        assert before[bend >= 25.0].max() > 1.0
        assert after[bend >= 25.0].max() < 0.01
