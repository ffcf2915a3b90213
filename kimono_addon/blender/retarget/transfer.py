"""Making the kimono's armature follow another armature (or a Kinect recording) through a bone
map, corrected for the difference of rest poses and bone rolls (``core.retarget``): baked to an
action, the elbows kept on the kimono rig's hinge, or kept live with Copy Rotation constraints
(which hold a constant correction per bone, so they cannot keep the hinge)."""
import numpy as np
from bpy.utils import escape_identifier

from ...core import bone_map_io, kinect_table, presets
from ...core import retarget as rt
from .. import compat, scene_data
from .. import garment as garment_model

CONSTRAINT_NAME = "Kimono Retarget"


def world_rest(armature):
    """Bone -> world rest frame (3x3, scale removed)."""
    world = _rotation(armature.matrix_world)
    return {b.name: rt.orthonormal(world @ _rotation(b.matrix_local)) for b in armature.data.bones}


def world_pose(armature, bones):
    """Bone -> world posed frame (3x3) of the evaluated pose, for ``bones``."""
    world = _rotation(armature.matrix_world)
    return {name: world @ _rotation(armature.pose.bones[name].matrix) for name in bones}


def _rotation(m):
    m = np.array(m, dtype=float)[:3, :3]
    return m / np.maximum(np.linalg.norm(m, axis=0, keepdims=True), 1e-12)


def stored_map(target):
    """The bone map kept on the kimono armature (source bone -> target bone), or {}."""
    settings = getattr(target, "kimono_retarget", None)
    if settings is None:
        return {}
    return {pair.source: pair.target for pair in settings.bone_map if pair.source and pair.target}


def skeleton(armature):
    """What the presets decide a skeleton's convention from: its bone names, each bone's parent
    (or None) and rest head in the world (Z up)."""
    world = np.array(armature.matrix_world, dtype=float)
    bones = armature.data.bones
    names = [b.name for b in bones]
    parents = {b.name: (b.parent.name if b.parent else None) for b in bones}
    heads = {b.name: (world @ np.append(np.array(b.head_local, dtype=float), 1.0))[:3] for b in bones}
    return names, parents, heads


def detect(armature):
    """The convention of ``armature``'s skeleton (``presets.detect``): by names checked against
    the hierarchy, or the arms found from the hierarchy when no preset fits."""
    names, parents, heads = skeleton(armature)
    return presets.detect(names, parents=parents, heads=heads)


def detect_map(source, target):
    """Source bone -> target bone from the skeletons' presets; ValueError naming missing bones."""
    (source_names, source_parents, source_heads), (target_names, target_parents, target_heads) = (
        skeleton(source), skeleton(target))
    return presets.bone_map(source_names, target_names, source_parents=source_parents, target_parents=target_parents,
                            source_heads=source_heads, target_heads=target_heads)


def check_map(mapping, source, target, garments, where="bone map"):
    """``core.bone_map_io.check`` of a map between ``source`` and ``target``: the bones it must
    drive are those the joints of the ``garments`` ``target`` drives read."""
    driving = [j.bone for g in garments if garment_model.is_garment(g) and garment_model.armature_of(g) == target
               for j in garment_model.joints_of(g)]
    bone_map_io.check(mapping, source.data.bones, target.data.bones, driving, where)


def store_map(target, mapping, source_preset="", target_preset=""):
    settings = target.kimono_retarget
    settings.bone_map.clear()
    for source_bone, target_bone in mapping.items():
        pair = settings.bone_map.add()
        pair.source, pair.target = source_bone, target_bone
    settings.source_preset, settings.target_preset = source_preset, target_preset


def map_for(source, target):
    """The stored map if there is one, checked against both armatures; else detected."""
    mapping = stored_map(target)
    if not mapping:
        mapping, _, _ = detect_map(source, target)
    missing = [b for b in mapping if b not in source.data.bones] + [b for b in mapping.values() if b not in target.data.bones]
    if missing:
        raise ValueError("bone map names bones that are not there: " + ", ".join(missing))
    if not mapping:
        raise ValueError(f"armatures {source.name!r} and {target.name!r}: the bone map is empty")
    return mapping


