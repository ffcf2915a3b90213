"""The tab's example operators: Simulate Examples, Add Example at Current Pose, Add Joint, the
edits, Suggest Next Pose and Export Database; each one call into ``pipeline.examples`` (Simulate
Examples, modal, steps its ``ExampleRun`` from a timer)."""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ...core import example_poses
from ...core.joints import DEFAULT_THRESHOLD
from .. import garment as garment_model
from ..pipeline import PipelineError, Progress
from ..pipeline import examples as examples_step
from . import cloth, part


def _joints(self, context):
    garment = garment_model.active(context)
    names = [j.name for j in garment_model.joints_of(garment)] if garment is not None else []
    return [(n, n, "") for n in names] or [("", "(no joints)", "")]


class KIMONO_OT_simulate_examples(bpy.types.Operator):
    """Simulate the garment into poses of one joint with Blender's cloth (the body as collider) and keep each
    settled shape as that joint's example. Esc stops, keeping the examples already made"""

    bl_idname = "kimono.simulate_examples"
    bl_label = "Simulate Examples"
    bl_options = {"REGISTER", "UNDO"}

    joint: EnumProperty(name="Joint", items=_joints)
    poses: EnumProperty(name="Poses", default="ANGLES", items=[
        ("ANGLES", "Angles About an Axis", "The joint's bone turned about one of its local axes by each angle"),
        ("GRID", "Grid of Directions", "Bone directions every Step degrees up to the largest swing, with twists"),
        ("CURRENT", "Current Pose", "The joint bone's pose now"),
        ("FRAMES", "Frames of the Action", "The joint bone's pose at frames of the armature's action"),
    ])
    axis: EnumProperty(name="Axis", items=[(a, a, "") for a in "XYZ"], default="X")
    angles: StringProperty(name="Angles", default="20, 40, 60", description="Degrees, separated by commas")
    grid_step: FloatProperty(name="Step", default=30.0, min=1.0, max=180.0, description="Degrees between directions")
    max_swing: FloatProperty(name="Largest Swing", default=120.0, min=0.0, max=180.0)
    twists: StringProperty(name="Twists", default="0", description="Degrees about the bone, separated by commas")
    frame_start: IntProperty(name="Start", default=1)
    frame_end: IntProperty(name="End", default=48)
    frame_step: IntProperty(name="Step", default=8, min=1)
    body: StringProperty(name="Body", description="The body mesh the cloth collides with")
    pins: StringProperty(name="Pin Groups", description="Vertex groups held in place (collar, obi), separated by commas")
    quality: EnumProperty(name="Quality", default="draft", items=[
        ("draft", "Draft", "Fewer substeps and a quicker settle: for trying poses"),
        ("final", "Final", "The substeps and settle the sample kimono's examples were made with"),
    ])
    from_nearest: BoolProperty(name="Start From Nearest Example", default=False,
                               description="Start each simulation from the settled shape of the joint's nearest "
                                           "example instead of the rest drape: the cloth travels and settles less")
    whole_garment: BoolProperty(name="Whole Garment", default=False,
                                description="Simulate the whole garment as cloth. Off: only the joint's region and "
                                            "the Margin around it, whose edge follows the skinning; an example "
                                            "keeps only its region's shape, so this is as good and several "
                                            "times faster")
    margin: FloatProperty(name="Margin", default=part.MARGIN, min=0.0, soft_max=1.0, subtype="DISTANCE", unit="LENGTH",
                          description="How much of the garment around the joint's region is simulated with it, "
                                      "measured along the cloth")
    close_contact: BoolProperty(name="Close Contact", default=False,
                                description="For poses with a part of the body close to another, such as an arm "
                                            "hanging by the torso: the body's collision is 1 mm thin with a light "
                                            "grip, so the cloth can pass between them. The cloth may come nearer "
                                            "the body")
    example: StringProperty(name="Example", description="Simulate this example again at its own pose (the "
                                                       "other pose settings are not used)")
    redo: BoolProperty(name="Redo Existing", default=False,
                       description="Simulate again the poses that already have an example (else they are skipped)")

    _timer = None

    @classmethod
    def poll(cls, context):
        return garment_model.active_with_joints(context) is not None

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "joint")
        layout.prop(self, "poses")
        if self.poses == "ANGLES":
            layout.prop(self, "axis")
            layout.prop(self, "angles")
        elif self.poses == "GRID":
            layout.prop(self, "grid_step")
            layout.prop(self, "max_swing")
            layout.prop(self, "twists")
        elif self.poses == "FRAMES":
            row = layout.row(align=True)
            row.prop(self, "frame_start")
            row.prop(self, "frame_end")
            row.prop(self, "frame_step")
        layout.prop_search(self, "body", context.scene, "objects")
        layout.prop(self, "pins")
        layout.prop(self, "quality")
        preset = cloth.QUALITY[self.quality]
        numbers = layout.box().column(align=True)
        distance = cloth.CLOSE_CONTACT["distance"] if self.close_contact else preset.distance
        numbers.label(text=f"{preset.substeps} cloth and {preset.collision_substeps} collision substeps, "
                           f"collision distance {distance * 1000:.0f} mm")
        numbers.label(text=f"pose reached in {preset.move_frames} frames, settled below {preset.settle_mm:g} mm a frame "
                           f"(at most {preset.hold_frames} frames)")
        row = layout.row()
        row.prop(self, "whole_garment")
        sub = row.row()
        sub.active = not self.whole_garment
        sub.prop(self, "margin")
        layout.prop(self, "close_contact")
        layout.prop(self, "from_nearest")
        layout.prop(self, "redo")
        layout.label(text="On a left-right symmetric garment, simulate one side and Mirror the other", icon="INFO")

    def _plan(self, context):
        request = {"kind": self.poses, "axis": self.axis, "angles": self.angles, "grid_step": self.grid_step,
                   "max_swing": self.max_swing, "twists": self.twists,
                   "frames": (self.frame_start, self.frame_end, self.frame_step)}
        pins = [p.strip() for p in self.pins.split(",") if p.strip()]
        plan = examples_step.plan_examples(context.object, self.joint, request, self.body, pins, self.redo, self.example)
        self.joint = plan.joint
        if plan.repeated:
            self.report({"WARNING"}, f"{plan.repeated} of the poses repeat another within {example_poses.REPEAT_DEG:g}°: "
                                     "each pose is simulated once")
        return plan

    def execute(self, context):
        if not bpy.app.background and context.window is not None:  # in the UI: frame by frame, progress, Esc
            return self.execute_modal(context)
        # Headless, or from a script: every example, then one report.
        try:
            plan = self._plan(context)
            examples_step.simulate_all(context.object, plan, self.quality, self.from_nearest, self._margin(),
                                       close=self.close_contact)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{len(plan.examples)} examples simulated for {self.joint}")
        return {"FINISHED"}

    def invoke(self, context, event):
        if not self.body:
            others = [o for o in context.selected_objects if o is not context.object and o.type == "MESH"]
            self.body = others[0].name if len(others) == 1 else ""
        return context.window_manager.invoke_props_dialog(self)

    def modal(self, context, event):
        if event.type == "ESC":
            return self._finish(context, cancelled=True)
        if event.type != "TIMER":
            return {"RUNNING_MODAL"}
        try:
            self._run.step()
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return self._finish(context, cancelled=True)
        return {"RUNNING_MODAL"} if self._run.left else self._finish(context)

    def _margin(self):
        return None if self.whole_garment else self.margin

    def _finish(self, context, cancelled=False):
        self._run.close()  # puts the scene back as it was
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)
        kept = f"{len(self._run.made)} of {self._run.total} examples made for {self.joint}"
        self.report({"WARNING" if cancelled else "INFO"}, ("stopped: " if cancelled else "") + kept)
        return {"FINISHED"} if self._run.made else {"CANCELLED"}

    def check(self, context):
        return True

    def execute_modal(self, context):
        try:
            plan = self._plan(context)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        if not plan.examples:
            self.report({"INFO"}, "every pose has an example already (tick Redo Existing to simulate them again)")
            return {"CANCELLED"}
        status = context.workspace.status_text_set
        progress = Progress("simulate", len(plan.examples), show=lambda line: status(line + "  (Esc stops)"))
        self._run = examples_step.ExampleRun(context.object, plan, self.quality, self.from_nearest, self._margin(),
                                             progress, close=self.close_contact)
        self._timer = context.window_manager.event_timer_add(0.01, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}


