"""Retargeting in the UI: settings on the kimono armature (``Object.kimono_retarget``), the
Detect / Retarget / Stop Live and bone map operators, each one call into the pipeline
(``pipeline.motion``), and a "Retarget" sub-panel of the Kimono tab."""
import bpy
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, IntProperty, PointerProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from .. import garment as garment_model
from ..pipeline import PipelineError
from ..pipeline import motion as motion_step
from . import transfer


def _is_armature(self, obj):
    return obj.type == "ARMATURE" and obj != self.id_data


class KimonoBonePair(bpy.types.PropertyGroup):
    source: StringProperty(name="Source", description="Bone of the source armature")
    target: StringProperty(name="Target", description="Bone of the kimono armature that follows it")


class KimonoRetargetSettings(bpy.types.PropertyGroup):
    """Owned by the kimono's armature: where its motion comes from."""

    source: PointerProperty(name="Source", type=bpy.types.Object, poll=_is_armature,
                            description="Armature whose world pose the kimono armature follows (mocap, Mixamo, Rigify...)")
    bone_map: CollectionProperty(type=KimonoBonePair, name="Bone Map")
    active_pair: IntProperty(name="Active Pair", default=0)
    source_preset: StringProperty(name="Source Preset", description="Preset detected for the source skeleton")
    target_preset: StringProperty(name="Target Preset", description="Preset detected for this skeleton")
    method: EnumProperty(
        name="Method",
        items=[("BAKE", "Bake", "Key the followed bones into an action over the scene's frame range"),
               ("LIVE", "Live", "Copy Rotation constraints: follows the source as it changes")],
        default="BAKE",
    )
    live: BoolProperty(name="Live", description="Live retarget constraints are in place", default=False)


class KimonoRetargetUIState(bpy.types.PropertyGroup):
    """Panel-only state."""

    show_map: BoolProperty(name="Show Bone Map", default=False)


def kimono_armature(context):
    """The armature to retarget onto: the active armature, or the active garment's armature."""
    obj = context.object
    if obj is None:
        return None
    if obj.type == "ARMATURE":
        return obj
    return garment_model.armature_of(obj)


def _armature_with_source(context):
    """The kimono armature when a source armature is set on it, else None."""
    target = kimono_armature(context)
    return target if target is not None and target.kimono_retarget.source is not None else None


class KIMONO_OT_detect_bone_map(bpy.types.Operator):
    """Fill the bone map from the skeleton presets detected in both armatures' bone names"""

    bl_idname = "kimono.detect_bone_map"
    bl_label = "Detect Bone Map"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _armature_with_source(context) is not None

    def execute(self, context):
        try:
            mapping, found_source, found_target = motion_step.detect_bone_map(kimono_armature(context))
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{len(mapping)} bones: source {found_source.message}; target {found_target.message}")
        return {"FINISHED"}


class KIMONO_OT_bone_map_edit(bpy.types.Operator):
    """Add a row to the bone map, or remove the active one"""

    bl_idname = "kimono.bone_map_edit"
    bl_label = "Edit Bone Map"
    bl_options = {"REGISTER", "UNDO"}

    action: EnumProperty(items=[("ADD", "Add", ""), ("REMOVE", "Remove", "")])
    index: IntProperty(default=-1)

    @classmethod
    def poll(cls, context):
        return kimono_armature(context) is not None

    def execute(self, context):
        if self.action == "ADD":
            motion_step.add_bone_pair(kimono_armature(context))
        else:
            motion_step.remove_bone_pair(kimono_armature(context), self.index)
        return {"FINISHED"}


class KIMONO_OT_export_bone_map(bpy.types.Operator, ExportHelper):
    """Save the bone map as a file (JSON), to use again in the tab or with --bone-map on the command line"""

    bl_idname = "kimono.export_bone_map"
    bl_label = "Export Bone Map"
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        target = kimono_armature(context)
        return target is not None and bool(transfer.stored_map(target))

    def execute(self, context):
        try:
            mapping = motion_step.write_bone_map(kimono_armature(context), self.filepath)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"wrote {len(mapping)} bone pairs to {self.filepath}")
        return {"FINISHED"}


