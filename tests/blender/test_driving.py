"""Driving the keys every frame: same-frame correctness on both handler paths, posing by hand,
rendering an animation, and playback surviving a broken setup."""
import contextlib
import math
import sys

import bpy
import numpy as np
import pytest
from helpers import animate, evaluated_positions, key_writes

from kimono_addon.blender import compat, scene_data
from kimono_addon.blender import garment as garment_model
from kimono_addon.blender.drive import key_relay, pose_reading, python_backend, runtime
from kimono_addon.core.symmetry import mirror_correspondence
from kimono_lab.example_garment import world_rotation_to_local


def _arm_down_keys(rig, frames=(1, 24), side="Right"):
    sign = 1.0 if side == "Right" else -1.0
    return [(frames[0], world_rotation_to_local(rig, f"{side}Arm", (0, sign, 0), 0)),
            (frames[1], world_rotation_to_local(rig, f"{side}Arm", (0, sign, 0), -70))]


def _expected(example, frame_rotations):
    """Key values the method gives for these joint rotations, computed without Blender's python_backend."""
    database = garment_model.database_of(example.garment)
    evaluation = database.evaluate(frame_rotations)
    return {t.name: r for t, r in zip(database.targets, evaluation.ratios)}


def _evaluated_rotations(example):
    rig = example.rig.evaluated_get(bpy.context.evaluated_depsgraph_get())
    return {j.name: pose_reading.local_rotation(rig, j.bone) for j in example.garment.kimono.joints}


def _mesh_with_values(example, values):
    """The evaluated garment with the keys set by hand (driving off), for comparison."""
    garment = example.garment
    garment.kimono.enabled = False
    for name, value in values.items():
        garment.data.shape_keys.key_blocks[name].value = value
    bpy.context.view_layer.update()
    positions = evaluated_positions(garment)
    garment.kimono.enabled = True
    return positions


@pytest.fixture
def animated(example):
    example.import_targets()
    example.rig.animation_data_create()
    animate(example.rig, "RightArm", _arm_down_keys(example.rig))
    animate(example.rig, "LeftForeArm",
            [(1, (1, 0, 0, 0)), (24, world_rotation_to_local(example.rig, "LeftForeArm", (0, 0, 1), 80))])
    return example


def _check_frames(example, frames):
    scene = bpy.context.scene
    seen = []
    for frame in frames:
        scene.frame_set(frame)
        live = evaluated_positions(example.garment)
        values = example.key_values()
        expected = _expected(example, _evaluated_rotations(example))
        for name, value in expected.items():
            assert values[name] == pytest.approx(value, abs=1e-6), f"frame {frame}: {name}"
        reference = _mesh_with_values(example, expected)
        assert np.abs(live - reference).max() < 1e-6, f"frame {frame}: evaluated garment is not this frame's blend"
        seen.append(live)
    # Consecutive frames differ, so a garment one frame late would have failed above.
    assert all(np.abs(a - b).max() > 1e-3 for a, b in zip(seen, seen[1:]))


@contextlib.contextmanager
def _post_handler_writes():
    """The number of key writes the post handler made, per frame, while inside the block."""
    post_writes = []

    def spy(scene, depsgraph=None):
        before = key_writes()
        python_backend.on_frame_change_post(scene, depsgraph)
        post_writes.append(key_writes() - before)

    post = bpy.app.handlers.frame_change_post
    post[post.index(python_backend.on_frame_change_post)] = spy
    try:
        yield post_writes
    finally:
        post[post.index(spy)] = python_backend.on_frame_change_post


def test_same_frame_with_action_uses_the_pre_handler(animated):
    assert pose_reading.predictable(animated.rig)
    with _post_handler_writes() as post_writes:
        _check_frames(animated, [5, 6, 12, 13, 20, 3])
    # The pre handler predicted every frame; the post handler found nothing left to write.
    assert post_writes and not any(post_writes)


