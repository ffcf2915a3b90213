"""The handler backend: frame and depsgraph handlers that keep every driven garment's shape keys
on the pose (registered by ``app_handlers``).

Same-frame correctness comes from ``frame_change_post``: it reads the evaluated armature and
writes only when the ratios changed, which makes Blender re-evaluate the garment once more.
``frame_change_pre`` avoids that second evaluation where it can: when the driving bones follow
their action's F-curves alone, it predicts the new frame's pose and writes the ratios before
Blender evaluates, so the post handler then finds nothing to change.
"""
import bpy
from bpy.app.handlers import persistent

from .. import garment as garment_model
from . import runtime


@persistent
def on_frame_change_pre(scene, depsgraph=None):
    frame = scene.frame_current + scene.frame_subframe
    for garment in runtime.driven_garments(scene):
        runtime.drive_ahead(garment, frame)


@persistent
def on_frame_change_post(scene, depsgraph=None):
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    frame = scene.frame_current + scene.frame_subframe
    for garment in runtime.driven_garments(scene):
        runtime.drive_after_frame(garment, depsgraph, frame)


@persistent
def on_depsgraph_update_post(scene, depsgraph=None):
    # Posing by hand changes no frame: follow the pose here. Writes happen only when a ratio
    # changed, so the garment's own update does not call back into a loop.
    if depsgraph is None or not depsgraph.id_type_updated("OBJECT"):
        return
    if depsgraph.id_type_updated("ARMATURE"):
        garment_model.changed()  # bones added or re-parented: the cached bone hierarchy is stale
    for garment in runtime.driven_garments(scene):
        runtime.drive_from_pose(garment, depsgraph)


@persistent
def on_file_change(*_args):
    garment_model.changed()
