"""The tab's target commands as functions: import a manifest's targets, mirror them, go to a
target's pose. What the Import, Mirror and Go to Pose operators and ``build`` call."""
import bpy

from .. import garment as garment_model
from ..drive import runtime
from ..targets import importing, mirroring
from .errors import PipelineError


def import_targets(garment, manifest_path, armature_name=""):
    """Import the manifest's targets onto ``garment`` (``importing``: all checked first, then
    written in one go), driven by the armature ``armature_name`` (default: the garment's own,
    its Armature modifier's, or the scene's only one), and drive it at the pose it has. The plan:
    its ``warnings``, ``shapes`` and ``generated`` regions."""
    armature = bpy.data.objects.get(armature_name) if armature_name else None
    if armature_name and armature is None:
        raise PipelineError(f"no object named {armature_name!r}")
    plan = importing.plan_import(garment, manifest_path, armature)
    importing.apply_import(garment, plan)
    runtime.drive_from_pose(garment, bpy.context.evaluated_depsgraph_get())
    return plan


def describe_import(garment, plan):
    generated = f", generated regions {', '.join(plan.generated)}" if plan.generated else ""
    return f"imported {len(plan.shapes)} targets onto {garment.name!r}{generated}"


def mirror_targets(garment, source="Right", tolerance=None):
    """The other side's targets and regions made from the ``source`` side's (``mirroring``); their names."""
    return mirroring.mirror_targets(garment, source, tolerance)


def go_to_target_pose(garment, name):
    """Pose the armature's joint bone at the target ``name``'s rotation."""
    target = garment_model.targets_of(garment).get(name)
    if target is None:
        raise PipelineError(f"no target named {name!r}")
    joint = garment_model.joints_of(garment).get(target.joint)
    pose_bone = garment_model.armature_of(garment).pose.bones.get(joint.bone) if joint else None
    if pose_bone is None:
        raise PipelineError(f"target {target.name!r}: its joint's bone is not in the armature")
    set_rotation(pose_bone, target.rotation)


def set_rotation(pose_bone, rotation):
    """Give a pose bone a quaternion rotation in whatever rotation mode it uses."""
    from mathutils import Quaternion

    q = Quaternion(rotation).normalized()
    if pose_bone.rotation_mode == "QUATERNION":
        pose_bone.rotation_quaternion = q
    elif pose_bone.rotation_mode == "AXIS_ANGLE":
        axis, angle = q.to_axis_angle()
        pose_bone.rotation_axis_angle = (angle, *axis)
    else:
        pose_bone.rotation_euler = q.to_euler(pose_bone.rotation_mode)
