"""Joint rotations read from an armature: evaluated (exact, after the depsgraph) or predicted
from the action's F-curves (before it, so a frame can be set up in one evaluation)."""
from bpy.utils import escape_identifier

from .. import compat


def channel_rotation(pose_bone):
    """The bone's own rotation channels as a quaternion, whatever its rotation mode."""
    mode = pose_bone.rotation_mode
    if mode == "QUATERNION":
        return tuple(pose_bone.rotation_quaternion)
    if mode == "AXIS_ANGLE":
        from mathutils import Quaternion

        angle, x, y, z = pose_bone.rotation_axis_angle
        return tuple(Quaternion((x, y, z), angle))
    return tuple(pose_bone.rotation_euler.to_quaternion())


def spline_ik_below(armature, bone_name):
    """Does a Spline IK constraint sit on a bone below ``bone_name``? (Checked once per compile:
    ``PoseBone.is_in_ik_chain`` covers IK chains every frame, but not Spline IK.)"""
    bone = armature.data.bones.get(bone_name)
    if bone is None:
        return False
    bones = armature.pose.bones
    return any(c.type == "SPLINE_IK" and not c.mute
               for child in bone.children_recursive for c in bones[child.name].constraints)


def constrained(pose_bone, spline_below=None):
    """Could a constraint change this bone's local rotation? Its own, or an IK chain from below.

    ``spline_below``: ``spline_ik_below`` for this bone, if known (it walks the bones below)."""
    constraints = pose_bone.constraints
    if constraints and any(not c.mute and c.influence > 0.0 for c in constraints):
        return True
    if pose_bone.is_in_ik_chain:  # computed in C from the IK constraints below, chain lengths included
        return True
    if spline_below is None:
        spline_below = spline_ik_below(pose_bone.id_data, pose_bone.name)
    return spline_below


def local_rotation(armature, bone_name, spline_below=None):
    """Bone-local rotation relative to rest (``wxyz``) of an evaluated armature, constraints included.

    Returns None when the armature has no such bone.
    """
    pose = armature.pose
    pose_bone = pose.bones.get(bone_name) if pose is not None else None
    if pose_bone is None:
        return None
    if not constrained(pose_bone, spline_below):
        # Exactly the animated values: the same numbers the pre-frame prediction reads.
        return channel_rotation(pose_bone)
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
    full influence. Constraints are checked per bone by ``Predictor``."""
    data = armature.animation_data
    if data is None or data.action is None or data.drivers:
        return False
    if data.action_influence < 1.0 or data.action_blend_type != "REPLACE":
        return False
    if data.use_tweak_mode or any(not track.mute for track in data.nla_tracks):
        return False
    return True


class Predictor:
    """One bone's local rotation at any frame from the action's F-curves, before Blender evaluates
    the frame; None when something other than the F-curves (a constraint, an IK chain) could
    change it.

    Finding a channel's F-curve is a linear search over the action's curves, so each channel's
    index is kept, and found again when the number of curves changes or ``forget`` is called.
    A kept index can still be wrong after an edit that leaves the count alone (a curve removed
    and another added, one muted); ``runtime.drive_after_frame`` then sees the evaluated pose
    disagree with the prediction, corrects the frame and calls ``forget``."""

    def __init__(self, bone_name, spline_below=False):
        self.bone = bone_name
        self.spline_below = spline_below
        self.mode = None
        self.forget()

    def forget(self):
        self.indices = ()
        self.count = -1

    def rotation(self, pose_bones, frame, fcurves):
        """``pose_bones``: the original armature's ``pose.bones``; ``fcurves``: its action's
        (``compat.action_fcurves``)."""
        pose_bone = pose_bones.get(self.bone)
        if pose_bone is None or constrained(pose_bone, self.spline_below):
            return None
        mode = pose_bone.rotation_mode
        if mode != self.mode:
            self.mode = mode
            self.prop, self.size = _CHANNELS.get(mode, ("rotation_euler", 3))
            self.path = f'pose.bones["{escape_identifier(self.bone)}"].{self.prop}'
            self.forget()
        if len(fcurves) != self.count:
            self._scan(fcurves)
        current = None
        values = []
        for channel, index in enumerate(self.indices):
            if index < 0:
                current = current or getattr(pose_bone, self.prop)
                values.append(current[channel])
            else:
                values.append(fcurves[index].evaluate(frame))
        if mode == "QUATERNION":
            return tuple(values)
        from mathutils import Euler, Quaternion

        if mode == "AXIS_ANGLE":
            return tuple(Quaternion(values[1:], values[0]))
        return tuple(Euler(values, mode).to_quaternion())

    def _scan(self, fcurves):
        """Each channel's curve index; -1 where the channel has no curve or it is muted (Blender
        then leaves the channel as it is)."""
        found = {curve.array_index: i for i, curve in enumerate(fcurves)
                 if curve.data_path == self.path and not curve.mute}
        self.indices = tuple(found.get(channel, -1) for channel in range(self.size))
        self.count = len(fcurves)


def predicted_rotation(armature, bone_name, frame):
    """``Predictor(bone_name).rotation`` once, for the active action (None without one)."""
    fcurves = compat.action_fcurves(armature.animation_data)
    return None if fcurves is None else Predictor(bone_name, spline_ik_below(armature, bone_name)).rotation(
        armature.pose.bones, frame, fcurves)
