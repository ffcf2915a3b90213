"""A posed shape of the garment becomes one joint's example at the armature's pose: the shape,
brought to rest space through the garment's own skinning, is a shape key limited to the joint's
region, and the joint's rotation is stored with it, as an import would store it."""
import bpy
import numpy as np

from ...core import example_poses, limits
from ...core import quaternion as qn
from .. import garment as garment_model
from .. import scene_data
from ..drive import pose_reading
from . import cloth


class ExampleFailure(garment_model.GarmentError):
    """An example that cannot be made: one line naming the example and the reason."""


def joint_of(garment, joint_name):
    joints = garment_model.joints_of(garment)
    joint = joints.get(joint_name)
    if joint is None:
        names = ", ".join(j.name for j in joints) or "none"
        raise ExampleFailure(f"garment {garment.name!r} has no joint {joint_name!r} (its joints: {names})")
    armature = garment_model.armature_of(garment)
    if armature is None or armature.type != "ARMATURE":
        raise ExampleFailure(f"garment {garment.name!r} has no armature: set the one that drives it")
    if armature.pose.bones.get(joint.bone) is None:
        raise ExampleFailure(f"joint {joint.name}'s bone {joint.bone!r} is not in armature {armature.name!r}")
    return joint


def current_rotation(garment, joint, depsgraph):
    """The joint bone's local rotation as the add-on reads it (w, x, y, z)."""
    armature = garment_model.armature_of(garment).evaluated_get(depsgraph)
    return tuple(pose_reading.local_rotation(armature, joint.bone))


def proposed_name(garment, joint_name, rotation):
    return example_poses.example_name(joint_name, rotation, garment_model.taken_names(garment))


def to_rest(garment, pose, posed_positions, name):
    """``posed_positions`` (garment object space, the garment skinned to ``pose``, bone ->
    w, x, y, z) in rest space, through the garment's Armature modifier; as they are without one."""
    modifier = scene_data.armature_modifier(garment)
    if modifier is None:
        return np.asarray(posed_positions, dtype=float)
    rest = garment_model.skinning_inverter(garment, modifier)(pose, np.asarray(posed_positions, dtype=float))
    if not np.all(np.isfinite(rest)):
        raise ExampleFailure(f"example {name!r}: the shape cannot be brought to rest space (its skinning is "
                             "singular at this pose)")
    return rest


def posed_shape(garment, joint, rotation, depsgraph, name, source="EVALUATED", shape_object="", shape_key=""):
    """The rest-space shape Add Example keeps, from ``source``: ``"EVALUATED"`` the garment as it
    looks, ``"OBJECT"`` the mesh ``shape_object`` posed like it, ``"SHAPE_KEY"`` its shape key
    ``shape_key`` (sculpted in rest space, kept as it is)."""
    # The garment's skinning at the pose it shows: every bone's own rotation, the joint's as read.
    pose = {b.name: tuple(b.matrix_basis.to_quaternion()) for b in garment_model.armature_of(garment).pose.bones}
    pose[joint.bone] = rotation
    if source == "SHAPE_KEY":
        key = garment.data.shape_keys
        block = key.key_blocks.get(shape_key) if key else None
        if block is None:
            raise ExampleFailure(f"example {name!r}: garment {garment.name!r} has no shape key {shape_key!r}")
        return scene_data.key_positions(block)
    if source == "OBJECT":
        other = bpy.data.objects.get(shape_object)
        if other is None or other.type != "MESH":
            raise ExampleFailure(f"example {name!r}: no mesh object named {shape_object!r}")
        posed = cloth.evaluated_positions(other, depsgraph)
        if len(posed) != len(garment.data.vertices):
            raise ExampleFailure(f"example {name!r}: {other.name!r} has {len(posed)} vertices, the garment "
                                 f"{len(garment.data.vertices)}")
        # Into the garment's object space, where its skinning is undone.
        matrix = (garment.matrix_world.inverted() @ other.matrix_world)
        posed = posed @ scene_data.matrix(matrix)[:3, :3].T + scene_data.matrix(matrix)[:3, 3]
    else:
        posed = cloth.evaluated_positions(garment, depsgraph)
    return to_rest(garment, pose, posed, name)


def check_name(name):
    problem = "example name is empty" if not name else limits.name_error(name, "example name")
    if problem:
        raise ExampleFailure(problem)


def add_example(garment, joint_name, rotation, rest_positions, name, source=""):
    """Write ``rest_positions`` as the shape key ``name`` (made, or replaced) limited to the joint's
    region, and store it as the joint's example at ``rotation``. The target's settings."""
    check_name(name)
    joint = joint_of(garment, joint_name)
    rest_positions = np.asarray(rest_positions, dtype=float)
    if rest_positions.shape != (len(garment.data.vertices), 3):
        raise ExampleFailure(f"example {name!r}: {rest_positions.shape[0]} vertices, garment {garment.name!r} has "
                             f"{len(garment.data.vertices)}")
    if not np.all(np.isfinite(rest_positions)) or np.abs(rest_positions).max() > limits.MAX_COORDINATE:
        raise ExampleFailure(f"example {name!r}: the shape has vertices that are not finite or are absurdly far")
    shape = garment_model.TargetShape(name, joint.name, tuple(qn.as_unit(rotation)), rest_positions, "posed", source)
    return garment_model.write_targets(garment, [shape])[0]
