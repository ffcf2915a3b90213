"""Small utilities shared by the Blender tests."""
import hashlib
import json

import bpy
import numpy as np

from kimono_lab.bench import count_writes
from kimono_lab.example_garment import evaluated_positions  # noqa: F401  (shared with the example's builder)


def scene_fingerprint(garment):
    """Everything an import may touch on the garment, as one hash: keys, coordinates, groups, settings."""
    digest = hashlib.sha256()
    key = garment.data.shape_keys
    if key is not None:
        for block in key.key_blocks:
            co = np.empty(len(block.data) * 3, dtype=np.float32)
            block.data.foreach_get("co", co)
            digest.update(f"{block.name}|{block.value}|{block.vertex_group}".encode())
            digest.update(co.tobytes())
    for group in garment.vertex_groups:
        digest.update(group.name.encode())
        digest.update(np.array([group.weight(i) if any(g.group == group.index for g in v.groups) else -1.0
                                for i, v in enumerate(garment.data.vertices)]).tobytes())
    settings = garment.kimono
    digest.update(json.dumps({
        "enabled": settings.enabled, "armature": settings.armature.name if settings.armature else None,
        "mode": settings.mode, "fallback": settings.fallback,
        "joints": [(j.name, j.bone, j.threshold, j.region) for j in settings.joints],
        "targets": [(t.name, t.joint, tuple(t.rotation)) for t in settings.targets],
    }, sort_keys=True).encode())
    digest.update(str(sorted(o.name for o in bpy.data.objects)).encode())
    return digest.hexdigest()


def set_local_rotation(rig, bone, quaternion):
    rig.pose.bones[bone].rotation_quaternion = quaternion


def animate(rig, bone, keys):
    """Keyframe ``bone``'s quaternion at each (frame, quaternion)."""
    pose_bone = rig.pose.bones[bone]
    for frame, q in keys:
        pose_bone.rotation_quaternion = q
        pose_bone.keyframe_insert("rotation_quaternion", frame=frame)


def set_world_rotation(rig, pose_bone, rotation):
    """Turn a pose bone to a world-space 3x3 ``rotation``, its head staying where it is, and
    update so that its children see the new pose."""
    m = (rig.matrix_world.to_3x3().normalized().inverted() @ rotation).to_4x4()
    m.translation = pose_bone.matrix.translation
    pose_bone.matrix = m
    bpy.context.view_layer.update()


# The handler's key-value writes, counted as the benchmark counts them (each write makes Blender
# evaluate the garment again).
_writes = count_writes()


def key_writes():
    """How many times the handler has written key values so far in this test session."""
    return _writes[0]
