"""Making one armature follow another's motion by bone name, baked to an action."""
import numpy as np

from ..core import quaternion
from ..core.retarget import transfer_rotations
from . import scene_data


def _world_rotations(armature, pose=False):
    world = scene_data.matrix(armature.matrix_world.to_3x3().normalized())
    if pose:
        return {pb.name: world @ scene_data.matrix(pb.matrix.to_3x3().normalized()) for pb in armature.pose.bones}
    return {b.name: world @ scene_data.matrix(b.matrix_local.to_3x3().normalized()) for b in armature.data.bones}


def bake_retarget(scene, source, target, frame_start, frame_end, progress=None):
    """Key the target's bone rotations so that every bone named as in ``source`` turns as it does.

    Returns the names of the bones that follow the source.
    """
    names, parents, _, _ = scene_data.bone_hierarchy(target)
    target_rest_all = _world_rotations(target)
    target_rest = {name: target_rest_all[name] for name in names}
    parent_names = {name: (names[p] if p >= 0 else None) for name, p in zip(names, parents)}
    source_rest = _world_rotations(source)
    shared = sorted(set(source_rest) & set(target_rest))
    if not shared:
        raise ValueError(f"armatures {source.name!r} and {target.name!r} share no bone names")
    target.animation_data_create()
    for pose_bone in target.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"
    frames = range(frame_start, frame_end + 1)
    for done, frame in enumerate(frames):
        scene.frame_set(frame)
        source_pose = _world_rotations(source, pose=True)
        local = transfer_rotations(source_rest, {b: source_pose[b] for b in shared}, target_rest, parent_names)
        for name in shared:
            pose_bone = target.pose.bones[name]
            pose_bone.rotation_quaternion = quaternion.from_matrix(local[name])
            pose_bone.keyframe_insert("rotation_quaternion", frame=frame)
        if progress:
            progress(done + 1, len(frames))
    _make_quaternion_curves_continuous(target, shared)
    return shared


def _make_quaternion_curves_continuous(armature, bones):
    # q and -q are the same rotation, but interpolating between them swings the long way round.
    curves = scene_data.action_fcurves(armature.animation_data)
    for bone in bones:
        path = f'pose.bones["{bone}"].rotation_quaternion'
        channels = [curves.find(path, index=i) for i in range(4)]
        if any(c is None for c in channels):
            continue
        values = np.array([[p.co[1] for p in c.keyframe_points] for c in channels]).T
        flips = np.cumprod(np.where(np.sum(values[1:] * values[:-1], axis=1) < 0, -1.0, 1.0))
        signs = np.concatenate([[1.0], flips])
        for c, column in zip(channels, (values * signs[:, None]).T):
            co = np.empty(len(c.keyframe_points) * 2)
            c.keyframe_points.foreach_get("co", co)
            co[1::2] = column
            c.keyframe_points.foreach_set("co", co)
            c.update()
