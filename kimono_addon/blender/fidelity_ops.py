"""Automatic thresholds and powers: per joint, the value that minimises the leave-one-out error
of its examples in key space (``kimono_addon.core.fidelity.auto_thresholds`` and
``auto_powers``); automatic regions, split anew where they overlap by the same leave-one-out
(``fidelity.auto_regions``); and the body guard."""
import bpy
import numpy as np

from ..core import fidelity
from . import compat, exposed_skin, guard_rays, runtime, scene_data
from .operators import garment_with_targets


def key_space(garment, database):
    """Rest-space key offsets ``(K, V, 3)`` in database order and ``{joint: region weights}``."""
    keys = garment.data.shape_keys.key_blocks
    basis = scene_data.key_positions(keys[0])
    deltas = np.stack([scene_data.key_positions(keys[t.name]) - basis for t in database.targets])
    names = [j.region for j in database.joints]
    columns = scene_data.group_weights(garment, names)
    return deltas, {j.name: columns[:, i] for i, j in enumerate(database.joints)}


def choose_thresholds(garment, apply=True):
    """Pick every joint's threshold for ``garment`` (and set them when ``apply``): the
    ``fidelity.auto_thresholds`` result, per joint."""
    return _choose(garment, fidelity.auto_thresholds, "threshold", apply)


def choose_powers(garment, apply=True):
    """Pick every joint's power of mode ``fitted`` (and set them when ``apply``): the
    ``fidelity.auto_powers`` result, per joint. The mode itself is left as it is."""
    return _choose(garment, fidelity.auto_powers, "power", apply)


def choose_regions(garment, apply=True):
    """Split the joints' regions anew where they overlap (and write their vertex groups when
    ``apply``): the ``fidelity.auto_regions`` result, over the joints whose region group exists."""
    database = _database_with_keys(garment)
    deltas, weights = key_space(garment, database)
    with_groups = [j for j in database.joints if j.region and j.region in garment.vertex_groups]
    groups = [j.region for j in with_groups]
    shared = sorted({g for g in groups if groups.count(g) > 1})
    if shared:
        raise ValueError(f"joints share the region vertex group {', '.join(shared)}: give each joint its own")
    chosen = fidelity.auto_regions(database, deltas, {j.name: weights[j.name] for j in with_groups})
    if apply:
        for joint in with_groups:
            scene_data.set_group_weights(garment, joint.region, chosen["weights"][joint.name])
        garment.update_tag()
    return chosen


def _database_with_keys(garment):
    database = runtime.database_of(garment)
    shape_keys = garment.data.shape_keys
    missing = [t.name for t in database.targets if shape_keys is None or t.name not in shape_keys.key_blocks]
    if missing:
        raise ValueError(f"shape keys missing for targets: {', '.join(missing)}")
    return database


def _choose(garment, fit, key, apply):
    database = _database_with_keys(garment)
    deltas, weights = key_space(garment, database)
    chosen = fit(database, deltas, weights)
    if apply:
        for joint in garment.kimono.joints:
            if joint.name in chosen:
                setattr(joint, key, chosen[joint.name][key])
    return chosen


def describe_regions(chosen):
    if chosen["error_mm"] is None:
        return "kept: no region vertex groups"
    return (f"{chosen['overlapping']} vertices in more than one region split anew "
            f"(leave-one-out {chosen['current_error_mm']:.2f} -> {chosen['error_mm']:.2f} mm)")


def describe(chosen):
    parts = []
    for name, c in chosen.items():
        key = "threshold" if "threshold" in c else "power"
        if c["error_mm"] is None:
            parts.append(f"{name} {c[key]:.4g} (kept: fewer than two examples or no region)")
        else:
            parts.append(f"{name} {c['current']:.4g} -> {c[key]:.4g} "
                         f"(leave-one-out {c['current_error_mm']:.2f} -> {c['error_mm']:.2f} mm)")
    return "; ".join(parts)


