"""A driven scene from a garment, a target manifest and an armature: what ``build`` writes."""
import math
import os
import sys

import bpy

from ...core import manifest as manifest_io
from .. import garment as garment_model
from ..guard import body_guard
from . import fit
from .errors import PipelineError
from .motion import import_bvh
from .scene import check_writable, ensure_registered, save_blend
from .targets import import_targets


def load_armature(path, armature_object=None, bvh_scale=None):
    """The armature from a BVH clip (imported with its motion) or from a .blend, whose other
    objects come along (the garment, a body)."""
    if path.lower().endswith(".bvh"):
        return import_bvh(path, bvh_scale)
    if not path.lower().endswith(".blend") or not os.path.isfile(path):
        raise PipelineError(f"--armature {path}: give an existing .bvh or .blend file")
    with bpy.data.libraries.load(os.path.abspath(path), link=False) as (source, into):
        into.objects = list(source.objects)
    for obj in into.objects:
        if obj is not None and obj.name not in bpy.context.scene.objects:
            bpy.context.scene.collection.objects.link(obj)
    armatures = [o for o in into.objects if o is not None and o.type == "ARMATURE"]
    if armature_object:
        armatures = [o for o in armatures if o.name == armature_object]
    if len(armatures) != 1:
        names = ", ".join(o.name for o in armatures) or "none"
        raise PipelineError(f"--armature {path}: expected one armature object (found: {names}); choose with --armature-object")
    return armatures[0]


def load_garment(garment, manifest_path, armature_path=""):
    """The garment: an OBJ file (read with the manifest's up axis) or a mesh object already
    loaded (from the armature's .blend)."""
    if garment.lower().endswith((".obj", ".obj.gz")) or os.path.sep in garment:
        if not os.path.isfile(garment):
            raise PipelineError(f"--garment {garment}: no such file")
        try:
            up = manifest_io.load(manifest_path).obj_up
        except manifest_io.ManifestError as error:
            raise PipelineError(str(error)) from None
        before = set(bpy.data.objects)
        bpy.ops.wm.obj_import(filepath=os.path.abspath(garment), up_axis=up,
                              forward_axis="NEGATIVE_Z" if up == "Y" else "Y",
                              use_split_objects=False, use_split_groups=False)
        made = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
        if len(made) != 1:
            raise PipelineError(f"--garment {garment}: expected one mesh, the OBJ importer made {len(made)}")
        return made[0]
    found = bpy.data.objects.get(garment)
    if found is None or found.type != "MESH":
        raise PipelineError(f"--garment {garment}: not an OBJ file nor a mesh object in {armature_path}")
    return found


def add_body_guard(garment, body_name, regions_only=False, viewport=None, render=None):
    """The body guard on ``garment`` against the object ``body_name``, as the tab's: ``viewport``
    and ``render`` the ways (``"fast"``, ``"exact"``, ``"off"``, either case; None: the tab's
    default) evaluated there."""
    viewport = (viewport or body_guard.VIEWPORT).upper()
    render = (render or body_guard.RENDER).upper()
    body = bpy.data.objects.get(body_name)
    if body is None:
        meshes = sorted(o.name for o in bpy.data.objects if o.type == "MESH" and o != garment)
        raise PipelineError(f"--body-guard: no object named {body_name!r} (meshes: {', '.join(meshes) or 'none'})")
    try:
        body_guard.add_body_guard(garment, body, regions_only=regions_only, viewport=viewport, render=render)
    except ValueError as error:
        raise PipelineError(f"--body-guard: {error}") from None
    where = "the joints' regions of " if regions_only else ""
    shown, rendered = (way.lower() for way in body_guard.ways(garment))
    print(f"body guard: {where}{garment.name!r} kept outside {body.name!r}: {shown} in the viewport, "
          f"{rendered} in renders")
    if "FAST" in (viewport, render) and "FAST" not in body_guard.ways(garment):
        print(f"warning: --body-guard: no fast guard, the exact one instead: {body.name!r} is not skinned by an "
              "Armature modifier, or the garment covers none of it", file=sys.stderr)


def frame_range_from_action(scene, armature):
    data = armature.animation_data
    if data is not None and data.action is not None:
        start, end = data.action.frame_range
        scene.frame_start, scene.frame_end = int(math.floor(start)), int(math.ceil(end))


def build(garment, manifest, armature, out, armature_object=None, bvh_scale=None, overwrite=False,
          auto_regions=False, auto_thresholds=False, auto_powers=False, body_guard=None, body_guard_regions_only=False,
          body_guard_viewport=None, body_guard_render=None):
    """A new scene with the armature and the garment, the manifest's targets imported (and the
    automatic fits and the body guard, when asked; ``body_guard_viewport`` and
    ``body_guard_render`` its ways, None for the defaults), saved to ``out``. The garment object."""
    if body_guard_regions_only and not body_guard:
        raise PipelineError("--body-guard-regions-only needs --body-guard BODY")
    if (body_guard_viewport or body_guard_render) and not body_guard:
        raise PipelineError("--body-guard-viewport and --body-guard-render need --body-guard BODY")
    check_writable(out, overwrite)
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    ensure_registered()  # a factory start-up drops add-ons loaded before it
    rig = load_armature(armature, armature_object, bvh_scale)
    mesh = load_garment(garment, manifest, armature)
    bpy.ops.object.select_all(action="DESELECT")
    bpy.context.view_layer.objects.active = mesh  # saved so: the garment is what the tab shows
    mesh.select_set(True)
    for warning in import_targets(mesh, os.path.abspath(manifest), rig.name).warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if auto_regions:
        print("automatic regions: " + fit.auto_regions(mesh))
    if auto_thresholds:
        print("automatic thresholds: " + fit.auto_thresholds(mesh))
    if auto_powers:
        print("automatic powers: " + fit.auto_powers(mesh))
    if body_guard:
        add_body_guard(mesh, body_guard, body_guard_regions_only, body_guard_viewport, body_guard_render)
    frame_range_from_action(bpy.context.scene, rig)
    save_blend(out)
    print(f"wrote {out}: garment {mesh.name!r} with {len(garment_model.targets_of(mesh))} targets, "
          f"armature {rig.name!r}, frames {bpy.context.scene.frame_start}-{bpy.context.scene.frame_end}")
    return mesh