class KIMONO_OT_import_bone_map(bpy.types.Operator, ImportHelper):
    """Read a bone map file (JSON, as Export Bone Map writes it) into this armature's bone map, checked
    against both skeletons and the garments' joints first"""

    bl_idname = "kimono.import_bone_map"
    bl_label = "Import Bone Map"
    bl_options = {"REGISTER", "UNDO"}
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return _armature_with_source(context) is not None

    def execute(self, context):
        try:
            mapping = motion_step.import_bone_map(kimono_armature(context), self.filepath, context.scene.objects)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{len(mapping)} bone pairs from {self.filepath}")
        return {"FINISHED"}


class KIMONO_OT_retarget(bpy.types.Operator):
    """Make the kimono armature follow the source armature's world pose through the bone map,
    corrected for rest pose (T or A) and bone roll: baked to an action or live with constraints"""

    bl_idname = "kimono.retarget"
    bl_label = "Retarget"
    bl_options = {"REGISTER", "UNDO"}

    method: EnumProperty(items=[("SETTINGS", "As Set", "Use the armature's Method"), ("BAKE", "Bake", ""), ("LIVE", "Live", "")],
                         default="SETTINGS")

    @classmethod
    def poll(cls, context):
        return _armature_with_source(context) is not None

    def execute(self, context):
        target = kimono_armature(context)
        settings = target.kimono_retarget
        method = settings.method if self.method == "SETTINGS" else self.method
        try:
            bones = motion_step.follow_source(context.scene, target, method)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{len(bones)} bones of {target.name!r} follow {settings.source.name!r} ({method.lower()})")
        return {"FINISHED"}


class KIMONO_OT_retarget_stop_live(bpy.types.Operator):
    """Remove the live retarget constraints; the bones go back to rest"""

    bl_idname = "kimono.retarget_stop_live"
    bl_label = "Stop Live Retarget"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        target = kimono_armature(context)
        return target is not None and target.kimono_retarget.live

    def execute(self, context):
        motion_step.stop_live(kimono_armature(context))
        return {"FINISHED"}


class KIMONO_PT_retarget(bpy.types.Panel):
    bl_label = "Retarget"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Kimono"
    bl_parent_id = "KIMONO_PT_garment"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        target = kimono_armature(context)
        if target is None:
            layout.label(text="Select the garment (with an armature) or its armature", icon="INFO")
            return
        settings = target.kimono_retarget
        layout.label(text=f"Onto {target.name}", icon="ARMATURE_DATA")
        layout.prop(settings, "source")
        if settings.source is None:
            return
        row = layout.row(align=True)
        row.operator("kimono.detect_bone_map", icon="VIEWZOOM")
        ui = context.window_manager.kimono_retarget_ui
        row.prop(ui, "show_map", text="", icon="PREFERENCES")
        found = transfer.detect(settings.source)
        layout.label(text=f"Source: {found.message}"[:120], icon="CHECKMARK" if found.preset else "ERROR")
        if ui.show_map:
            box = layout.box()
            for index, pair in enumerate(settings.bone_map):
                row = box.row(align=True)
                row.prop_search(pair, "source", settings.source.data, "bones", text="")
                row.prop_search(pair, "target", target.data, "bones", text="")
                op = row.operator("kimono.bone_map_edit", text="", icon="X")
                op.action, op.index = "REMOVE", index
            box.operator("kimono.bone_map_edit", text="Add", icon="ADD").action = "ADD"
            row = box.row(align=True)
            row.operator("kimono.import_bone_map", text="Import", icon="IMPORT")
            row.operator("kimono.export_bone_map", text="Export", icon="EXPORT")
        row = layout.row(align=True)
        row.prop(settings, "method", expand=True)
        row = layout.row(align=True)
        row.operator("kimono.retarget", icon="CON_ROTLIKE")
        if settings.live:
            row.operator("kimono.retarget_stop_live", text="Stop Live", icon="X")


classes = (KimonoBonePair, KimonoRetargetSettings, KimonoRetargetUIState, KIMONO_OT_detect_bone_map,
           KIMONO_OT_bone_map_edit, KIMONO_OT_export_bone_map, KIMONO_OT_import_bone_map, KIMONO_OT_retarget,
           KIMONO_OT_retarget_stop_live, KIMONO_PT_retarget)


def register_extra():
    bpy.types.Object.kimono_retarget = PointerProperty(type=KimonoRetargetSettings)
    bpy.types.WindowManager.kimono_retarget_ui = PointerProperty(type=KimonoRetargetUIState)


def unregister_extra():
    del bpy.types.WindowManager.kimono_retarget_ui
    del bpy.types.Object.kimono_retarget
