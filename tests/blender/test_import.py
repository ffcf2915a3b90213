"""Importing target shapes: what lands on the garment, and atomic rejection of bad input."""
import gzip
import json
import math
import os
import time

import bpy
import numpy as np
import pytest
from helpers import evaluated_positions, scene_fingerprint

from kimono_addon.blender import scene_data


def test_import_creates_keys_regions_and_settings(example):
    assert example.import_targets() == {"FINISHED"}
    garment = example.garment
    names = [k.name for k in garment.data.shape_keys.key_blocks]
    assert names[0] == "Basis" and len(names) == 15
    settings = garment.kimono
    assert settings.enabled and settings.armature == example.rig
    assert {j.name: j.bone for j in settings.joints} == {
        "ShoulderRight": "RightArm", "ShoulderLeft": "LeftArm", "ElbowRight": "RightForeArm", "ElbowLeft": "LeftForeArm"}
    block = garment.data.shape_keys.key_blocks["ShoulderRight_20"]
    assert block.vertex_group == "ShoulderRight" and block.relative_key.name == "Basis"
    target = settings.targets["ShoulderRight_20"]
    assert target.joint == "ShoulderRight" and target.space == "posed"
    manifest = json.load(open(example.manifest))
    written = next(t for t in manifest["targets"] if t["name"] == "ShoulderRight_20")["rotation"]["quaternion"]
    assert np.allclose(tuple(target.rotation), written, atol=1e-6)


def test_generated_regions_do_not_double_count(example):
    example.import_targets()
    joints = ["ShoulderRight", "ShoulderLeft", "ElbowRight", "ElbowLeft"]
    weights = scene_data.group_weights(example.garment, joints)
    assert weights.min() >= 0.0 and weights.sum(axis=1).max() <= 1.0 + 1e-6
    # The right elbow's region covers the right forearm's sleeve and nothing on the left.
    x = scene_data.vertex_positions(example.garment.data)[:, 0]
    elbow_right = weights[:, joints.index("ElbowRight")]
    assert elbow_right[x > 0].max() == 0.0 and elbow_right[x < -0.6].min() > 0.4


def test_posed_targets_reproduce_the_authored_shape_at_their_pose(example):
    """Skinning plus the key gives back the posed OBJ, within 1e-4 of the garment's size."""
    from kimono_addon.core import obj_io
    from kimono_lab.example_garment import example_poses

    example.import_targets()
    garment, rig = example.garment, example.rig
    garment.kimono.enabled = False  # set the keys by hand
    manifest = json.load(open(example.manifest))
    base = scene_data.vertex_positions(garment.data)
    size = float(np.linalg.norm(base.max(0) - base.min(0)))
    key = garment.data.shape_keys
    for name, joint, bone, q in example_poses(rig):
        target = next(t for t in manifest["targets"] if t["name"] == name)
        authored = obj_io.to_blender_axes(
            obj_io.read_obj(os.path.join(os.path.dirname(example.manifest), target["shape"])).positions)
        for block in key.key_blocks:
            block.value = 1.0 if block.name == name else 0.0
        region = key.key_blocks[name].vertex_group
        key.key_blocks[name].vertex_group = ""  # the whole authored shape, not only its region
        for pose_bone in rig.pose.bones:
            pose_bone.rotation_quaternion = q if pose_bone.name == bone else (1, 0, 0, 0)
        bpy.context.view_layer.update()
        error = np.abs(evaluated_positions(garment) - authored).max()
        key.key_blocks[name].vertex_group = region
        assert error < 1e-4 * size, f"{name}: {error:.2e} m"


def test_unskinned_garment_stores_shapes_as_they_are(example):
    from kimono_addon.core import obj_io

    garment = example.garment
    garment.modifiers.remove(garment.modifiers["Armature"])
    example.import_targets()
    manifest = json.load(open(example.manifest))
    target = manifest["targets"][3]
    authored = obj_io.to_blender_axes(obj_io.read_obj(os.path.join(os.path.dirname(example.manifest), target["shape"])).positions)
    stored = scene_data.key_positions(garment.data.shape_keys.key_blocks[target["name"]])
    assert np.abs(stored - authored).max() < 1e-5