def test_the_profiled_functions_are_what_a_driven_frame_runs(animated):
    # make profile line-profiles runtime.per_frame_functions(): a list naming code no frame runs
    # (renamed, inlined, left behind) would profile nothing there.
    listed = {getattr(f, "__wrapped__", f).__code__: f.__qualname__ for f in runtime.per_frame_functions()}
    ran = set()

    def note(frame, event, arg):
        if event == "call":
            ran.add(frame.f_code)

    sys.setprofile(note)
    try:
        for frame in range(1, 8):
            bpy.context.scene.frame_set(frame)
    finally:
        sys.setprofile(None)
    assert sorted(name for code, name in listed.items() if code not in ran) == []


def test_prediction_follows_replaced_fcurves(animated):
    bpy.context.scene.frame_set(5)  # the prediction now knows where the curves are
    rig = animated.rig
    curves = [c for c in compat.action_fcurves(rig.animation_data) if '"RightArm"' in c.data_path]
    for curve in curves:
        compat.action_fcurves(rig.animation_data).remove(curve)
    animate(rig, "RightArm", _arm_down_keys(rig, frames=(1, 12)))  # as many curves, at other indices
    with _post_handler_writes() as post_writes:
        _check_frames(animated, [6, 7, 9, 10])
    # The kept indices now point at LeftForeArm's curves: the first frame after the edit is
    # corrected after evaluation, and the curves are found again.
    assert post_writes[0] == 1 and post_writes[1:] and not any(post_writes[1:])


def test_pose_changed_after_the_prediction_is_caught_after_the_frame(animated):
    rig = animated.rig

    def turn_left_arm(scene, depsgraph=None):  # another tool's pre handler, running after ours
        degrees = -5.0 * scene.frame_current
        rig.pose.bones["LeftArm"].rotation_quaternion = world_rotation_to_local(rig, "LeftArm", (0, -1, 0), degrees)

    bpy.app.handlers.frame_change_pre.append(turn_left_arm)
    try:
        _check_frames(animated, [4, 5, 9])
    finally:
        bpy.app.handlers.frame_change_pre.remove(turn_left_arm)


@pytest.mark.parametrize("kind", ["IK", "SPLINE_IK"])
def test_ik_below_a_joint_is_read_after_the_frame(animated, kind):
    rig = animated.rig
    target = bpy.data.objects.new("IkTarget", None)
    bpy.context.scene.collection.objects.link(target)
    target.location = (-0.6, -0.3, 1.2)
    constraint = rig.pose.bones["RightForeArm"].constraints.new(kind)
    constraint.chain_count = 2
    if kind == "IK":
        constraint.target = target
    assert pose_reading.predicted_rotation(rig, "RightArm", 5) is None
    _check_frames(animated, [4, 5, 11])


def test_same_frame_with_constraints_uses_the_post_handler(animated):
    rig = animated.rig
    driver_empty = bpy.data.objects.new("ArmTarget", None)
    bpy.context.scene.collection.objects.link(driver_empty)
    driver_empty.rotation_mode = "XYZ"
    for frame, degrees in ((1, 0.0), (24, 60.0)):
        driver_empty.rotation_euler = (0.0, math.radians(degrees), 0.0)
        driver_empty.keyframe_insert("rotation_euler", frame=frame)
    constraint = rig.pose.bones["RightArm"].constraints.new("COPY_ROTATION")
    constraint.target = driver_empty
    constraint.mix_mode = "ADD"
    constraint.target_space = constraint.owner_space = "LOCAL"
    assert pose_reading.predicted_rotation(rig, "RightArm", 5) is None
    _check_frames(animated, [4, 5, 11, 18])


