"""Joints made in the tab, for a garment that has no manifest: a joint names its driving bone,
and its region is generated from the garment's skin weights as the importer generates one."""
from ...core import regions
from ...core.joints import DEFAULT_THRESHOLD
from .. import garment as garment_model
from .. import scene_data
from . import capture


def add_joint(garment, name, bone, threshold=DEFAULT_THRESHOLD, armature=None):
    """Add the joint ``name`` driven by ``bone`` to ``garment`` (an existing vertex group called
    ``name`` is its region; else one is generated from the skin weights). Its settings."""
    capture.check_name(name)
    if name in garment_model.joints_of(garment):
        raise capture.ExampleFailure(f"garment {garment.name!r} has a joint named {name!r} already")
    modifier = scene_data.armature_modifier(garment)
    armature = armature or garment_model.armature_of(garment) or (modifier.object if modifier else None)
    if armature is None or armature.type != "ARMATURE":
        raise capture.ExampleFailure(f"garment {garment.name!r} has no armature: set the one that drives it first")
    bones = armature.data.bones
    if bone not in bones:
        raise capture.ExampleFailure(f"bone {bone!r} is not in armature {armature.name!r}")
    if not (threshold > 0):
        raise capture.ExampleFailure(f"the threshold must be positive, got {threshold}")
    if name not in garment.vertex_groups:
        names = [b.name for b in bones]
        parents = {b.name: (b.parent.name if b.parent else None) for b in bones}
        weights = scene_data.group_weights(garment, names)
        if not weights.any():
            raise capture.ExampleFailure(f"garment {garment.name!r} has no skin weights to make the region of {name!r} "
                                         f"from: paint a vertex group named {name!r} first")
        joint_bones = {j.name: j.bone for j in garment_model.joints_of(garment)}
        joint_bones[name] = bone
        scene_data.set_group_weights(garment, name, regions.generate_regions(weights, names, joint_bones, parents)[name])
    garment_model.configure(garment, armature=armature)
    return garment_model.set_joint(garment, name, bone, name, threshold=float(threshold))
