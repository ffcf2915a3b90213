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


def _constrained(pose_bone):
    """Could a constraint change this bone's local rotation? Its own, or an IK chain from below."""
    if any(not c.mute and c.influence > 0.0 for c in pose_bone.constraints):
        return True
    stack = list(pose_bone.children)
    while stack:
        child = stack.pop()
        if any(c.type in {"IK", "SPLINE_IK"} and not c.mute for c in child.constraints):
            return True
        stack.extend(child.children)
    return False


def local_rotation(armature, bone_name):
    """Bone-local rotation relative to rest (``wxyz``) of an evaluated armature, constraints included.

    Returns None when the armature has no such bone.
    """
    pose = armature.pose
    pose_bone = pose.bones.get(bone_name) if pose is not None else None
    if pose_bone is None:
        return None
    if not _constrained(pose_bone):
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


def predicted_rotation(armature, bone_name, frame):
    """The bone's local rotation at ``frame`` from the action's F-curves, or None when something
    other than the F-curves (a constraint, an IK chain) could change it."""
    pose_bone = armature.pose.bones.get(bone_name)
    if pose_bone is None or _constrained(pose_bone):
        return None
    fcurves = scene_data.action_fcurves(armature.animation_data)
    if fcurves is None:
        return None
    mode = pose_bone.rotation_mode
    prop, size = _CHANNELS.get(mode, ("rotation_euler", 3))
    path = f'pose.bones["{_escape(bone_name)}"].{prop}'
    current = getattr(pose_bone, prop)
    values = []
    for index in range(size):
        curve = fcurves.find(path, index=index)
        values.append(current[index] if curve is None or curve.mute else curve.evaluate(frame))
    if mode == "QUATERNION":
        return tuple(values)
    from mathutils import Euler, Quaternion

    if mode == "AXIS_ANGLE":
        return tuple(Quaternion(values[1:], values[0]))
    return tuple(Euler(values, mode).to_quaternion())


def _escape(name):
    return name.replace("\\", "\\\\").replace('"', '\\"')