class KIMONO_OT_add_example(bpy.types.Operator):
    """Keep a shape of the garment as the joint's example at the armature's current pose"""

    bl_idname = "kimono.add_example"
    bl_label = "Add Example at Current Pose"
    bl_options = {"REGISTER", "UNDO"}

    joint: EnumProperty(name="Joint", items=_joints)
    source: EnumProperty(name="Shape From", default="EVALUATED", items=[
        ("EVALUATED", "The Garment as It Looks", "Its evaluated shape: every modifier, a Cloth one run by hand too"),
        ("OBJECT", "Another Mesh", "A mesh object with the garment's vertex count (an import from a simulator)"),
        ("SHAPE_KEY", "A Shape Key", "One of the garment's shape keys, sculpted at the current pose"),
    ])
    shape_object: StringProperty(name="Mesh", description="The mesh holding the shape, posed like the garment")
    shape_key: StringProperty(name="Shape Key", description="The sculpted shape key (kept as it is, in rest space)")
    name: StringProperty(name="Name", description="The example's name (empty: proposed from the pose)")

    @classmethod
    def poll(cls, context):
        return garment_model.active_with_joints(context) is not None

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        layout = self.layout
        for prop in ("joint", "source"):
            layout.prop(self, prop)
        if self.source == "OBJECT":
            layout.prop_search(self, "shape_object", context.scene, "objects")
        elif self.source == "SHAPE_KEY" and context.object.data.shape_keys:
            layout.prop_search(self, "shape_key", context.object.data.shape_keys, "key_blocks")
        layout.prop(self, "name")

    def execute(self, context):
        try:
            name = examples_step.add_example_at_pose(context.object, self.joint, self.source, self.shape_object,
                                                     self.shape_key, self.name)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"example {name!r} of {self.joint} added at the current pose")
        return {"FINISHED"}