def test_posing_by_hand_updates_without_a_frame_change(animated):
    rig = animated.rig
    rig.animation_data.action = None
    frame = bpy.context.scene.frame_current
    writes = key_writes()
    rig.pose.bones["RightArm"].rotation_quaternion = world_rotation_to_local(rig, "RightArm", (0, 1, 0), -40)
    bpy.context.view_layer.update()
    assert bpy.context.scene.frame_current == frame
    values = animated.key_values()
    # Paper ratios at an example's own pose with its two neighbours similar: 1/(n-1) = 0.5.
    assert values["ShoulderRight_40"] == pytest.approx(0.5)
    assert values["ShoulderRight_20"] + values["ShoulderRight_60"] == pytest.approx(0.5)
    assert key_writes() == writes + 1  # one write, then the garment's own update wrote nothing
    bpy.context.view_layer.update()
    assert key_writes() == writes + 1


def test_render_animation_renders_each_frames_own_shape(animated, tmp_path):
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x = scene.render.resolution_y = 64
    scene.render.image_settings.file_format = "PNG"
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -3.0, 1.2)
    camera.rotation_euler = (math.radians(88), 0.0, 0.0)
    scene.camera = camera
    scene.frame_start, scene.frame_end = 6, 9

    def render(folder):
        scene.render.filepath = str(tmp_path / folder / "f_")
        bpy.ops.render.render(animation=True)
        images = []
        for frame in range(6, 10):
            image = bpy.data.images.load(str(tmp_path / folder / f"f_{frame:04d}.png"))
            images.append(np.array(image.pixels[:]))
            bpy.data.images.remove(image)
        return images

    live = render("live")
    bpy.ops.kimono.bake(frame_start=6, frame_end=9)
    assert not animated.garment.kimono.enabled
    baked = render("baked")
    for frame, a, b in zip(range(6, 10), live, baked):
        assert np.abs(a - b).max() < 1e-6, f"frame {frame} rendered another frame's shape"
    assert all(np.abs(a - b).max() > 0 for a, b in zip(live, live[1:]))


def test_missing_bone_is_reported_once_and_playback_goes_on(animated, caplog):
    animated.garment.kimono.joints["ElbowLeft"].bone = "NoSuchBone"
    scene = bpy.context.scene
    with caplog.at_level("WARNING", logger="kimono_addon"):
        for frame in range(1, 8):
            scene.frame_set(frame)
    messages = [r.getMessage() for r in caplog.records if "NoSuchBone" in r.getMessage()]
    assert len(messages) == 1
    assert any("NoSuchBone" in m for m in runtime.status(animated.garment))
    # The other joints still follow the pose.
    assert animated.key_values()["ShoulderRight_00"] < 1.0


def test_deleted_armature_is_reported_and_playback_goes_on(animated):
    bpy.data.objects.remove(animated.rig)
    scene = bpy.context.scene
    for frame in range(1, 5):
        scene.frame_set(frame)
    assert any("no armature" in m for m in runtime.status(animated.garment))


def test_bake_then_clear(animated):
    scene = bpy.context.scene
    live = {}
    for frame in (1, 10, 24):
        scene.frame_set(frame)
        live[frame] = animated.key_values()
    assert bpy.ops.kimono.bake(frame_start=1, frame_end=24) == {"FINISHED"}
    garment = animated.garment
    assert not garment.kimono.enabled
    for frame in (1, 10, 24):
        scene.frame_set(frame)
        baked = animated.key_values()
        for name in live[frame]:
            assert baked[name] == pytest.approx(live[frame][name], abs=1e-6)
    assert bpy.ops.kimono.clear_bake() == {"FINISHED"}
    assert garment.kimono.enabled
    from kimono_addon.blender.drive import baking
    assert baking.baked_fcurves(garment) == []