def facing(armature):
    """The character's forward in the world: ``presets.facing`` in the armature's own space
    (from the feet's toes, else the armature's -Y), turned with the object."""
    bones = armature.data.bones
    parents = {b.name: (b.parent.name if b.parent else None) for b in bones}
    heads = {b.name: np.array(b.head_local, dtype=float) for b in bones}
    forward = _rotation(armature.matrix_world) @ presets.facing([b.name for b in bones], parents, heads)
    return forward / max(float(np.linalg.norm(forward)), 1e-12)


def elbow_hinges(target, followed):
    """Forearm -> upper arm of the target's elbows (``presets.detect``: a preset's roles or the
    arms found from the hierarchy) whose two bones are both among ``followed``; {} for a
    skeleton whose arms are not found."""
    found = detect(target)
    if not found.preset:
        return {}
    followed = set(followed)
    pairs = ((found.bones.get(f"Elbow{side}"), found.bones.get(f"Shoulder{side}")) for side in presets.SIDES)
    return {fore: upper for fore, upper in pairs if fore in followed and upper in followed}


def _hierarchy(target):
    names, parents, _, _ = scene_data.bone_hierarchy(target)
    return names, {name: (names[p] if p >= 0 else None) for name, p in zip(names, parents)}


def sample_source(scene, source, bones, frames, progress=None):
    """Bone -> (frames, 3, 3) world frames of the source, one ``frame_set`` per frame.

    A frame where a bone's pose is not finite (broken tracking in the source) holds the bone's
    last good frame (its first good one before it): it is not passed on."""
    out = {b: np.empty((len(frames), 3, 3)) for b in bones}
    for i, frame in enumerate(frames):
        scene.frame_set(frame)
        for bone, m in world_pose(source, bones).items():
            out[bone][i] = m
        if progress:
            progress(i + 1, len(frames))
    for bone, matrices in out.items():
        flat = matrices.reshape(len(frames), 9)
        if not np.all(np.isfinite(flat)):
            try:
                held, _ = kinect_table.hold(flat)
            except kinect_table.KinectTableError:
                raise ValueError(f"source bone {bone!r} has no finite pose on any frame") from None
            out[bone] = held.reshape(-1, 3, 3)
    return out


def bake_retarget(scene, source, target, frame_start, frame_end, progress=None, bone_map=None, keep_hinge=True):
    """Key the target's bones so that each mapped bone follows its source bone's world pose,
    the elbows on the target's hinge (``core.retarget.keep_hinges``) unless ``keep_hinge`` is
    False (each bone's twist from the rest correction alone, as live constraints give).

    Returns the target bones that follow the source.
    """
    mapping = bone_map or map_for(source, target)
    remove_live(target)
    names, parents = _hierarchy(target)
    target_rest = world_rest(target)
    frames = list(range(frame_start, frame_end + 1))
    source_frames = sample_source(scene, source, list(mapping), frames, progress)
    hinges = elbow_hinges(target, mapping.values()) if keep_hinge else None
    local = rt.retarget(world_rest(source), source_frames, {n: target_rest[n] for n in names}, parents, mapping,
                        hinges=hinges, forward=facing(target))
    followed = [mapping[s] for s in mapping]
    key_rotations(target, {b: local[b] for b in followed}, frames, reset_others=True)
    scene.frame_set(frame_start)
    return followed


def bake_directions(scene, target, directions, frame_start, progress=None, frames=None, rest_index=0, keep_hinge=True):
    """Key the target's bones to point along per-frame world ``directions`` (target bone ->
    (frames, 3)), each swung from its rest without twist (a source with joint positions only).

    ``frames`` (target bone -> (frames, 3, 3) world frames, e.g. from Kinect orientations) adds
    the twist: those bones follow the frames through the rest correction, the frame at
    ``rest_index`` standing for the source's rest (only the twist depends on that choice: the
    directions are followed exactly whatever it is). Then, unless ``keep_hinge`` is False, the
    elbows are kept on the target's hinge, as ``bake_retarget`` does."""
    remove_live(target)
    names, parents = _hierarchy(target)
    target_rest = world_rest(target)
    posed = {b: rt.swing_onto(target_rest[b], d) for b, d in directions.items()}
    for bone, source in (frames or {}).items():
        correction = rt.rest_corrections(source[rest_index], target_rest[bone])
        posed[bone] = source @ correction
    rests = {n: target_rest[n] for n in names}
    if keep_hinge:
        posed = rt.keep_hinges(posed, rests, parents, elbow_hinges(target, posed), facing(target))
    local = rt.local_rotations(rests, parents, posed)
    count = len(next(iter(posed.values())))
    frame_numbers = list(range(frame_start, frame_start + count))
    key_rotations(target, {b: local[b] for b in posed}, frame_numbers, reset_others=True)
    scene.frame_set(frame_start)
    return list(posed)


