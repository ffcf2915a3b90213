"""The one table of ratio cases (tests/ratio_cases.json, written by ``python -m kimono_lab.ratio_cases``)
in Blender: for each database of the table a tiny garment (one bone per joint, one shape key per
example), its rows' input poses keyframed one frame a row; each key's value on that frame is the
row's ratio, on the drivers backend (modes paper and smooth: the only ones it compiles) and on
the handler backend (every mode, so fitted too)."""
import json
import os

import bpy
import numpy as np
import pytest

from kimono_addon.blender import garment as garment_model
from kimono_addon.blender.drive import native_backend, runtime

TABLE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "ratio_cases.json")
with open(TABLE) as _handle:
    ROWS = json.load(_handle)["rows"]
GROUPS = sorted({(r["mode"], r["fallback"], r["distance"]) for r in ROWS})

# The table's rotations and the standard garment's thresholds are single-precision numbers, so
# the bones' keyframes and the garment's settings hold them exactly. The handler then computes
# in double precision and only the key value is rounded to a float: 1e-6 is that rounding with
# room. The drivers hand every intermediate value (each D, the sums, the Shepard weights) on as
# a float, so a ratio carries a few float roundings of those, each relative 6e-8, scaled by how
# steeply the ratio depends on them (a Shepard weight (C - D)^2 / D^2 near a small D): 1e-5.
HANDLER_TOLERANCE = 1e-6
DRIVERS_TOLERANCE = 1e-5


def _databases(group):
    """The group's rows by database (joints and examples), in the table's order."""
    out = {}
    for row in ROWS:
        if (row["mode"], row["fallback"], row["distance"]) == group:
            out.setdefault(json.dumps([row["joints"], row["examples"]]), []).append(row)
    return list(out.values())


def _scene(rows):
    """A garment for the rows' database: a small mesh skinned to one bone per joint by an Armature
    modifier, its settings and targets written as the add-on writes them (``garment``), and each
    row's input keyframed on frame 1, 2, ... (constant interpolation: a frame shows its key)."""
    first = rows[0]
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    data = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    for i, joint in enumerate(first["joints"]):
        bone = data.edit_bones.new(joint["bone"])
        bone.head, bone.tail = (i, 0.0, 0.0), (i, 1.0, 0.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"

    vertices = [(i + dx, 0.5, dz) for i in range(len(first["joints"])) for dx, dz in ((0, 0), (0.2, 0), (0, 0.2))]
    mesh = bpy.data.meshes.new("Garment")
    mesh.from_pydata(vertices, [], [(3 * i, 3 * i + 1, 3 * i + 2) for i in range(len(first["joints"]))])
    mesh.update()
    garment = bpy.data.objects.new("Garment", mesh)
    bpy.context.scene.collection.objects.link(garment)
    for i, joint in enumerate(first["joints"]):
        garment.vertex_groups.new(name=joint["bone"]).add([3 * i, 3 * i + 1, 3 * i + 2], 1.0, "REPLACE")
    garment.modifiers.new("Armature", "ARMATURE").object = rig

    garment_model.configure(garment, armature=rig, mode=first["mode"], fallback=first["fallback"], backend="handler")
    for joint in first["joints"]:
        garment_model.set_joint(garment, joint["name"], joint["bone"], "", threshold=joint["threshold"],
                                power=joint["power"], distance=first["distance"], twist_weight=joint["twist_weight"])
    rest = np.array(vertices, dtype=float)
    garment_model.write_targets(garment, [
        garment_model.TargetShape(e["name"], e["joint"], tuple(e["rotation"]), rest + (0.0, 0.0, 0.01 * (k + 1)))
        for k, e in enumerate(first["examples"])])

    edit = bpy.context.preferences.edit
    interpolation = edit.keyframe_new_interpolation_type
    edit.keyframe_new_interpolation_type = "CONSTANT"
    try:
        for frame, row in enumerate(rows, start=1):
            for joint in row["joints"]:
                pose_bone = rig.pose.bones[joint["bone"]]
                pose_bone.rotation_quaternion = row["rotations"][joint["name"]]
                pose_bone.keyframe_insert("rotation_quaternion", frame=frame)
    finally:
        edit.keyframe_new_interpolation_type = interpolation
    garment_model.configure(garment, enabled=True)
    return rig, garment


def _on_a_float_threshold(row):
    """Whether a distance is within one single-precision step of its joint's threshold (mode
    paper, where the similar set D <= c jumps there). Blender holds a threshold as a float: the
    handler compares the double D with it rounded, so an example exactly at the table's threshold
    may fall outside on the handler (the drivers compare D as a float too and keep it inside)."""
    if row["mode"] != "paper":
        return False
    threshold = {j["name"]: j["threshold"] for j in row["joints"]}
    return any(abs(d - threshold[e["joint"]]) <= threshold[e["joint"]] * 2.0 ** -23
               for d, e in zip(row["distances"], row["examples"]))


def _worst(garment, rows, skip=lambda row: False):
    """The largest difference of a key's value from the table's ratio over the rows' frames (but
    those ``skip`` gives), and where."""
    key = garment.data.shape_keys
    worst = (0.0, "")
    for frame, row in enumerate(rows, start=1):
        if skip(row):
            continue
        bpy.context.scene.frame_set(frame)
        for k, example in enumerate(row["examples"]):
            value = key.key_blocks[example["name"]].value
            difference = abs(value - row["ratios"][k])
            if difference > worst[0]:
                worst = (difference, f"{row['name']}: {example['name']} is {value}, not {row['ratios'][k]}")
    return worst


@pytest.mark.parametrize("group", GROUPS, ids="/".join)
def test_keys_are_the_tables_ratios(blank, group):
    mode = group[0]
    for rows in _databases(group):
        rig, garment = _scene(rows)
        bpy.context.scene.frame_set(len(rows))
        last = rows[-1]
        for joint in last["joints"]:
            read = tuple(rig.pose.bones[joint["bone"]].rotation_quaternion)
            assert read == tuple(last["rotations"][joint["name"]]), "the keyframes do not hold the table's rotations"
        skipped = [row["name"] for row in rows if _on_a_float_threshold(row)]
        assert all("exactly at the threshold" in name for name in skipped), skipped  # that row only
        difference, where = _worst(garment, rows, skip=_on_a_float_threshold)
        assert difference <= HANDLER_TOLERANCE, f"handler backend: {where}"
        if mode == "fitted":  # not compiled into drivers: the handler is the backend of this mode
            continue
        garment_model.configure(garment, backend="drivers")
        assert native_backend.is_compiled(garment), runtime.status(garment)
        difference, where = _worst(garment, rows)
        assert difference <= DRIVERS_TOLERANCE, f"drivers backend: {where}"