class KIMONO_OT_add_joint(bpy.types.Operator):
    """Add a joint that drives the garment's examples: its bone, and a region generated from the skin weights
    (or the vertex group of the joint's name, if there is one)"""

    bl_idname = "kimono.add_joint"
    bl_label = "Add Joint"
    bl_options = {"REGISTER", "UNDO"}

    name: StringProperty(name="Name", default="ShoulderLeft", description="The joint's name, e.g. ShoulderLeft")
    bone: StringProperty(name="Bone", description="The bone whose rotation drives the joint's examples")
    threshold: FloatProperty(name="Threshold", default=DEFAULT_THRESHOLD, min=1e-4, max=1.0)

    @classmethod
    def poll(cls, context):
        garment = garment_model.active(context)
        return garment is not None and garment_model.armature_of(garment) is not None

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        self.layout.prop(self, "name")
        self.layout.prop_search(self, "bone", garment_model.armature_of(context.object).data, "bones")
        self.layout.prop(self, "threshold")

    def execute(self, context):
        try:
            examples_step.add_joint(context.object, self.name, self.bone, self.threshold)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"joint {self.name} driven by {self.bone!r}; its region is the group {self.name!r}")
        return {"FINISHED"}


class _EditExample:
    bl_options = {"REGISTER", "UNDO"}
    target: StringProperty(name="Example", description="The example (shape key) to edit")

    @classmethod
    def poll(cls, context):
        return garment_model.active_with_targets(context) is not None

    def execute(self, context):
        try:
            message = self.edit(context.object)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, message)
        return {"FINISHED"}


class KIMONO_OT_remove_example(_EditExample, bpy.types.Operator):
    """Remove the example: its shape key and its entry in the database"""

    bl_idname = "kimono.remove_example"
    bl_label = "Remove Example"

    def edit(self, garment):
        examples_step.remove_example(garment, self.target)
        return f"example {self.target!r} removed"


