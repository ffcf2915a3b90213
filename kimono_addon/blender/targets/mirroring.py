"""Making the other side's targets and regions from one side's, on a left-right symmetric garment."""
import numpy as np

from ...core import quaternion
from ...core.joints import mirror_name
from ...core.symmetry import mirror_correspondence
from .. import garment as garment_model
from .. import scene_data


class MirrorFailure(garment_model.GarmentError):
    pass


def _largest_gap(positions, unmatched, limit=2000):
    """How far the worst unmatched vertex's mirror image is from any vertex (a sample when many)."""
    mirrored = positions[unmatched[:limit]] * np.array([-1.0, 1.0, 1.0])
    nearest = [np.min(np.linalg.norm(positions - p, axis=1)) for p in mirrored]
    return float(max(nearest))


def mirror_targets(garment, source_side="Right", tolerance=None):
    """Create or replace the mirror of every target whose joint is on ``source_side``.

    Vertices are paired by position across the garment's X = 0 plane, within ``tolerance`` (by
    default 1e-4 of the garment's size); each target's offset from the basis is mirrored onto
    its partner vertices. A mesh asymmetric beyond the tolerance is reported (with the count and
    the largest gap) and nothing is changed. Returns the names made.
    """
    armature = garment_model.armature_of(garment)
    key = garment.data.shape_keys
    if armature is None or key is None:
        raise MirrorFailure(f"{garment.name!r} has no armature or no shape keys: import targets first")
    base = scene_data.key_positions(key.reference_key)
    if tolerance is None:
        tolerance = 1e-4 * float(np.linalg.norm(base.max(axis=0) - base.min(axis=0)))
    partner, _ = mirror_correspondence(base, tolerance)
    unmatched = np.flatnonzero(partner < 0)
    if unmatched.size:
        raise MirrorFailure(
            f"{garment.name!r} is not left-right symmetric: {unmatched.size} of {len(base)} vertices have no mirror "
            f"partner within {tolerance:.3g} (largest gap {_largest_gap(base, unmatched):.3g}); "
            "raise the tolerance or symmetrize the mesh")
    sources = [t for t in garment_model.targets_of(garment) if source_side in t.joint]
    if not sources:
        raise MirrorFailure(f"{garment.name!r} has no targets on joints of the {source_side} side")
    bones = armature.data.bones
    plans = []
    joints = garment_model.joints_of(garment)
    for target in sources:
        joint = joints[target.joint]
        other_joint, other_bone = mirror_name(joint.name), mirror_name(joint.bone)
        if other_bone not in bones:
            raise MirrorFailure(f"joint {joint.name}'s bone {joint.bone!r} has no mirror bone {other_bone!r} "
                                f"in {armature.name!r}")
        rest_source = np.array(bones[joint.bone].matrix_local.to_3x3())
        rest_mirror = np.array(bones[other_bone].matrix_local.to_3x3())
        rotation = quaternion.mirror_local_rotation(target.rotation, rest_source, rest_mirror)
        # The mirrored corrective (the shape's offset from the basis), added to this side's own
        # basis: the mirror image of the shape itself for a symmetric garment, and for one
        # symmetric only to within the tolerance (a draped kimono's overlapping fronts) no copy
        # of the other side's asymmetry.
        offset = (scene_data.key_positions(key.key_blocks[target.name]) - base)[partner] * np.array([-1.0, 1.0, 1.0])
        name = mirror_name(target.name)
        if name == target.name:
            name = f"{target.name}_mirror"
        # Plain values only: adding to the joints or targets may move their items in memory.
        plans.append((joint.region, garment_model.tuning_of(joint), other_joint, other_bone,
                      garment_model.TargetShape(name, other_joint, tuple(rotation), base + offset, target.space,
                                                f"mirror:{target.name}")))
    mirrored_regions = set()
    for source_region, tuning, other_joint, other_bone, _ in plans:
        region = mirror_name(source_region) if source_region else other_joint
        if source_region in garment.vertex_groups and region not in mirrored_regions:
            weights = scene_data.group_weights(garment, [source_region])[:, 0][partner]
            scene_data.set_group_weights(garment, region, weights)
            mirrored_regions.add(region)
        garment_model.set_joint(garment, other_joint, other_bone, region, **tuning)
    shapes = [plan[-1] for plan in plans]
    garment_model.write_targets(garment, shapes)
    return [shape.name for shape in shapes]