def key_rotations(armature, local, frames, reset_others=False):
    """Write ``local`` (bone -> (frames, 3, 3)) as quaternion keys into a new action."""
    import bpy

    data = armature.animation_data_create()
    name = f"{armature.name}_retarget"
    previous = bpy.data.actions.get(name)
    if previous is not None:  # retargeting again replaces the last retarget's keys
        if data.action == previous:
            data.action = None
        if previous.users == 0:
            bpy.data.actions.remove(previous)
    action = bpy.data.actions.new(name)
    data.action = action
    for pose_bone in armature.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"
        if reset_others and pose_bone.name not in local:
            pose_bone.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    for bone in local:
        armature.pose.bones[bone].keyframe_insert("rotation_quaternion", frame=frames[0])
    curves = compat.action_fcurves(data)
    frame_numbers = np.asarray(frames, dtype=float)
    for bone, matrices in local.items():
        q = rt.continuous_quaternions(rt.matrices_to_quaternions(matrices))
        if not np.all(np.isfinite(q)):
            raise ValueError(f"retargeting gave a non-finite rotation for bone {bone!r}")
        path = f'pose.bones["{escape_identifier(bone)}"].rotation_quaternion'
        for index in range(4):
            curve = curves.find(path, index=index)
            points = curve.keyframe_points
            if len(points) < len(frames):
                points.add(len(frames) - len(points))
            co = np.empty(2 * len(frames))
            co[0::2], co[1::2] = frame_numbers, q[:, index]
            points.foreach_set("co", co)
            curve.update()
    return action


def constrain_live(source, target, bone_map=None):
    """Make the mapped target bones follow the source live, with one Copy Rotation constraint
    per bone: *before original*, owner and target both in the space of the bone's parent (or of
    the armature object for a root bone). With ``X`` that space's world frame, the constraint
    gives ``world = T X^-1 world_before = T Orest L`` (``T`` the source bone's world frame,
    ``Orest`` the bone's rest relative to ``X``, ``L`` its rotation channels), so the channels
    hold the constant ``L = Orest^-1 C`` and the bone's world frame is ``T C`` as when baked.

    The target's action is unassigned (its keys would override ``L``). Returns the bones."""
    mapping = bone_map or map_for(source, target)
    remove_live(target)
    if target.animation_data is not None:
        target.animation_data.action = None
    source_rest, target_rest = world_rest(source), world_rest(target)
    object_rotation = _rotation(target.matrix_world)
    for source_bone, target_bone in mapping.items():
        pose_bone = target.pose.bones[target_bone]
        parent = pose_bone.parent
        space_rest = target_rest[parent.name] if parent is not None else object_rotation
        correction = rt.rest_corrections(source_rest[source_bone], target_rest[target_bone])
        channels = target_rest[target_bone].T @ space_rest @ correction  # Orest^-1 C
        pose_bone.rotation_mode = "QUATERNION"
        pose_bone.rotation_quaternion = tuple(rt.matrices_to_quaternions(rt.orthonormal(channels)))
        constraint = pose_bone.constraints.new("COPY_ROTATION")
        constraint.name = CONSTRAINT_NAME
        constraint.target = source
        constraint.subtarget = source_bone
        constraint.mix_mode = "BEFORE"
        constraint.target_space = constraint.owner_space = "CUSTOM"
        constraint.space_object = target
        constraint.space_subtarget = parent.name if parent is not None else ""
    target.kimono_retarget.source = source
    target.kimono_retarget.live = True
    return list(mapping.values())


def remove_live(target):
    """Remove the live constraints and put the bones they held back at rest."""
    for pose_bone in target.pose.bones:
        for constraint in [c for c in pose_bone.constraints if c.name.startswith(CONSTRAINT_NAME)]:
            pose_bone.constraints.remove(constraint)
            pose_bone.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    settings = getattr(target, "kimono_retarget", None)
    if settings is not None:
        settings.live = False
