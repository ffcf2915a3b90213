"""Operators: import targets, bake and clear, mirror, go to a target's pose; each one call into
the pipeline (``pipeline.targets``, ``pipeline.bake``)."""
import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from .. import garment as garment_model
from ..garment import active as active_garment
from ..garment import active_with_targets as garment_with_targets
from ..pipeline import PipelineError
from ..pipeline import bake as bake_step
from ..pipeline import targets as targets_step


class KIMONO_OT_import_targets(bpy.types.Operator, ImportHelper):
    """Import target shapes listed in a kimono manifest (JSON) onto the selected garment"""

    bl_idname = "kimono.import_targets"
    bl_label = "Import Kimono Targets"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    armature_name: StringProperty(
        name="Armature", description="Armature that drives the garment (default: the garment's Armature modifier)")

    @classmethod
    def poll(cls, context):
        return active_garment(context) is not None and context.mode == "OBJECT"

    def execute(self, context):
        garment = active_garment(context)
        try:
            plan = targets_step.import_targets(garment, self.filepath, self.armature_name)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        for warning in plan.warnings:
            self.report({"WARNING"}, warning)
        self.report({"INFO"}, targets_step.describe_import(garment, plan))
        return {"FINISHED"}


class KIMONO_OT_bake(bpy.types.Operator):
    """Keyframe the blend ratios on the shape keys over a frame range, for playback and export without the add-on"""

    bl_idname = "kimono.bake"
    bl_label = "Bake Ratios"
    bl_options = {"REGISTER", "UNDO"}

    frame_start: IntProperty(name="Start", default=1)
    frame_end: IntProperty(name="End", default=250)
    step: IntProperty(name="Step", default=1, min=1)

    @classmethod
    def poll(cls, context):
        return garment_with_targets(context) is not None

    def invoke(self, context, event):
        self.frame_start, self.frame_end = context.scene.frame_start, context.scene.frame_end
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        wm = context.window_manager
        wm.progress_begin(0, self.frame_end - self.frame_start + 1)
        try:
            count = bake_step.bake_garment(active_garment(context), self.frame_start, self.frame_end, self.step,
                                           progress=lambda done, total: wm.progress_update(done))
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        self.report({"INFO"}, f"baked {count} frames; live driving is off until Clear Bake")
        return {"FINISHED"}


class KIMONO_OT_clear_bake(bpy.types.Operator):
    """Remove the baked keyframes of the garment's targets and drive them live again"""

    bl_idname = "kimono.clear_bake"
    bl_label = "Clear Bake"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return active_garment(context) is not None

    def execute(self, context):
        removed = bake_step.clear_bake(active_garment(context))
        self.report({"INFO"}, f"removed {removed} baked curves")
        return {"FINISHED"}


class KIMONO_OT_mirror_targets(bpy.types.Operator):
    """Make the other side's targets and regions from this side's, on a left-right symmetric garment"""

    bl_idname = "kimono.mirror_targets"
    bl_label = "Mirror Targets"
    bl_options = {"REGISTER", "UNDO"}

    source: EnumProperty(
        name="From", items=[("Right", "Right to Left", ""), ("Left", "Left to Right", "")], default="Right")
    tolerance: FloatProperty(
        name="Tolerance",
        description="Largest distance between a vertex's mirror image and its partner (0: 1e-4 of the mesh's size)",
        default=0.0, min=0.0, precision=6, unit="LENGTH")

    @classmethod
    def poll(cls, context):
        return garment_with_targets(context) is not None and context.mode == "OBJECT"

    def execute(self, context):
        try:
            made = targets_step.mirror_targets(active_garment(context), self.source, self.tolerance or None)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"mirrored {len(made)} targets: {', '.join(made)}")
        return {"FINISHED"}


class KIMONO_OT_go_to_target_pose(bpy.types.Operator):
    """Pose the armature's joint bone at a target's rotation, to check the target"""

    bl_idname = "kimono.go_to_target_pose"
    bl_label = "Go to Target Pose"
    bl_options = {"REGISTER", "UNDO"}

    target: StringProperty(name="Target")

    @classmethod
    def poll(cls, context):
        garment = active_garment(context)
        return garment is not None and garment_model.armature_of(garment) is not None

    def execute(self, context):
        try:
            targets_step.go_to_target_pose(active_garment(context), self.target)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(KIMONO_OT_import_targets.bl_idname, text="Kimono Targets (.json)")


classes = (
    KIMONO_OT_import_targets,
    KIMONO_OT_bake,
    KIMONO_OT_clear_bake,
    KIMONO_OT_mirror_targets,
    KIMONO_OT_go_to_target_pose,
)


def register_extra():
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister_extra():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
