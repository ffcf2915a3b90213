"""The drivers backend: the database compiled into simple-expression drivers gives the handler's
key values on every frame, in both modes, and goes away without a trace."""
import json
import os
import subprocess
import sys

import bpy
import pytest
from helpers import animate, key_writes

from kimono_addon.blender import garment as garment_model
from kimono_addon.blender.drive import key_relay, native_backend, runtime
from kimono_addon.core import quaternion as qn
from kimono_lab.example_garment import world_rotation_to_local

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
KIMONO = os.path.join(REPO_ROOT, "assets", "kimono")
CMU_01_01 = os.path.join(REPO_ROOT, "assets", "mocap", "cmu_01_01.bvh")


def _key_values(garment):
    key = garment.data.shape_keys
    return {t.name: key.key_blocks[t.name].value for t in garment.kimono.targets}


def _values_over(garment, frames):
    scene = bpy.context.scene
    out = []
    for frame in frames:
        scene.frame_set(frame)
        out.append(_key_values(garment))
    return out


def _assert_backends_agree(garment, frames, tolerance=1e-6):
    garment.kimono.backend = "handler"
    handler = _values_over(garment, frames)
    writes = key_writes()
    garment.kimono.backend = "drivers"
    assert native_backend.is_compiled(garment), runtime.status(garment)
    drivers = _values_over(garment, frames)
    assert key_writes() == writes, "the handlers wrote key values on the drivers backend"
    worst = max(abs(h[name] - d[name]) for h, d in zip(handler, drivers) for name in h)
    assert worst <= tolerance, f"largest difference {worst:.3g}"
    # The motion really moves the keys: the comparison is not between constants.
    assert max(abs(a[n] - b[n]) for a, b in zip(handler, handler[1:]) for n in a) > 1e-3
    return worst


def _our_drivers(garment):
    fcurves = []
    for owner in (garment, garment.data.shape_keys):
        if owner is not None and owner.animation_data is not None:
            fcurves.extend(owner.animation_data.drivers)
    return fcurves


@pytest.fixture
def animated(example):
    example.import_targets()
    rig = example.rig
    rig.animation_data_create()
    animate(rig, "RightArm", [(1, world_rotation_to_local(rig, "RightArm", (0, 1, 0), 10)),
                              (30, world_rotation_to_local(rig, "RightArm", (0, 1, 0), -75))])
    animate(rig, "LeftArm", [(1, world_rotation_to_local(rig, "LeftArm", (0, -1, 0), -70)),
                             (30, world_rotation_to_local(rig, "LeftArm", (0, -1, 0), 5))])
    animate(rig, "LeftForeArm", [(1, (1, 0, 0, 0)), (30, world_rotation_to_local(rig, "LeftForeArm", (0, 0, 1), 100))])
    animate(rig, "RightForeArm", [(1, world_rotation_to_local(rig, "RightForeArm", (0, 0, -1), 95)), (30, (1, 0, 0, 0))])
    example.garment.kimono.enabled = True
    return example


@pytest.mark.parametrize("mode", ["paper", "smooth"])
@pytest.mark.parametrize("fallback", ["nearest", "rest"])
def test_drivers_equal_the_handler_on_every_frame(animated, mode, fallback):
    garment = animated.garment
    garment.kimono.mode = mode
    garment.kimono.fallback = fallback
    _assert_backends_agree(garment, range(1, 31))


@pytest.mark.parametrize("mode", ["paper", "smooth"])
def test_drivers_equal_the_handler_with_swing_and_twist(animated, mode):
    garment, rig = animated.garment, animated.rig
    garment.kimono.mode = mode
    # The right arm twists about itself as it swings: the two distances part.
    twisted = qn.multiply(world_rotation_to_local(rig, "RightArm", (0, 1, 0), -75), qn.from_axis_angle((0, 1, 0), 1.1))
    animate(rig, "RightArm", [(1, world_rotation_to_local(rig, "RightArm", (0, 1, 0), 10)), (30, tuple(twisted))])
    whole = _values_over(garment, range(1, 31))
    for joint in garment.kimono.joints:
        joint.distance, joint.twist_weight = "swing_twist", 0.3
    _assert_backends_agree(garment, range(1, 31))
    for fcurve in _our_drivers(garment):
        assert fcurve.driver.is_simple_expression and len(fcurve.driver.expression) <= 255, fcurve.driver.expression
    apart = _values_over(garment, range(1, 31))
    assert max(abs(a[n] - b[n]) for a, b in zip(whole, apart) for n in a) > 1e-3, "the distance setting changed nothing"


def test_every_expression_is_simple_and_short(animated):
    garment = animated.garment
    garment.kimono.backend = "drivers"
    fcurves = _our_drivers(garment)
    # 14 distances and 14 key values at least, plus the per-joint sums.
    assert len(fcurves) >= 28
    for fcurve in fcurves:
        driver = fcurve.driver
        assert driver.type == "SCRIPTED" and driver.is_valid, fcurve.data_path
        assert driver.is_simple_expression, driver.expression
        assert len(driver.expression) <= 255


