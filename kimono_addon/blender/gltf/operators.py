"""File > Export > Kimono glTF, and the tab's button: the scene's frame range sampled."""
import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from ..garment import active as active_garment
from ..garment import active_with_targets as garment_with_targets
from ..pipeline import PipelineError
from ..pipeline import gltf as gltf_step


class KIMONO_OT_export_gltf(bpy.types.Operator, ExportHelper):
    """Write the driven garment, its armature, the body and the motion as a binary glTF: the
    ratios sampled on every frame as morph weights, and the example database in the garment's
    extras for an engine to drive the morphs live"""

    bl_idname = "kimono.export_gltf"
    bl_label = "Export Kimono glTF"
    filename_ext = ".glb"
    filter_glob: StringProperty(default="*.glb", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return garment_with_targets(context) is not None and context.mode == "OBJECT"

    def execute(self, context):
        scene = context.scene
        try:
            gltf_step.export_gltf(scene, active_garment(context), (scene.frame_start, scene.frame_end, scene.frame_step),
                                  self.filepath, overwrite=True)
        except (PipelineError, ValueError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"wrote {self.filepath}")
        return {"FINISHED"}


def _menu_export(self, context):
    self.layout.operator(KIMONO_OT_export_gltf.bl_idname, text="Kimono glTF (.glb)")


classes = (KIMONO_OT_export_gltf,)


def register_extra():
    bpy.types.TOPBAR_MT_file_export.append(_menu_export)


def unregister_extra():
    bpy.types.TOPBAR_MT_file_export.remove(_menu_export)
