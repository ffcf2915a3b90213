"""The automatic-threshold operator and the CLI's build --auto-thresholds."""
import json
import os
import subprocess
import sys

import bpy
import pytest

from kimono_addon.blender import fidelity_ops, runtime
from kimono_addon.core import fidelity

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
KIMONO = os.path.join(REPO, "assets", "kimono")
CLI = os.path.join(REPO, "scripts", "kimono_cli.py")


def test_operator_sets_the_thresholds_core_chooses(example):
    example.import_targets()
    garment = example.garment
    database = runtime.database_of(garment)
    deltas, weights = fidelity_ops.key_space(garment, database)
    expected = fidelity.auto_thresholds(database, deltas, weights)
    assert bpy.ops.kimono.auto_thresholds() == {"FINISHED"}
    for joint in garment.kimono.joints:
        assert joint.threshold == pytest.approx(expected[joint.name]["threshold"], rel=1e-6)
    scored = [c for c in expected.values() if c["error_mm"] is not None]
    assert scored and all(c["error_mm"] <= c["current_error_mm"] + 1e-9 for c in scored)
    assert runtime.database_of(garment).joints[0].threshold == garment.kimono.joints[0].threshold


def test_operator_refuses_a_garment_whose_keys_are_gone(example):
    example.import_targets()
    garment = example.garment
    # The operator, as from the UI: Object.shape_key_remove from Python crashes Blender 4.5 and
    # 5.0 at the next update when the Key has drivers with variables (README, Known issues).
    garment.active_shape_key_index = 1
    with bpy.context.temp_override(object=garment, active_object=garment):
        assert bpy.ops.object.shape_key_remove() == {"FINISHED"}
    before = [j.threshold for j in garment.kimono.joints]
    with pytest.raises(RuntimeError, match="shape keys missing"):
        bpy.ops.kimono.auto_thresholds()
    assert [j.threshold for j in garment.kimono.joints] == before


def test_cli_build_with_auto_thresholds(tmp_path):
    out = tmp_path / "kimono.blend"
    done = subprocess.run([sys.executable, CLI, "build", "--garment", "Kimono", "--manifest",
                           os.path.join(KIMONO, "manifest.json"), "--armature", os.path.join(KIMONO, "base.blend"),
                           "--out", str(out), "--auto-thresholds"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    line = next(l for l in done.stdout.splitlines() if l.startswith("automatic thresholds:"))
    assert "ShoulderLeft 0.024 -> " in line and "ElbowRight 0.056 -> " in line
    evaluated = subprocess.run([sys.executable, CLI, "evaluate", str(out), "--frames", "1:1"],
                               capture_output=True, text=True, timeout=120)
    assert evaluated.returncode == 0, evaluated.stderr
    first = next(l for l in evaluated.stdout.splitlines() if l.startswith("{"))
    joints = json.loads(first)["database"]["joints"]
    manifest = json.load(open(os.path.join(KIMONO, "manifest.json")))["joints"]
    assert all(joints[name]["threshold"] != pytest.approx(manifest[name]["threshold"]) for name in manifest)


def _inside_sleeves(garment, body):
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree

    from kimono_addon.blender import scene_data

    depsgraph = bpy.context.evaluated_depsgraph_get()
    tree = BVHTree.FromObject(body, depsgraph)
    mesh = garment.evaluated_get(depsgraph).data
    co = scene_data.vertex_positions(mesh)
    sleeves = scene_data.group_weights(garment, [j.region for j in garment.kimono.joints]).max(axis=1) > 0
    depths = []
    for p in co[sleeves]:
        location, normal, _, distance = tree.find_nearest(Vector(p))
        if (Vector(p) - location).dot(normal) < 0:
            depths.append(distance)
    return len(depths), max(depths, default=0.0)


def test_body_guard_keeps_the_sleeves_outside_the_body(tmp_path):
    import accuracy

    bpy.ops.wm.open_mainfile(filepath=accuracy.build_scene(str(tmp_path)))
    scene = accuracy.Scene()
    garment, body = scene.garment, bpy.data.objects["Body"]
    database = runtime.database_of(garment)
    bones = {"LeftArm": (0.9239, 0.0, 0.0, -0.3827), "RightArm": (0.9239, 0.0, 0.0, 0.3827)}  # 45 deg down
    scene.pose(bones)
    ratios = database.evaluate(accuracy.joint_rotations(database, bones)).ratios
    scene.evaluated({t.name: float(r) for t, r in zip(database.targets, ratios)})
    count, _ = _inside_sleeves(garment, body)
    assert count > 100  # the blend alone leaves sleeve vertices inside the body
    bpy.context.view_layer.objects.active = garment
    assert bpy.ops.kimono.add_body_guard(body="Body", offset=0.003) == {"FINISHED"}
    modifier = garment.modifiers[-1]
    assert modifier.type == "SHRINKWRAP" and modifier.wrap_mode == "OUTSIDE" and modifier.vertex_group == "KimonoBodyGuard"
    assert garment.modifiers[0].type == "ARMATURE"
    bpy.context.view_layer.update()
    count, deepest = _inside_sleeves(garment, body)
    assert deepest < 0.002, (count, deepest)
    with pytest.raises(RuntimeError, match="another object"):
        bpy.ops.kimono.add_body_guard(body="Kimono")


def test_body_guard_refuses_a_missing_body(example):
    example.import_targets()
    with pytest.raises(RuntimeError, match="no object named"):
        bpy.ops.kimono.add_body_guard(body="NoSuchBody")