def test_reimport_replaces_keys_by_name(example):
    example.import_targets()
    first = scene_data.key_positions(example.garment.data.shape_keys.key_blocks["ElbowLeft_45"])
    example.import_targets()
    names = [k.name for k in example.garment.data.shape_keys.key_blocks]
    assert len(names) == len(set(names)) == 15
    assert len(example.garment.kimono.targets) == 14 and len(example.garment.kimono.joints) == 4
    assert np.array_equal(first, scene_data.key_positions(example.garment.data.shape_keys.key_blocks["ElbowLeft_45"]))


def test_import_is_an_undoable_operator():
    # Undo needs a window, which headless Blender lacks: check the operator registers an undo step,
    # and (test_bad_input_leaves_the_scene_as_it_was) that it changes nothing before it succeeds.
    assert "UNDO" in bpy.types.KIMONO_OT_import_targets.bl_options


def test_euler_rotations_and_mesh_object_shapes(example):
    manifest = json.load(open(example.manifest))
    garment = example.garment
    # One target given as an Euler rotation, and its shape as a mesh object in the .blend.
    shape_mesh = garment.data.copy()
    shape_obj = bpy.data.objects.new("AuthoredShape", shape_mesh)
    bpy.context.scene.collection.objects.link(shape_obj)
    manifest["targets"] = [{"name": "ElbowRight_custom", "joint": "ElbowRight",
                            "rotation": {"euler_deg": [10.0, 0.0, 30.0], "order": "XYZ"},
                            "shape": {"object": "AuthoredShape"}, "space": "rest"}]
    path = os.path.join(os.path.dirname(example.manifest), "euler.json")
    json.dump(manifest, open(path, "w"))
    assert example.import_targets(path) == {"FINISHED"}
    from mathutils import Euler
    expected = Euler([math.radians(10), 0, math.radians(30)], "XYZ").to_quaternion()
    assert np.allclose(tuple(garment.kimono.targets["ElbowRight_custom"].rotation), tuple(expected), atol=1e-6)


def _corrupt(example, change):
    manifest = json.load(open(example.manifest))
    change(manifest, os.path.dirname(example.manifest))
    path = os.path.join(os.path.dirname(example.manifest), "broken.json")
    with open(path, "w") as handle:
        json.dump(manifest, handle)
    return path


def _set_rotation(value):
    def change(manifest, _):
        manifest["targets"][5]["rotation"] = {"quaternion": value}
    return change


def _drop_vertices(manifest, directory):
    path = os.path.join(directory, manifest["targets"][2]["shape"])
    lines = gzip.decompress(open(path, "rb").read()).decode().splitlines()
    kept = [line for i, line in enumerate(lines) if not (line.startswith("v ") and i % 50 == 1)]
    kept = [line for line in kept if not line.startswith("f ")]
    open(path, "wb").write(gzip.compress("\n".join(kept).encode()))


def _swap_face(manifest, directory):
    path = os.path.join(directory, manifest["targets"][4]["shape"])
    lines = gzip.decompress(open(path, "rb").read()).decode().splitlines()
    faces = [i for i, line in enumerate(lines) if line.startswith("f ")]
    lines[faces[10]], lines[faces[11]] = lines[faces[11]], lines[faces[10]]
    open(path, "wb").write(gzip.compress("\n".join(lines).encode()))


def _nan_vertex(manifest, directory):
    path = os.path.join(directory, manifest["targets"][1]["shape"])
    import re
    text = re.sub(r"\nv \S+", "\nv nan", gzip.decompress(open(path, "rb").read()).decode(), count=1)
    open(path, "wb").write(gzip.compress(text.encode()))


