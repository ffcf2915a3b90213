"""A small built-in example: a T-posed two-arm armature and a skinned sleeved garment, with
posed target shapes written as OBJ files plus a manifest, as a garment artist would deliver them.

Used by the tests and by ``make demo`` until the full sample kimono is in place.
"""
import json
import math
import os

import bpy
import numpy as np
from mathutils import Quaternion, Vector

SHOULDER_HEIGHT = 1.4
ARM_BONES = {  # name: (head, tail, parent)
    "Hips": ((0.0, 0.0, 0.9), (0.0, 0.0, 1.1), None),
    "Spine": ((0.0, 0.0, 1.1), (0.0, 0.0, SHOULDER_HEIGHT), "Hips"),
    "RightArm": ((-0.18, 0.0, SHOULDER_HEIGHT), (-0.48, 0.0, SHOULDER_HEIGHT), "Spine"),
    "RightForeArm": ((-0.48, 0.0, SHOULDER_HEIGHT), (-0.75, 0.0, SHOULDER_HEIGHT), "RightArm"),
    "LeftArm": ((0.18, 0.0, SHOULDER_HEIGHT), (0.48, 0.0, SHOULDER_HEIGHT), "Spine"),
    "LeftForeArm": ((0.48, 0.0, SHOULDER_HEIGHT), (0.75, 0.0, SHOULDER_HEIGHT), "LeftArm"),
}
JOINT_BONES = {"ShoulderRight": "RightArm", "ShoulderLeft": "LeftArm", "ElbowRight": "RightForeArm", "ElbowLeft": "LeftForeArm"}


def build_armature(name="Armature"):
    data = bpy.data.armatures.new(name)
    rig = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    for bone_name, (head, tail, parent) in ARM_BONES.items():
        bone = data.edit_bones.new(bone_name)
        bone.head, bone.tail, bone.roll = head, tail, 0.0
        if parent:
            bone.parent = data.edit_bones[parent]
            bone.use_connect = Vector(head) == data.edit_bones[parent].tail
    bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"
    return rig


def _sleeve(x_sign, rings=24, segments=16):
    """A wide sleeve tube along the arm with a deep bag (tamoto) hanging below it."""
    xs = np.linspace(0.16, 0.78, rings) * x_sign
    angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    verts = []
    for x in xs:
        depth = 0.10 + 0.22 * min(1.0, abs(x) / 0.5)  # the bag deepens towards the cuff
        for a in angles:
            y, z = 0.09 * math.cos(a), 0.08 * math.sin(a)
            if z < 0:
                z = -depth * (-math.sin(a)) ** 0.7
            verts.append((x, y, SHOULDER_HEIGHT + z))
    faces = [(r * segments + s, r * segments + (s + 1) % segments, (r + 1) * segments + (s + 1) % segments,
              (r + 1) * segments + s) for r in range(rings - 1) for s in range(segments)]
    return np.array(verts), faces


def _body(rings=20, segments=24):
    zs = np.linspace(0.35, SHOULDER_HEIGHT + 0.02, rings)
    angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    verts = [(0.19 * math.cos(a) * (1.0 + 0.25 * (1 - z)), 0.13 * math.sin(a) * (1.0 + 0.2 * (1 - z)), z)
             for z in zs for a in angles]
    faces = [(r * segments + s, r * segments + (s + 1) % segments, (r + 1) * segments + (s + 1) % segments,
              (r + 1) * segments + s) for r in range(rings - 1) for s in range(segments)]
    return np.array(verts), faces


def build_garment(rig, name="Garment", density=1):
    """``density`` multiplies the rings and segments of every part (1: 1,248 vertices; 4: 19,968)."""
    parts = [_body(20 * density, 24 * density), _sleeve(-1.0, 24 * density, 16 * density),
             _sleeve(1.0, 24 * density, 16 * density)]
    verts, faces, offset = [], [], 0
    for v, f in parts:
        verts.append(v)
        faces.extend(tuple(i + offset for i in face) for face in f)
        offset += len(v)
    verts = np.concatenate(verts)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts.tolist(), [], faces)
    mesh.update()
    garment = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(garment)
    _skin(garment, rig, verts, sleeve_vertices=len(parts[1][0]) + len(parts[2][0]))
    return garment


def _skin(garment, rig, verts, sleeve_vertices):
    """Weights by distance along the arm, blended across shoulder and elbow."""
    ax = np.abs(verts[:, 0])
    on_sleeve = np.arange(len(verts)) >= len(verts) - sleeve_vertices
    def ramp(x, a, b):
        return np.clip((x - a) / (b - a), 0.0, 1.0)
    arm = np.where(on_sleeve, ramp(ax, 0.14, 0.26), 0.0)
    fore = np.where(on_sleeve, ramp(ax, 0.42, 0.54), 0.0)
    weights = {"Spine": 1.0 - arm, "Arm": arm - fore, "ForeArm": fore}
    left = verts[:, 0] > 0
    for side, mask in (("Left", left), ("Right", ~left)):
        for part in ("Arm", "ForeArm"):
            group = garment.vertex_groups.new(name=f"{side}{part}")
            w = np.where(mask, weights[part], 0.0)
            for value in np.unique(w[w > 0]):
                group.add(np.flatnonzero(w == value).tolist(), float(value), "REPLACE")
    spine = garment.vertex_groups.new(name="Spine")
    for value in np.unique(weights["Spine"]):
        spine.add(np.flatnonzero(weights["Spine"] == value).tolist(), float(value), "REPLACE")
    modifier = garment.modifiers.new("Armature", "ARMATURE")
    modifier.object = rig