class KIMONO_OT_rename_example(_EditExample, bpy.types.Operator):
    """Rename the example and its shape key"""

    bl_idname = "kimono.rename_example"
    bl_label = "Rename Example"
    new_name: StringProperty(name="New Name")

    def invoke(self, context, event):
        self.new_name = self.new_name or self.target
        return context.window_manager.invoke_props_dialog(self)

    def edit(self, garment):
        examples_step.rename_example(garment, self.target, self.new_name)
        return f"example {self.target!r} is {self.new_name!r} now"


class KIMONO_OT_set_example_rotation(_EditExample, bpy.types.Operator):
    """The example stands for its joint's current pose from now on (its shape is kept)"""

    bl_idname = "kimono.set_example_rotation"
    bl_label = "Set Rotation to Current Pose"

    def edit(self, garment):
        joint = examples_step.set_example_rotation(garment, self.target)
        return f"example {self.target!r} stands for {joint}'s current pose"


class KIMONO_OT_suggest_next_pose(bpy.types.Operator):
    """List the frames of the armature's action where the joint is farthest from every example, distinct from
    each other: where one more example helps most. Each can then be simulated with one click"""

    bl_idname = "kimono.suggest_next_pose"
    bl_label = "Suggest Next Pose"
    bl_options = {"REGISTER"}

    joint: EnumProperty(name="Joint", items=_joints)
    count: IntProperty(name="Suggestions", default=3, min=1, max=20)
    separation: FloatProperty(name="Apart", default=15.0, min=1.0, max=90.0,
                              description="Degrees the suggestions keep from each other and from the examples")
    frame_step: IntProperty(name="Every", default=1, min=1, description="Read every this many frames of the scene")

    @classmethod
    def poll(cls, context):
        return garment_model.active_with_joints(context) is not None

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        scene = context.scene
        try:
            found = examples_step.suggest_next_poses(context.object, self.joint, range(
                scene.frame_start, scene.frame_end + 1, self.frame_step), self.count, self.separation)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        ui = context.window_manager.kimono_ui
        ui.suggestions.clear()
        for frame, degrees, _ in found:
            item = ui.suggestions.add()
            item.joint, item.frame, item.degrees = self.joint, frame, degrees
        if not found:
            self.report({"INFO"}, f"every frame is within {self.separation:.0f} degrees of an example of {self.joint}")
        else:
            self.report({"INFO"}, f"{self.joint}: weakest at " + ", ".join(f"frame {f} ({d:.0f} degrees)" for f, d, _ in found))
        return {"FINISHED"}


class KIMONO_OT_export_database(bpy.types.Operator):
    """Write the garment's joints and examples as a delivery the importer reads: manifest.json and one .obj.gz
    per example"""

    bl_idname = "kimono.export_database"
    bl_label = "Export Database"
    bl_options = {"REGISTER"}

    directory: StringProperty(name="Folder", subtype="DIR_PATH", description="A new or empty folder for the delivery")
    space: EnumProperty(name="Shapes", default="posed", items=[
        ("posed", "Posed", "Each shape as the garment hangs at its example's pose (as Marvelous Designer and CLO "
                           "deliver them)"),
        ("rest", "Rest", "Each shape in the rest pose's space, as the shape keys hold it"),
    ])
    overwrite: BoolProperty(name="Replace", default=False,
                            description="Use a folder that holds other files: replace only the delivery's own files in it")

    @classmethod
    def poll(cls, context):
        return garment_model.active_with_targets(context) is not None

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        if not self.directory:
            self.report({"ERROR"}, "choose the folder to export to")
            return {"CANCELLED"}
        try:
            path = examples_step.export_database(context.object, self.directory, self.space, self.overwrite)
        except PipelineError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"wrote {len(garment_model.targets_of(context.object))} examples and {path}")
        return {"FINISHED"}


classes = (KIMONO_OT_add_joint, KIMONO_OT_simulate_examples, KIMONO_OT_add_example, KIMONO_OT_remove_example,
           KIMONO_OT_rename_example, KIMONO_OT_set_example_rotation, KIMONO_OT_suggest_next_pose,
           KIMONO_OT_export_database)