def test_smooth_mode_and_rest_fallback(animated):
    garment = animated.garment
    garment.kimono.mode = "smooth"
    rig = animated.rig
    rig.animation_data.action = None
    rig.pose.bones["RightArm"].rotation_quaternion = world_rotation_to_local(rig, "RightArm", (0, 1, 0), -20)
    bpy.context.view_layer.update()
    values = animated.key_values()
    assert values["ShoulderRight_20"] == pytest.approx(1.0) and values["ShoulderRight_00"] == pytest.approx(0.0)
    garment.kimono.fallback = "rest"
    # arm up: no example near
    rig.pose.bones["RightArm"].rotation_quaternion = world_rotation_to_local(rig, "RightArm", (0, 1, 0), 80)
    bpy.context.view_layer.update()
    assert all(v == 0.0 for k, v in animated.key_values().items() if k.startswith("ShoulderRight"))


def test_go_to_target_pose(animated):
    rig = animated.rig
    rig.animation_data.action = None
    rig.pose.bones["LeftArm"].rotation_mode = "XZY"
    animated.garment.kimono.mode = "smooth"  # exactly 1 at an example's own pose
    assert bpy.ops.kimono.go_to_target_pose(target="ShoulderLeft_40") == {"FINISHED"}
    bpy.context.view_layer.update()
    assert animated.key_values()["ShoulderLeft_40"] == pytest.approx(1.0, abs=1e-5)
    with pytest.raises(RuntimeError, match="no target named"):
        bpy.ops.kimono.go_to_target_pose(target="Nope")


def test_mirror_targets_match_the_other_sides_authored_ones(example):
    """The example garment is symmetric: Right -> Left mirrors reproduce the authored left targets."""

    example.import_targets()
    garment = example.garment
    authored = {t.name: (tuple(t.rotation), scene_data.key_positions(garment.data.shape_keys.key_blocks[t.name]))
                for t in garment.kimono.targets if "Left" in t.joint}
    right = garment.kimono.joints["ShoulderRight"]
    right.power, right.distance, right.twist_weight = 0.5, "swing_twist", 0.125
    assert bpy.ops.kimono.mirror_targets(source="Right") == {"FINISHED"}
    left = garment.kimono.joints["ShoulderLeft"]  # the joint's settings come along
    assert (left.power, left.distance, left.twist_weight) == (0.5, "swing_twist", 0.125)
    for name, (rotation, positions) in authored.items():
        target = garment.kimono.targets[name]
        assert target.source == f"mirror:{name.replace('Left', 'Right')}"
        d = np.dot(rotation, tuple(target.rotation))
        assert abs(d) == pytest.approx(1.0, abs=1e-5), name
        mirrored = scene_data.key_positions(garment.data.shape_keys.key_blocks[name])
        assert np.abs(mirrored - positions).max() < 1e-4, name


def test_mirror_reports_an_asymmetric_mesh(example):
    example.import_targets()
    garment = example.garment
    garment.data.shape_keys.key_blocks["Basis"].data[7].co.x += 0.01
    with pytest.raises(RuntimeError, match="not left-right symmetric: 2 of 1248 vertices have no mirror partner "
                                           "within [0-9.e-]+ \\(largest gap 0.01"):
        bpy.ops.kimono.mirror_targets(source="Right")


def test_mirror_with_a_tolerance_carries_the_corrective_not_the_asymmetry(example):
    """A garment symmetric only to within a tolerance (one vertex moved 1 cm, as a draped
    kimono's fronts are): the mirrored target is this side's basis plus the mirrored offset."""
    example.import_targets()
    garment = example.garment
    key = garment.data.shape_keys
    basis = scene_data.key_positions(key.reference_key)
    partner, _ = mirror_correspondence(basis, 1e-6)
    moved = int(np.flatnonzero(basis[:, 0] > 0.1)[0])  # a vertex on the left (+X) side
    for name in ["Basis"] + [t.name for t in garment.kimono.targets if "Left" in t.joint]:
        key.key_blocks[name].data[moved].co.x += 0.01  # moved in the basis and every left shape
    assert bpy.ops.kimono.mirror_targets(source="Left", tolerance=0.02) == {"FINISHED"}
    basis = scene_data.key_positions(key.reference_key)
    for target in [t for t in garment.kimono.targets if "Right" in t.joint and t.source.startswith("mirror:")]:
        left = scene_data.key_positions(key.key_blocks[target.source.removeprefix("mirror:")])
        right = scene_data.key_positions(key.key_blocks[target.name])
        expected = basis + ((left - basis) * np.array([-1.0, 1.0, 1.0]))[partner]
        assert np.abs(right - expected).max() < 1e-6, target.name
        # The moved vertex's partner keeps its own basis position plus the mirrored offset.
        assert abs(right[partner[moved], 0] - (basis[partner[moved], 0] - (left - basis)[moved, 0])) < 1e-6


