"""The "Kimono" tab of the 3D View sidebar."""
import bpy
from bpy.props import CollectionProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from ..core import coverage
from . import garment as garment_model
from .drive import pose_reading, runtime
from .guard import body_guard


class KimonoSuggestion(bpy.types.PropertyGroup):
    """A pose Suggest Next Pose found: a joint's pose at a frame, far from its examples."""

    joint: StringProperty()
    frame: IntProperty()
    degrees: FloatProperty()


class KimonoUIState(bpy.types.PropertyGroup):
    """Panel-only state: not part of any garment, so it lives on the window manager."""

    target: StringProperty(name="Target", description="Target whose pose Go to Target Pose applies")
    suggestions: CollectionProperty(type=KimonoSuggestion)


class KIMONO_PT_garment(bpy.types.Panel):
    bl_label = "Kimono Shape Keys"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Kimono"

    def draw(self, context):
        layout = self.layout
        garment = garment_model.active(context)
        if garment is None:
            layout.label(text="Select the garment mesh", icon="INFO")
            return
        settings = garment_model.settings(garment)
        layout.prop(settings, "enabled")
        layout.prop(settings, "armature")
        row = layout.row(align=True)
        row.prop(settings, "mode", text="")
        row.prop(settings, "fallback", text="")
        layout.prop(settings, "backend", expand=True)
        for message in runtime.status(garment):
            layout.label(text=message, icon="ERROR")
        if settings.armature is None and settings.targets:
            layout.label(text="No armature: the garment is not driven", icon="ERROR")
        row = layout.row(align=True)
        row.operator("kimono.import_targets", text="Import", icon="IMPORT")
        row.operator("kimono.mirror_targets", text="Mirror", icon="MOD_MIRROR")
        if settings.armature is not None:
            layout.operator("kimono.add_joint", text="Add Joint", icon="BONE_DATA")
        if settings.joints:
            row = layout.row(align=True)
            row.operator("kimono.simulate_examples", text="Simulate Examples", icon="MOD_CLOTH")
            row.operator("kimono.add_example", text="Add Example", icon="ADD")
            row = layout.row(align=True)
            row.operator("kimono.suggest_next_pose", text="Suggest Next Pose", icon="LIGHT")
            row.operator("kimono.export_database", text="Export Database", icon="EXPORT")
            if settings.targets:
                layout.operator("kimono.export_gltf", text="Export glTF", icon="EXPORT")
            for item in context.window_manager.kimono_ui.suggestions:
                if item.joint not in settings.joints:
                    continue
                row = layout.row(align=True)
                reference = "the nearest example" if any(t.joint == item.joint for t in settings.targets) else "rest"
                row.label(text=f"{item.joint} at frame {item.frame}: {item.degrees:.0f}° from {reference}")
                op = row.operator("kimono.simulate_examples", text="Simulate", icon="MOD_CLOTH")
                op.joint, op.poses, op.frame_start, op.frame_end, op.frame_step = item.joint, "FRAMES", item.frame, item.frame, 1
        row = layout.row(align=True)
        row.operator("kimono.bake", text="Bake", icon="REC")
        row.operator("kimono.clear_bake", text="Clear Bake", icon="X")
        row = layout.row(align=True)
        row.operator("kimono.auto_thresholds", text="Auto Thresholds", icon="DRIVER_DISTANCE")
        row.operator("kimono.auto_powers", text="Auto Powers", icon="SMOOTHCURVE")
        row = layout.row(align=True)
        row.operator("kimono.auto_regions", text="Auto Regions", icon="GROUP_VERTEX")
        row.operator("kimono.add_body_guard", text="Body Guard", icon="MOD_SHRINKWRAP")
        if body_guard.guard_modifiers(garment):
            column = layout.column(align=True)
            row = column.row(align=True)
            row.prop(settings, "guard_viewport", text="Guard in Viewport")
            row.operator("kimono.remove_body_guard", text="", icon="X")
            column.prop(settings, "guard_render", text="Guard in Renders")
        self._draw_joints(layout, garment, settings)
        if settings.targets:
            ui = context.window_manager.kimono_ui
            row = layout.row(align=True)
            row.prop_search(ui, "target", settings, "targets", text="")
            op = row.operator("kimono.go_to_target_pose", text="Go to Pose", icon="ARMATURE_DATA")
            op.target = ui.target
            if ui.target in settings.targets:
                target = settings.targets[ui.target]
                row = layout.row(align=True)
                row.operator("kimono.rename_example", text="Rename").target = ui.target
                row.operator("kimono.set_example_rotation", text="Set Rotation").target = ui.target
                row = layout.row(align=True)
                op = row.operator("kimono.add_example", text="Re-capture")
                op.joint, op.name = target.joint, target.name
                row.operator("kimono.simulate_examples", text="Re-simulate").example = ui.target

    def _draw_joints(self, layout, garment, settings):
        key = garment.data.shape_keys
        armature = settings.armature
        for joint in settings.joints:
            box = layout.box()
            header = box.row()
            header.label(text=joint.name, icon="BONE_DATA")
            if armature is not None:
                header.prop_search(joint, "bone", armature.data, "bones", text="")
            degrees = _degrees_from_examples(garment, joint)
            if degrees is not None:
                far = degrees > FAR_FROM_EXAMPLES
                box.label(text=f"{degrees:.0f}° from the nearest example" + (": outside the database" if far else ""),
                          icon="ERROR" if far else "NONE")
            box.prop(joint, "threshold")
            if settings.mode == "fitted":
                box.prop(joint, "power")
            row = box.row(align=True)
            row.prop(joint, "distance", text="")
            if joint.distance == "swing_twist":
                row.prop(joint, "twist_weight")
            if joint.region and joint.region not in garment.vertex_groups:
                box.label(text=f"Region {joint.region!r} is not a vertex group", icon="ERROR")
            for target in settings.targets:
                if target.joint != joint.name:
                    continue
                block = key.key_blocks.get(target.name) if key else None
                if block is None:
                    box.label(text=f"{target.name}: shape key missing", icon="ERROR")
                    continue
                row = box.row(align=True)
                row.progress(factor=max(0.0, min(1.0, block.value)), type="BAR", text=f"{target.name}  {block.value:.3f}")
                row.operator("kimono.go_to_target_pose", text="", icon="ARMATURE_DATA").target = target.name
                row.operator("kimono.remove_example", text="", icon="X").target = target.name


FAR_FROM_EXAMPLES = 15.0  # degrees: a pose this far from every example shows one example's shape, not a blend


def _degrees_from_examples(garment, joint):
    """How far the joint's bone points from its nearest example now, in degrees (None: unknown)."""
    armature = garment_model.armature_of(garment)
    examples = garment_model.examples_of(garment, joint.name)
    if armature is None or not examples or armature.pose is None or armature.pose.bones.get(joint.bone) is None:
        return None
    rotation = pose_reading.local_rotation(armature.evaluated_get(bpy.context.evaluated_depsgraph_get()), joint.bone)
    return None if rotation is None else float(coverage.nearest([rotation], examples)[0][0])


classes = (KimonoSuggestion, KimonoUIState, KIMONO_PT_garment)


def register_extra():
    bpy.types.WindowManager.kimono_ui = PointerProperty(type=KimonoUIState)


def unregister_extra():
    del bpy.types.WindowManager.kimono_ui
