"""Importing a manifest's target shapes onto a garment: everything is read and checked first
(``plan_import``, which changes nothing), then written in one go (``apply_import``)."""
import os
from dataclasses import dataclass

import bpy
import numpy as np

from ...core import limits, obj_io, regions
from ...core import manifest as manifest_io
from .. import garment as garment_model
from .. import scene_data


class ImportFailure(garment_model.GarmentError):
    pass


@dataclass
class ImportPlan:
    manifest: manifest_io.Manifest
    armature: bpy.types.Object
    shapes: list  # (TargetSpec, (V, 3) rest-space positions of the shape key)
    regions: dict  # joint -> vertex group name
    generated: dict  # vertex group name -> (V,) weights to write
    skinned: bool
    warnings: list


def plan_import(garment, manifest_path, armature=None):
    if garment is None or garment.type != "MESH":
        raise ImportFailure("select the garment: a mesh object")
    try:
        manifest = manifest_io.load(manifest_path)
    except manifest_io.ManifestError as error:
        raise ImportFailure(str(error)) from None
    modifier = scene_data.armature_modifier(garment)
    armature = armature or garment_model.armature_of(garment) or (modifier.object if modifier else None) or _only_armature()
    if armature is None or armature.type != "ARMATURE":
        raise ImportFailure(f"{manifest.path}: no armature to drive {garment.name!r}: set the garment's armature, "
                            "or add an Armature modifier")
    _check_bones(manifest, armature)
    base = _base_positions(garment)
    faces = scene_data.face_topology(garment.data)
    posed_to_rest = garment_model.skinning_inverter(garment, modifier) if modifier else None
    shapes = []
    for target in manifest.targets:
        positions = _read_shape(target, manifest, garment, len(base), faces)
        if target.space == "posed" and posed_to_rest is not None:
            positions = posed_to_rest(target.pose, positions)
            if not np.all(np.isfinite(positions)):
                raise ImportFailure(f"{target.shape_file or target.shape_object}: target {target.name!r} cannot be "
                                    "brought to rest space: its vertices' skinning is singular at this pose")
        shapes.append((target, positions))
    region_names, generated = _plan_regions(garment, manifest, armature)
    warnings = _overlap_warnings(garment, region_names, generated)
    return ImportPlan(manifest, armature, shapes, region_names, generated, modifier is not None, warnings)


def _overlap_warnings(garment, region_names, generated):
    """Regions of different joints should not count a vertex twice: say so where they do."""
    groups = sorted(set(region_names.values()))
    given = [g for g in groups if g not in generated]
    total = np.zeros(len(garment.data.vertices))
    if given:
        total += scene_data.group_weights(garment, given).sum(axis=1)
    for weights in generated.values():
        total += weights
    over = np.flatnonzero(total > 1.0 + 1e-4)
    if over.size == 0:
        return []
    return [f"regions {', '.join(groups)} overlap: at {over.size} vertices their weights sum to more than 1 "
            f"(up to {total.max():.2f}), so those vertices get more than one joint's full correction"]


def _only_armature():
    armatures = [obj for obj in bpy.context.scene.objects if obj.type == "ARMATURE"]
    return armatures[0] if len(armatures) == 1 else None


def _check_bones(manifest, armature):
    bones = armature.data.bones
    for joint in manifest.joints.values():
        if joint.bone not in bones:
            some = ", ".join(b.name for b in list(bones)[:6])
            raise ImportFailure(f"{manifest.path}: joint {joint.name}: bone {joint.bone!r} is not in armature "
                                f"{armature.name!r} (it has {len(bones)} bones, e.g. {some})")
    for target in manifest.targets:
        for bone in target.pose:
            if bone not in bones:
                raise ImportFailure(f"{manifest.path}: target {target.name!r}: pose names bone {bone!r}, "
                                    f"which is not in armature {armature.name!r}")


def _base_positions(garment):
    key = garment.data.shape_keys
    if key is not None and key.reference_key is not None:
        return scene_data.key_positions(key.reference_key)
    return scene_data.vertex_positions(garment.data)


def _read_shape(target, manifest, garment, vertex_count, faces):
    if target.shape_file:
        source = target.shape_file
        try:
            mesh = obj_io.read_obj(source)
        except obj_io.ObjError as error:
            raise ImportFailure(f"target {target.name!r}: {error}") from None
        positions = obj_io.to_blender_axes(mesh.positions, manifest.obj_up, manifest.obj_scale)
        shape_faces = (mesh.face_sizes, mesh.face_vertices)
        far = np.abs(positions).max(initial=0.0)
        if far > limits.MAX_COORDINATE:
            raise ImportFailure(f"{source}: target {target.name!r} has a vertex {far:.3g} m from the garment's origin "
                                f"(with obj_scale {manifest.obj_scale:g}): more than {limits.MAX_COORDINATE:g} m, "
                                "which single precision cannot hold to the millimetre")
    else:
        source = f"object {target.shape_object!r}"
        obj = bpy.data.objects.get(target.shape_object)
        if obj is None or obj.type != "MESH":
            raise ImportFailure(f"{manifest.path}: target {target.name!r}: no mesh object named "
                                f"{target.shape_object!r} in this file")
        positions = scene_data.vertex_positions(obj.data)
        shape_faces = scene_data.face_topology(obj.data)
    if len(positions) != vertex_count:
        raise ImportFailure(f"{source}: target {target.name!r} has {len(positions)} vertices, "
                            f"garment {garment.name!r} has {vertex_count}")
    _check_faces(source, target.name, garment.name, shape_faces, faces)
    return positions