def _carrier_drivers(garment):
    data = garment.data.shape_keys.animation_data
    return [] if data is None else [f for f in data.drivers if key_relay._reads(f, garment)]


def test_ratios_reach_the_keys_through_plain_drivers(animated):
    _check_frames(animated, [4, 9])
    bpy.context.scene.frame_set(10)
    garment = animated.garment
    carriers = _carrier_drivers(garment)
    assert len(carriers) == len(garment.kimono.targets)
    assert all(f.driver.is_simple_expression and f.driver.is_valid for f in carriers)
    # Off: the drivers go, the keys keep the values they had.
    values = animated.key_values()
    garment.kimono.enabled = False
    assert _carrier_drivers(garment) == [] and key_relay.PROPERTY not in garment.keys()
    assert animated.key_values() == values


@pytest.mark.parametrize("how", ["removed", "muted"])
def test_drivers_removed_or_muted_by_hand_are_noticed(animated, how):
    bpy.context.scene.frame_set(4)
    garment = animated.garment
    for fcurve in _carrier_drivers(garment):
        if how == "removed":
            garment.data.shape_keys.animation_data.drivers.remove(fcurve)
        else:
            fcurve.mute = True
    with _post_handler_writes() as post_writes:
        bpy.context.scene.frame_set(5)  # the post handler sees the keys stay behind and writes them
        bpy.context.scene.frame_set(6)
    carriers = _carrier_drivers(garment)
    assert post_writes[0] == 1 and len(carriers) == len(garment.kimono.targets)
    assert not any(f.mute for f in carriers) and not any(post_writes[1:])
    _check_frames(animated, [9, 12])


def test_a_key_with_its_own_driver_is_written_from_python(animated):
    garment = animated.garment
    garment.kimono.enabled = False
    own = garment.data.shape_keys.key_blocks["ShoulderRight_40"].driver_add("value")
    own.driver.type = "SCRIPTED"
    own.driver.expression = "0.0"
    garment.kimono.enabled = True
    bpy.context.scene.frame_set(3)
    assert any("already has a driver" in m for m in runtime.status(garment))
    assert _carrier_drivers(garment) == []
    garment.data.shape_keys.animation_data.drivers.remove(own)
    garment_model.changed(garment)
    _check_frames(animated, [5, 9])


def test_shape_aware_mode_is_exact_at_rest_and_at_each_example(animated):
    garment = animated.garment
    garment.kimono.mode = "fitted"
    for joint in garment.kimono.joints:
        joint.power = 0.5
    _check_frames(animated, [4, 9, 14])
    rig = animated.rig
    rig.animation_data.action = None
    for bone in rig.pose.bones:
        bone.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    # At rest the rest pose is exact: only the 0-degree examples, which sit at it too, share.
    values = animated.key_values()
    assert all(v == 0.0 for name, v in values.items() if name in garment.kimono.targets and not name.endswith("_00"))
    assert all(v == pytest.approx(0.5) for name, v in values.items() if name.endswith("_00"))
    assert bpy.ops.kimono.go_to_target_pose(target="ShoulderLeft_40") == {"FINISHED"}
    bpy.context.view_layer.update()
    assert animated.key_values()["ShoulderLeft_40"] == pytest.approx(1.0, abs=1e-5)