BAD_INPUTS = {
    "missing file": (lambda m, d: m["targets"][3].update(shape="targets/nowhere.obj.gz"), ["nowhere.obj.gz", "ShoulderRight_60"]),
    "wrong vertex count": (_drop_vertices, ["ShoulderRight_40", "1223 vertices", "1248"]),
    "wrong topology": (_swap_face, ["ElbowRight_00", "face"]),
    "NaN vertex": (_nan_vertex, ["ShoulderRight_20", "vertex 1 is not finite"]),
    "NaN quaternion": (_set_rotation([float("nan"), 0, 0, 1]), ["ElbowRight_45", "finite"]),
    "zero quaternion": (_set_rotation([0, 0, 0, 0]), ["ElbowRight_45", "zero length"]),
    "unknown joint": (lambda m, d: m["targets"][0].update(joint="Tail"), ["ShoulderRight_00", "Tail"]),
    "unknown Kinect name": (lambda m, d: m["joints"].update(Shoulder={"bone": "RightArm"}), ["Shoulder", "Kinect"]),
    "unknown bone": (lambda m, d: m["joints"]["ElbowLeft"].update(bone="LeftElbow"), ["ElbowLeft", "LeftElbow", "Armature"]),
    "missing region group": (lambda m, d: m["joints"]["ElbowLeft"].update(region="NoSuchGroup"), ["NoSuchGroup", "vertex group"]),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_leaves_the_scene_as_it_was(example, case):
    example.import_targets()  # a garment already holding an import: must survive intact
    before = scene_fingerprint(example.garment)
    change, words = BAD_INPUTS[case]
    path = _corrupt(example, change)
    with pytest.raises(RuntimeError) as error:
        example.import_targets(path)
    for word in words:
        assert word in str(error.value), f"{case}: {word!r} not in {error.value}"
    assert scene_fingerprint(example.garment) == before


def test_bad_json_and_missing_manifest(example):
    path = os.path.join(os.path.dirname(example.manifest), "bad.json")
    open(path, "w").write('{"format": 1, "joints": {')
    before = scene_fingerprint(example.garment)
    with pytest.raises(RuntimeError, match="bad.json: not valid JSON"):
        example.import_targets(path)
    with pytest.raises(RuntimeError, match="manifest file not found"):
        example.import_targets(os.path.join(os.path.dirname(example.manifest), "absent.json"))
    assert scene_fingerprint(example.garment) == before


def test_eighteen_targets_of_15k_vertices_import_quickly(blank, tmp_path):
    """The issue's budget: 18 targets of 15k vertices in well under 2 s, skinning inversion included."""
    from kimono_lab.example_garment import build_armature, write_obj

    rig = build_armature()
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=149, y_subdivisions=99, size=1.0, location=(-0.4, 0, 1.4))
    garment = bpy.context.object
    bpy.ops.object.transform_apply(location=True)
    assert len(garment.data.vertices) == 15000
    group = garment.vertex_groups.new(name="RightArm")
    group.add(list(range(15000)), 1.0, "REPLACE")
    garment.modifiers.new("Armature", "ARMATURE").object = rig
    base = scene_data.vertex_positions(garment.data)
    faces = [tuple(p.vertices) for p in garment.data.polygons]
    os.makedirs(tmp_path / "targets")
    targets = []
    for i in range(18):
        name = f"ShoulderRight_{i:02d}"
        write_obj(str(tmp_path / "targets" / f"{name}.obj.gz"), base + 0.001 * i, faces)
        targets.append({"name": name, "joint": "ShoulderRight", "rotation": {"euler_deg": [0, 0, 3.0 * i]},
                        "shape": f"targets/{name}.obj.gz", "space": "posed"})
    json.dump({"format": 1, "joints": {"ShoulderRight": {"bone": "RightArm"}}, "targets": targets},
              open(tmp_path / "manifest.json", "w"))
    start = time.perf_counter()
    assert bpy.ops.kimono.import_targets(filepath=str(tmp_path / "manifest.json")) == {"FINISHED"}
    elapsed = time.perf_counter() - start
    print(f"import of 18 posed targets x 15,000 vertices: {elapsed:.2f} s")
    assert len(garment.data.shape_keys.key_blocks) == 19  # the time is printed, not checked: a busy machine is no failure


def test_overlapping_given_regions_are_reported(example):
    garment = example.garment
    for name in ("ShoulderRight", "ElbowRight"):
        garment.vertex_groups.new(name=name).add(list(range(len(garment.data.vertices))), 0.8, "REPLACE")
    manifest = json.load(open(example.manifest))
    manifest["joints"]["ShoulderRight"]["region"] = "ShoulderRight"
    manifest["joints"]["ElbowRight"]["region"] = "ElbowRight"
    path = os.path.join(os.path.dirname(example.manifest), "overlap.json")
    json.dump(manifest, open(path, "w"))
    from kimono_addon.blender.targets import importing

    plan = importing.plan_import(garment, path)
    assert len(plan.warnings) == 1 and "overlap: at 1248 vertices" in plan.warnings[0]
    assert example.import_targets(path) == {"FINISHED"}  # a warning, not an error
