"""Joint rotations read from an armature: evaluated (exact, after the depsgraph) or predicted
from the action's F-curves (before it, so a frame can be set up in one evaluation)."""
from . import scene_data



def _channel_rotation(pose_bone):
    """The bone's own rotation channels as a quaternion, whatever its rotation mode."""
    mode = pose_bone.rotation_mode
    if mode == "QUATERNION":
        return tuple(pose_bone.rotation_quaternion)
    if mode == "AXIS_ANGLE":
        from mathutils import Quaternion

        angle, x, y, z = pose_bone.rotation_axis_angle
        return tuple(Quaternion((x, y, z), angle))
    return tuple(pose_bone.rotation_euler.to_quaternion())


def descendant_names(armature, bone_name):
    """Names of every bone below ``bone_name`` (computed once per compile: ``PoseBone.children``
    is a Python property that scans the whole armature, too slow to walk on every frame)."""
    bone = armature.data.bones.get(bone_name)
    return tuple(b.name for b in bone.children_recursive) if bone is not None else ()


def _constrained(pose_bone, descendants=None):
    """Could a constraint change this bone's local rotation? Its own, or an IK chain from below.

    ``descendants``: the names of the bones below it (``descendant_names``), if known."""
    if any(not c.mute and c.influence > 0.0 for c in pose_bone.constraints):
        return True
    if descendants is not None:
        bones = pose_bone.id_data.pose.bones
        for name in descendants:
            child = bones.get(name)
            if child is not None and child.constraints and any(
                    c.type in {"IK", "SPLINE_IK"} and not c.mute for c in child.constraints):
                return True
        return False
    stack = list(pose_bone.children)
    while stack:
        child = stack.pop()
        if any(c.type in {"IK", "SPLINE_IK"} and not c.mute for c in child.constraints):
            return True
        stack.extend(child.children)
    return False


def local_rotation(armature, bone_name, descendants=None):
    """Bone-local rotation relative to rest (``wxyz``) of an evaluated armature, constraints included.

    Returns None when the armature has no such bone.
    """
    pose = armature.pose
    pose_bone = pose.bones.get(bone_name) if pose is not None else None
    if pose_bone is None:
        return None
    if not _constrained(pose_bone, descendants):
        # Exactly the animated values: the same numbers the pre-frame prediction reads.
        return _channel_rotation(pose_bone)
    local = armature.convert_space(
        pose_bone=pose_bone, matrix=pose_bone.matrix, from_space="POSE", to_space="LOCAL"
    )
    return tuple(local.to_quaternion())


_CHANNELS = {
    "QUATERNION": ("rotation_quaternion", 4),
    "AXIS_ANGLE": ("rotation_axis_angle", 4),
}


def predictable(armature):
    """True when the pose at any frame follows from the active action alone: no NLA, no drivers,
    full influence. Constraints are checked per bone in ``predicted_rotation``."""
    data = armature.animation_data
    if data is None or data.action is None or data.drivers:
        return False
    if data.action_influence < 1.0 or data.action_blend_type != "REPLACE":
        return False
    if data.use_tweak_mode or any(not track.mute for track in data.nla_tracks):
        return False
    return True


def predicted_rotation(armature, bone_name, frame, descendants=None, fcurves=None):
    """The bone's local rotation at ``frame`` from the action's F-curves, or None when something
    other than the F-curves (a constraint, an IK chain) could change it. ``descendants`` and
    ``fcurves`` (``scene_data.action_fcurves``) may be given to save looking them up."""
    pose_bone = armature.pose.bones.get(bone_name)
    if pose_bone is None or _constrained(pose_bone, descendants):
        return None
    if fcurves is None:
        fcurves = scene_data.action_fcurves(armature.animation_data)
        if fcurves is None:
            return None
    mode = pose_bone.rotation_mode
    prop, size = _CHANNELS.get(mode, ("rotation_euler", 3))
    path = f'pose.bones["{_escape(bone_name)}"].{prop}'
    current = None
    values = []
    for index in range(size):
        curve = fcurves.find(path, index=index)
        if curve is None or curve.mute:
            current = current or getattr(pose_bone, prop)
            values.append(current[index])
        else:
            values.append(curve.evaluate(frame))
    if mode == "QUATERNION":
        return tuple(values)
    from mathutils import Euler, Quaternion

    if mode == "AXIS_ANGLE":
        return tuple(Quaternion(values[1:], values[0]))
    return tuple(Euler(values, mode).to_quaternion())


def _escape(name):
    return name.replace("\\", "\\\\").replace('"', '\\"')