def test_long_sums_are_cut_into_partial_sums(example):
    """Many examples on one joint need partial sums: 60 shoulder targets, still exact."""
    example.import_targets()
    garment, rig = example.garment, example.rig
    key = garment.data.shape_keys
    source = key.key_blocks["ShoulderRight_20"]
    for i in range(60):
        block = garment.shape_key_add(name=f"Extra_{i}", from_mix=False)
        block.vertex_group = source.vertex_group
        target = garment.kimono.targets.add()
        target.name, target.joint = block.name, "ShoulderRight"
        target.rotation = world_rotation_to_local(rig, "RightArm", (0, 1, 0), -1.5 * i)
    rig.animation_data_create()
    animate(rig, "RightArm", [(1, world_rotation_to_local(rig, "RightArm", (0, 1, 0), 0)),
                              (20, world_rotation_to_local(rig, "RightArm", (0, 1, 0), -95))])
    garment.kimono.enabled = True
    for mode in ("paper", "smooth"):
        garment.kimono.mode = mode
        _assert_backends_agree(garment, range(1, 21))
        assert any("_p1" in f.data_path for f in _our_drivers(garment))


def _key_drivers(garment):
    data = garment.data.shape_keys.animation_data
    return sorted((f.data_path, f.driver.expression) for f in data.drivers) if data is not None else []


def test_removing_the_backend_removes_everything_it_made(animated):
    garment = animated.garment
    bpy.context.scene.frame_set(3)
    # On the handler backend: one plain driver per target key, reading the handler's ratios.
    handler_drivers, before_props = _key_drivers(garment), set(garment.keys()) - {"kimono"}
    assert len(handler_drivers) == len(garment.kimono.targets) and before_props == {key_relay.PROPERTY}
    assert garment.animation_data is None
    garment.kimono.backend = "drivers"
    assert _our_drivers(garment)
    assert any(name.startswith(native_backend.PREFIX) for name in garment.keys())
    assert key_relay.PROPERTY not in garment.keys() and ("r" not in {e for _, e in _key_drivers(garment)})
    garment.kimono.backend = "handler"
    assert set(garment.keys()) <= {"kimono"} and _key_drivers(garment) == [] and garment.animation_data is None
    # The handler drives again, with its own drivers back.
    bpy.context.scene.frame_set(7)
    bpy.context.scene.frame_set(20)
    assert garment_model.is_driven(garment)
    assert _key_drivers(garment) == handler_drivers and set(garment.keys()) - {"kimono"} == before_props


def test_settings_changes_recompile(animated):
    garment = animated.garment
    garment.kimono.backend = "drivers"
    garment.kimono.joints["ShoulderRight"].threshold = 0.02
    bpy.context.scene.frame_set(12)
    threshold = [f for f in garment.keys() if f.startswith(native_backend.PREFIX + "c_")]
    assert any(garment[name] == pytest.approx(0.02) for name in threshold)
    garment.kimono.backend = "handler"
    handler = _values_over(garment, [12, 13])
    garment.kimono.backend = "drivers"
    drivers = _values_over(garment, [12, 13])
    for h, d in zip(handler, drivers):
        for name in h:
            assert d[name] == pytest.approx(h[name], abs=1e-6)
    # Switching driving off removes the drivers; on again compiles them.
    garment.kimono.enabled = False
    bpy.context.scene.frame_set(14)
    assert not native_backend.is_compiled(garment) and not _our_drivers(garment)
    garment.kimono.enabled = True
    bpy.context.scene.frame_set(15)
    assert native_backend.is_compiled(garment)


def test_the_blend_plays_without_the_addon(animated, tmp_path):
    garment = animated.garment
    frames = [3, 9, 17, 26]
    garment.kimono.backend = "drivers"
    expected = _values_over(garment, frames)
    path = str(tmp_path / "drivers.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    script = (
        "import bpy, json, os, sys\n"
        f"bpy.ops.wm.open_mainfile(filepath={path!r})\n"
        "g = bpy.data.objects[" + repr(garment.name) + "]\n"
        "assert not bpy.context.preferences.filepaths.use_scripts_auto_execute\n"
        "key = g.data.shape_keys\n"
        "out = []\n"
        f"for f in {frames!r}:\n"
        "    bpy.context.scene.frame_set(f)\n"
        "    out.append({b.name: b.value for b in key.key_blocks})\n"
        "print('VALUES' + json.dumps(out))\n"
        "sys.stdout.flush()\n"
        "os._exit(0)\n"
    )
    # A fresh process that never imports the add-on; Python scripts stay disabled.
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    line = [line for line in done.stdout.splitlines() if line.startswith("VALUES")]
    assert line, done.stdout + done.stderr
    values = json.loads(line[0][len("VALUES"):])
    assert not bpy.app.driver_namespace.get("kimono")
    for e, v in zip(expected, values):
        for name in e:
            assert v[name] == pytest.approx(e[name], abs=1e-6), name