GUARD = "KimonoBodyGuard"  # the Shrinkwrap modifier's name and its vertex group's


def add_body_guard(garment, body, offset=0.003, regions_only=False, exposed_only=True, ray_test=True):
    """Keep the garment out of ``body``: a Shrinkwrap modifier after the skinning, nearest
    surface point, *outside* mode (only vertices inside the body move, to ``offset`` outside),
    on the whole garment or limited to the joints' regions (vertex group ``KimonoBodyGuard``:
    1 where any joint region is > 0; cheaper, but legs then walk through the skirt). With
    ``exposed_only`` its target is the body without the skin buried where the body meets itself
    (``exposed_skin``), else the body itself. With ``ray_test``, a geometry nodes modifier after
    it moves out what is still inside the body by a count of ray crossings (``guard_rays``).
    Blender evaluates both natively every frame; returns the Shrinkwrap."""
    if body is None or body.type != "MESH":
        raise ValueError("the body must be a mesh object")
    if body == garment:
        raise ValueError("the body must be another object than the garment")
    group_name = ""
    if regions_only:
        regions = [j.region for j in garment.kimono.joints if j.region]
        weights = scene_data.group_weights(garment, regions)
        if weights.size == 0 or not np.any(weights > 0):
            raise ValueError("the garment's joints have no region vertex groups to limit the guard to")
        scene_data.set_group_weights(garment, GUARD, (weights > 0).any(axis=1).astype(float))
        group_name = GUARD
    elif GUARD in garment.vertex_groups:  # an earlier guard's, on the regions only
        garment.vertex_groups.remove(garment.vertex_groups[GUARD])
    modifier = garment.modifiers.get(GUARD) or garment.modifiers.new(GUARD, "SHRINKWRAP")
    modifier.target = exposed_skin.exposed_skin(body) if exposed_only else body
    modifier.wrap_method = "NEAREST_SURFACEPOINT"
    modifier.wrap_mode = "OUTSIDE"
    modifier.offset = offset
    modifier.vertex_group = group_name
    modifier.show_viewport = modifier.show_render = True
    modifiers = [modifier]
    if ray_test:
        modifiers.append(guard_rays.add_ray_test(garment, body, modifier.target, offset, group_name))
    elif guard_rays.MODIFIER in garment.modifiers:
        garment.modifiers.remove(garment.modifiers[guard_rays.MODIFIER])
    # After the Armature modifier: the body is posed, so must the garment be.
    for guard in modifiers:
        if list(garment.modifiers).index(guard) != len(garment.modifiers) - 1:
            with bpy.context.temp_override(object=garment):
                bpy.ops.object.modifier_move_to_index(modifier=guard.name, index=len(garment.modifiers) - 1)
    return modifier


def switch_body_guard(garment, body, on=True, regions_only=False, exposed_only=True, ray_test=True):
    """Switch the garment's body guard, made before by ``add_body_guard`` (with its ray test and,
    for ``regions_only``, its vertex group), between settings without rebuilding it: for
    measuring one setting against another."""
    shrinkwrap = garment.modifiers[GUARD]
    shrinkwrap.show_viewport = on
    shrinkwrap.vertex_group = GUARD if regions_only else ""
    shrinkwrap.target = exposed_skin.exposed_skin(body) if exposed_only else body
    rays = guard_rays.add_ray_test(garment, body, shrinkwrap.target, shrinkwrap.offset, shrinkwrap.vertex_group)
    rays.show_viewport = on and ray_test
    return shrinkwrap


def guard_modifiers(garment):
    """The garment's body guard modifiers (its Shrinkwrap and its ray test), those it has."""
    return [m for m in garment.modifiers if m.name in (GUARD, guard_rays.MODIFIER)]


