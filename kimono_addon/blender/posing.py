"""An armature posed by the add-on for a while (a simulation of an example) and put back exactly
as it was after, whatever happens."""
from contextlib import contextmanager

from . import compat


@contextmanager
def rest_pose(armature):
    """``armature`` without its action, every bone at rest in quaternion mode, for the body to
    pose; its bones by name. On leaving, its action and each bone's rotation mode and channels
    are as they were."""
    saved_action = compat.action_and_slot(armature.animation_data)
    saved = {b.name: (b.rotation_mode, tuple(b.location), tuple(b.rotation_quaternion), tuple(b.rotation_euler),
                      tuple(b.rotation_axis_angle), tuple(b.scale)) for b in armature.pose.bones}
    try:
        compat.set_action_and_slot(armature.animation_data, (None, None))
        for bone in armature.pose.bones:
            bone.rotation_mode = "QUATERNION"
            bone.location, bone.rotation_quaternion, bone.scale = (0, 0, 0), (1, 0, 0, 0), (1, 1, 1)
        yield {b.name: b for b in armature.pose.bones}
    finally:
        for bone in armature.pose.bones:
            mode, location, quaternion, euler, axis_angle, scale = saved[bone.name]
            bone.rotation_mode = mode
            bone.location, bone.rotation_quaternion, bone.rotation_euler = location, quaternion, euler
            bone.rotation_axis_angle, bone.scale = axis_angle, scale
        compat.set_action_and_slot(armature.animation_data, saved_action)