def test_cmu_01_01_on_the_example_garment(animated):
    """Motion capture (CMU 01_01, retargeted by bone name): every frame the same on both backends."""
    if not os.path.isfile(CMU_01_01):
        pytest.skip("the CMU 01_01 clip (assets/mocap/cmu_01_01.bvh) is not in this checkout")
    from kimono_addon.blender.pipeline import motion

    garment = animated.garment
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 90
    motion.retarget_bvh(CMU_01_01, 0.056, [garment])
    for mode in ("paper", "smooth"):
        garment.kimono.mode = mode
        _assert_backends_agree(garment, range(1, 91))


def test_a_bone_read_another_way_recompiles(animated):
    """A joint bone switched to Euler rotation is read through Blender's local-space quaternion."""
    garment, rig = animated.garment, animated.rig
    garment.kimono.backend = "drivers"
    pose_bone = rig.pose.bones["RightArm"]
    pose_bone.rotation_mode = "XYZ"
    pose_bone.rotation_euler = world_rotation_to_local(rig, "RightArm", (0, 1, 0), -40).to_euler("XYZ")
    bpy.context.view_layer.update()
    paths = [v.targets[0].data_path for f in _our_drivers(garment) for v in f.driver.variables]
    assert not any('"RightArm"].rotation_quaternion' in p for p in paths)
    drivers = _values_over(garment, [6, 14])
    garment.kimono.backend = "handler"
    handler = _values_over(garment, [6, 14])
    for h, d in zip(handler, drivers):
        for name in h:
            assert d[name] == pytest.approx(h[name], abs=1e-6), name
    # At an example's own pose with its two neighbours similar, paper ratios give it 1/(n-1).
    assert drivers[0]["ShoulderRight_40"] == pytest.approx(0.5, abs=1e-4)


def test_bake_and_clear_bake_on_the_drivers_backend(animated):
    garment = animated.garment
    garment.kimono.backend = "drivers"
    live = _values_over(garment, [4, 11, 25])
    assert bpy.ops.kimono.bake(frame_start=1, frame_end=30) == {"FINISHED"}
    bpy.context.scene.frame_set(2)
    assert not _our_drivers(garment) and not native_backend.is_compiled(garment)
    for expected, baked in zip(live, _values_over(garment, [4, 11, 25])):
        for name in expected:
            assert baked[name] == pytest.approx(expected[name], abs=1e-6), name
    assert bpy.ops.kimono.clear_bake() == {"FINISHED"}
    bpy.context.scene.frame_set(3)
    assert native_backend.is_compiled(garment)
    for expected, again in zip(live, _values_over(garment, [4, 11, 25])):
        for name in expected:
            assert again[name] == pytest.approx(expected[name], abs=1e-6), name


def _kimono_scene(tmp_path):
    if not os.path.isfile(os.path.join(KIMONO, "base.blend")):
        pytest.skip("the sample kimono (assets/kimono/base.blend) is not in this checkout")
    if not os.path.isfile(CMU_01_01):
        pytest.skip("the CMU 01_01 clip (assets/mocap/cmu_01_01.bvh) is not in this checkout")
    with open(os.path.join(KIMONO, "manifest.json")) as handle:
        shapes = [t["shape"] for t in json.load(handle)["targets"] if isinstance(t["shape"], str)]
    absent = [s for s in shapes if not os.path.isfile(os.path.join(KIMONO, s))]
    if absent:
        pytest.skip(f"the sample kimono is incomplete in this checkout: {len(absent)} target files absent")
    out = str(tmp_path / "kimono.blend")
    cli = os.path.join(REPO_ROOT, "scripts", "kimono_cli.py")
    done = subprocess.run([sys.executable, cli, "build", "--garment", "Kimono", "--manifest",
                           os.path.join(KIMONO, "manifest.json"), "--armature", os.path.join(KIMONO, "base.blend"),
                           "--out", out], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    return out


def test_sample_kimono_on_cmu_01_01(tmp_path):
    path = _kimono_scene(tmp_path)
    bpy.ops.wm.open_mainfile(filepath=path)
    from kimono_addon.blender.pipeline import motion

    garment = bpy.data.objects["Kimono"]
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 120
    motion.retarget_bvh(CMU_01_01, 0.056, [garment])
    garment.kimono.enabled = True
    for mode in ("paper", "smooth"):
        garment.kimono.mode = mode
        _assert_backends_agree(garment, range(1, 121, 2))
    garment.kimono.backend = "handler"
    assert not _our_drivers(garment)


def test_the_shape_aware_mode_stays_on_the_handler(animated):
    garment = animated.garment
    garment.kimono.mode = "fitted"
    garment.kimono.backend = "drivers"
    assert not _our_drivers(garment)
    assert any("Shape-Aware mode is not compiled into drivers" in m for m in runtime.status(garment))