def remove_body_guard(garment):
    """Take ``garment``'s body guard off: its two modifiers, its vertex group, and its
    exposed-skin helper unless another object's guard still uses it. False when it had none."""
    guard = guard_modifiers(garment)
    helpers = {obj for m in guard for obj in _objects_used(m) if exposed_skin.is_helper(obj)}
    for modifier in guard:
        garment.modifiers.remove(modifier)
    group = garment.vertex_groups.get(GUARD)
    if group is not None:
        garment.vertex_groups.remove(group)
    for helper in helpers:
        if not any(helper in _objects_used(m) for obj in bpy.data.objects for m in obj.modifiers):
            mesh = helper.data
            bpy.data.objects.remove(helper)
            if mesh.users == 0:
                bpy.data.meshes.remove(mesh)
    garment.update_tag()
    return bool(guard)


def _objects_used(modifier):
    """The objects a modifier points at: a Shrinkwrap's target, a geometry nodes modifier's
    object inputs."""
    if modifier.type == "SHRINKWRAP":
        return {modifier.target} - {None}
    if modifier.type == "NODES":
        return {value for value in compat.modifier_inputs(modifier).values() if isinstance(value, bpy.types.Object)}
    return set()


def selected_body(garment, selected):
    """The one selected mesh other than ``garment`` (the usual pick: garment active, body
    selected too), else None."""
    others = [o for o in selected if o is not garment and o.type == "MESH"]
    return others[0] if len(others) == 1 else None


class KIMONO_OT_add_body_guard(bpy.types.Operator):
    """Keep the garment out of the body: a Shrinkwrap modifier (outside mode) against the body's
    exposed skin after the skinning, then a ray test for what is still inside"""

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

    @classmethod
    def poll(cls, context):
        return garment_with_targets(context) is not None

    def invoke(self, context, event):
        # From the tab: the body is the other selected mesh, if there is one; the dialog shows it.
        if not self.body:
            self.body = getattr(selected_body(context.object, context.selected_objects), "name", "")
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        layout = self.layout
        layout.prop_search(self, "body", context.scene, "objects")
        for name in ("offset", "regions_only", "exposed_only", "ray_test"):
            layout.prop(self, name)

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
            add_body_guard(garment, body, self.offset, self.regions_only, self.exposed_only, self.ray_test)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{garment.name!r} kept {self.offset * 1000:.1f} mm outside {body.name!r}"
                              + (" in the joints' regions" if self.regions_only else "")
                              + "; it costs far more per frame than the shape keys: for fast playback switch "
                                "Body Guard in Viewport off (renders still apply it)")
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


class _ChooseOperator:
    bl_options = {"REGISTER", "UNDO"}
    choose = None
    describe = staticmethod(describe)

    @classmethod
    def poll(cls, context):
        return garment_with_targets(context) is not None

    def execute(self, context):
        try:
            chosen = type(self).choose(context.object)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, type(self).describe(chosen))
        return {"FINISHED"}


class KIMONO_OT_auto_thresholds(_ChooseOperator, bpy.types.Operator):
    """Set each joint's threshold to the value that predicts its examples best when each is left out in turn"""

    bl_idname = "kimono.auto_thresholds"
    bl_label = "Automatic Thresholds"
    choose = staticmethod(choose_thresholds)


class KIMONO_OT_auto_regions(_ChooseOperator, bpy.types.Operator):
    """Where joint regions overlap (an elbow's inside its shoulder's), split each vertex's weight
    between them anew, as best predicts each example when it is left out in turn"""

    bl_idname = "kimono.auto_regions"
    bl_label = "Automatic Regions"
    choose = staticmethod(choose_regions)
    describe = staticmethod(describe_regions)


class KIMONO_OT_auto_powers(_ChooseOperator, bpy.types.Operator):
    """Set each joint's Shape-Aware power to the value that predicts its examples best when each is left out in turn"""

    bl_idname = "kimono.auto_powers"
    bl_label = "Automatic Powers"
    choose = staticmethod(choose_powers)


classes = (KIMONO_OT_auto_thresholds, KIMONO_OT_auto_powers, KIMONO_OT_auto_regions, KIMONO_OT_add_body_guard,
           KIMONO_OT_remove_body_guard)
