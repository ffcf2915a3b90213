"""The tab's Add Body Guard and Remove Body Guard: thin operators over ``body_guard``."""
import bpy

from ..garment import active_with_targets
from . import parts
from .body_guard import RENDER, VIEWPORT, WAY_ITEMS, add_body_guard, guard_modifiers, remove_body_guard, selected_body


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
        garment = context.object
        if not self.body:
            self.report({"ERROR"}, "choose the body mesh the garment must stay outside of")
            return {"CANCELLED"}
        body = bpy.data.objects.get(self.body)
        if body is None:
            self.report({"ERROR"}, f"no object named {self.body!r}")
            return {"CANCELLED"}
        try:
            add_body_guard(garment, body, self.offset, self.regions_only, self.exposed_only, self.ray_test,
                           self.viewport, self.render)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        where = " in the joints' regions" if self.regions_only else ""
        if "FAST" in (self.viewport, self.render) and parts.MODIFIER not in garment.modifiers:
            self.report({"WARNING"}, f"{garment.name!r} kept outside {body.name!r}{where} by the exact guard only: "
                                     "the fast guard needs a body skinned by an Armature modifier and dressed in "
                                     "the garment")
            return {"FINISHED"}
        viewport, render = (dict((k, n) for k, n, _ in WAY_ITEMS)[w] for w in (self.viewport, self.render))
        self.report({"INFO"}, f"{garment.name!r} kept {self.offset * 1000:.1f} mm outside {body.name!r}{where}: "
                              f"{viewport.lower()} guard in the viewport, {render.lower()} in renders")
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
        remove_body_guard(context.object)
        self.report({"INFO"}, f"{context.object.name!r} has no body guard now")
        return {"FINISHED"}


classes = (KIMONO_OT_add_body_guard, KIMONO_OT_remove_body_guard)
