"""The tab's Add Body Guard and Remove Body Guard: one call each into ``pipeline.guard``."""
import bpy

from ..garment import active_with_targets
from ..pipeline import guard as guard_step
from .body_guard import RENDER, VIEWPORT, WAY_ITEMS, guard_modifiers, selected_body


class KIMONO_OT_add_body_guard(bpy.types.Operator):
    """Keep the garment out of the body after the skinning: a fast guard searching the body part by
    part for the viewport, and an exact one (a Shrinkwrap against the body's exposed skin and a
    ray test) for renders"""

    bl_idname = "kimono.add_body_guard"
    bl_label = "Add Body Guard"
    bl_options = {"REGISTER", "UNDO"}

    body: bpy.props.StringProperty(name="Body", description="The body mesh the garment must stay outside of")
    offset: bpy.props.FloatProperty(name="Offset", default=0.003, min=0.0, soft_max=0.02, unit="LENGTH",
                                    description="Distance outside the body a vertex that was inside is moved to")
    regions_only: bpy.props.BoolProperty(name="Regions Only", default=False,
                                         description="Only the vertices of the joints' regions (the sleeves): "
                                                     "cheaper, but the legs then pass through the skirt")
    exposed_only: bpy.props.BoolProperty(name="Exposed Skin Only", default=True,
                                         description="Guard against the body without the skin buried where it meets "
                                                     "itself (an arm pressed into the side), so that cloth caught "
                                                     "between the two is pushed out of both; a ray per body vertex "
                                                     "each frame")
    ray_test: bpy.props.BoolProperty(name="Ray Test", default=True,
                                     description="Then move out what is still inside the body, found by following a "
                                                 "ray from each garment vertex across the body's skin: catches cloth "
                                                 "in creases and where the body meets itself; a ray walk per garment "
                                                 "vertex each frame")
    viewport: bpy.props.EnumProperty(name="Viewport", items=WAY_ITEMS, default=VIEWPORT,
                                     description="The guard evaluated in the viewport and in playback")
    render: bpy.props.EnumProperty(name="Renders", items=WAY_ITEMS, default=RENDER,
                                   description="The guard applied in renders")

    @classmethod
    def poll(cls, context):
        return active_with_targets(context) is not None

    def invoke(self, context, event):
        # From the tab: the body is the other selected mesh, if there is one; the dialog shows it.
        if not self.body:
            self.body = getattr(selected_body(context.object, context.selected_objects), "name", "")
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        layout = self.layout
        layout.prop_search(self, "body", context.scene, "objects")
        for name in ("viewport", "render", "offset", "regions_only"):
            layout.prop(self, name)
        column = layout.column(heading="Exact Guard")
        for name in ("exposed_only", "ray_test"):
            column.prop(self, name)

    def execute(self, context):
        try:
            message, warning = guard_step.add_body_guard(context.object, self.body, self.offset, self.regions_only,
                                                         self.exposed_only, self.ray_test, self.viewport, self.render)
        except ValueError as error:  # the pipeline's refusals, and body_guard's
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"WARNING" if warning else "INFO"}, message)
        return {"FINISHED"}


class KIMONO_OT_remove_body_guard(bpy.types.Operator):
    """Take the body guard off the garment: its modifiers, its vertex group, and its exposed-skin
    helper when no other garment's guard uses it"""

    bl_idname = "kimono.remove_body_guard"
    bl_label = "Remove Body Guard"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.object is not None and bool(guard_modifiers(context.object))

    def execute(self, context):
        self.report({"INFO"}, guard_step.remove_body_guard(context.object))
        return {"FINISHED"}


classes = (KIMONO_OT_add_body_guard, KIMONO_OT_remove_body_guard)