def world_rotation_to_local(rig, bone_name, axis, degrees):
    """Local rotation of a bone whose parent is at rest, turning it by ``degrees`` about a world axis."""
    rest = rig.data.bones[bone_name].matrix_local.to_3x3()
    world = Quaternion(Vector(axis), math.radians(degrees)).to_matrix()
    return (rest.inverted() @ world @ rest).to_quaternion()


def example_poses(rig):
    """The example database: 4 shoulder angles and 3 elbow bends per side (14 targets)."""
    poses = []
    for side, sign in (("Right", 1.0), ("Left", -1.0)):
        for degrees in (0, 20, 40, 60):
            q = world_rotation_to_local(rig, f"{side}Arm", (0.0, sign, 0.0), -degrees)
            poses.append((f"Shoulder{side}_{degrees:02d}", f"Shoulder{side}", f"{side}Arm", q))
        for degrees in (0, 45, 90):
            q = world_rotation_to_local(rig, f"{side}ForeArm", (0.0, 0.0, -sign), degrees)
            poses.append((f"Elbow{side}_{degrees:02d}", f"Elbow{side}", f"{side}ForeArm", q))
    return poses


def posed_positions(garment, rig, pose):
    """The garment's skinned positions with ``pose`` (bone -> quaternion) and every other bone at rest."""
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_quaternion = pose.get(pose_bone.name, Quaternion())
    bpy.context.view_layer.update()
    return evaluated_positions(garment)


def evaluated_positions(obj):
    """The object's evaluated (deformed) vertex positions, (V, 3)."""
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    co = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    evaluated.to_mesh_clear()
    return co.reshape(-1, 3)


def hang(positions, rest, bone_side, amount):
    """A stiff sleeve's hang: the bag swings towards the ground, more towards the cuff."""
    out = positions.copy()
    side = np.sign(rest[:, 0]) == bone_side
    reach = np.clip((np.abs(rest[:, 0]) - 0.2) / 0.55, 0.0, 1.0) * side
    below = np.clip((SHOULDER_HEIGHT - rest[:, 2]) / 0.3, 0.0, 1.0)
    out[:, 2] -= amount * 0.05 * reach * (0.3 + below)
    out[:, 1] += amount * 0.02 * reach * below
    return out


def write_obj(path, positions, faces=None):
    """Y-up OBJ as Blender and Marvelous Designer write it (Blender (x, y, z) -> OBJ (x, z, -y))."""
    obj = np.stack([positions[:, 0], positions[:, 2], -positions[:, 1]], axis=1)
    lines = ["# kimono example target"] + [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in obj]
    if faces is not None:
        lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    data = ("\n".join(lines) + "\n").encode()
    if path.endswith(".gz"):
        import gzip

        data = gzip.compress(data, mtime=0)
    with open(path, "wb") as handle:
        handle.write(data)


def write_example_targets(garment, rig, directory, threshold=0.05, with_faces=True):
    """Write one posed OBJ per example pose and the manifest; returns the manifest's path."""
    os.makedirs(os.path.join(directory, "targets"), exist_ok=True)
    rest = np.array([v.co for v in garment.data.vertices])
    faces = [tuple(p.vertices) for p in garment.data.polygons] if with_faces else None
    targets = []
    for name, joint, bone, q in example_poses(rig):
        side = 1.0 if "Left" in joint else -1.0
        angle = 2.0 * math.degrees(math.acos(min(1.0, abs(q.w))))
        shape = hang(posed_positions(garment, rig, {bone: q}), rest, side, 1.0 + angle / 45.0)
        relative = os.path.join("targets", f"{name}.obj.gz")
        write_obj(os.path.join(directory, relative), shape, faces)
        targets.append({"name": name, "joint": joint, "rotation": {"quaternion": [round(v, 8) for v in q]},
                        "shape": relative, "space": "posed"})
    posed_positions(garment, rig, {})
    manifest = {"format": 1, "obj_up": "Y",
                "joints": {j: {"bone": b, "threshold": threshold} for j, b in JOINT_BONES.items()},
                "targets": targets}
    path = os.path.join(directory, "manifest.json")
    with open(path, "w") as handle:
        json.dump(manifest, handle, indent=1)
    return path


def build_example_scene(density=1):
    rig = build_armature()
    garment = build_garment(rig, density=density)
    return rig, garment


def animate_t_to_a(rig, frame_start=1, frame_end=48, degrees=60.0, elbow_degrees=30.0):
    """Both arms from the T rest pose down towards an A-pose, elbows bending a little on the way."""
    rig.animation_data_create()
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = frame_start, frame_end
    for side, sign in (("Right", 1.0), ("Left", -1.0)):
        arm, fore = rig.pose.bones[f"{side}Arm"], rig.pose.bones[f"{side}ForeArm"]
        for frame, share in ((frame_start, 0.0), (frame_end, 1.0)):
            arm.rotation_quaternion = world_rotation_to_local(rig, f"{side}Arm", (0.0, sign, 0.0), -degrees * share)
            fore.rotation_quaternion = world_rotation_to_local(rig, f"{side}ForeArm", (0.0, 0.0, -sign), elbow_degrees * share)
            arm.keyframe_insert("rotation_quaternion", frame=frame)
            fore.keyframe_insert("rotation_quaternion", frame=frame)
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)


def write_example_delivery(directory):
    """Everything the demo and the CLI tests start from: the rig .blend (armature with a T->A
    action and the skinned garment), the garment as a plain OBJ, and the posed targets + manifest."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    rig, garment = build_example_scene()
    manifest = write_example_targets(garment, rig, directory)
    animate_t_to_a(rig)
    write_obj(os.path.join(directory, "garment_rest.obj"), np.array([v.co for v in garment.data.vertices]),
              [tuple(p.vertices) for p in garment.data.polygons])
    blend = os.path.join(directory, "example_rig.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    return manifest, blend