def _check_faces(source, target_name, garment_name, shape_faces, garment_faces):
    sizes, corners = shape_faces
    if len(sizes) == 0:
        return  # a points-only OBJ: vertex order is all there is to check
    garment_sizes, garment_corners = garment_faces
    if len(sizes) != len(garment_sizes):
        raise ImportFailure(f"{source}: target {target_name!r} has {len(sizes)} faces, "
                            f"garment {garment_name!r} has {len(garment_sizes)}")
    if not (np.array_equal(sizes, garment_sizes) and np.array_equal(corners, garment_corners)):
        face = _first_differing_face(sizes, corners, garment_sizes, garment_corners)
        raise ImportFailure(f"{source}: target {target_name!r} does not share the garment {garment_name!r}'s "
                            f"topology: face {face + 1} differs (vertex order must match the garment's)")


def _first_differing_face(sizes, corners, other_sizes, other_corners):
    if not np.array_equal(sizes, other_sizes):
        return int(np.flatnonzero(sizes != other_sizes)[0])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    corner = int(np.flatnonzero(corners != other_corners)[0])
    return int(np.searchsorted(starts, corner, side="right") - 1)


def _plan_regions(garment, manifest, armature):
    names, generate, given = {}, {}, {}
    for joint in manifest.joints.values():
        if joint.region_weights:  # the delivery brings its region: written as the named group
            names[joint.name] = joint.region or joint.name
            try:
                given[names[joint.name]] = manifest_io.read_weights(joint.region_weights, len(garment.data.vertices))
            except manifest_io.ManifestError as error:
                raise ImportFailure(f"joint {joint.name}: {error}") from None
        elif joint.region:
            if joint.region not in garment.vertex_groups:
                raise ImportFailure(f"{manifest.path}: joint {joint.name}: region {joint.region!r} is not a vertex group "
                                    f"of {garment.name!r}; name an existing group or leave 'region' out to generate one")
            names[joint.name] = joint.region
        elif joint.name in garment.vertex_groups:
            names[joint.name] = joint.name  # generated earlier and maybe painted since: keep it
        else:
            names[joint.name] = joint.name
            generate[joint.name] = joint.bone
    generated = {}
    if generate:
        bone_names = [b.name for b in armature.data.bones]
        parents = {b.name: (b.parent.name if b.parent else None) for b in armature.data.bones}
        weights = scene_data.group_weights(garment, bone_names)
        if not np.any(weights):
            # Unskinned (the method's original setup): lean each vertex on its nearest bones.
            weights = _proximity_weights(garment, armature)
        # Nested regions share vertices: normalise over all joints, including those with given regions.
        all_bones = {j.name: j.bone for j in manifest.joints.values()}
        shares = regions.generate_regions(weights, bone_names, all_bones, parents)
        generated = {names[joint]: shares[joint] for joint in generate}
    return names, {**generated, **given}


def _proximity_weights(garment, armature):
    to_armature = scene_data.matrix(armature.matrix_world.inverted() @ garment.matrix_world)
    positions = scene_data.vertex_positions(garment.data) @ to_armature[:3, :3].T + to_armature[:3, 3]
    bones = armature.data.bones
    heads = np.array([tuple(b.head_local) for b in bones])
    tails = np.array([tuple(b.tail_local) for b in bones])
    return regions.proximity_weights(positions, heads, tails)


def apply_import(garment, plan):
    """Write the planned regions, joints, keys and settings. Re-imported targets replace their keys."""
    for group_name, weights in plan.generated.items():
        scene_data.set_group_weights(garment, group_name, weights)
    given = {"mode": plan.manifest.mode, "fallback": plan.manifest.fallback}
    garment_model.configure(garment, armature=plan.armature, **{k: v for k, v in given.items() if v})
    for spec in plan.manifest.joints.values():
        garment_model.set_joint(garment, spec.name, spec.bone, plan.regions[spec.name],
                                **{setting: getattr(spec, setting) for setting in garment_model.JOINT_TUNING})
    garment_model.write_targets(garment, [garment_model.TargetShape(
        spec.name, spec.joint, spec.rotation, positions, spec.space,
        os.path.relpath(spec.shape_file, os.path.dirname(plan.manifest.path)) if spec.shape_file
        else f"object:{spec.shape_object}") for spec, positions in plan.shapes])
    garment_model.configure(garment, enabled=True)
