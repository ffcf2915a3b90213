"""The body guard: keeps the garment out of the body with Blender's own modifiers, evaluated every
frame in C. Two ways, both made, each switched on where it is wanted (``set_ways``):

- *Exact*: a Shrinkwrap (outside mode) against the body's exposed skin (``exposed_skin``), then a
  geometry nodes ray test for what is still inside (``rays``). It searches the whole posed body.
- *Fast*: the body searched part by part (``parts``), a few times cheaper; on extreme poses it
  leaves a few vertices inside. It needs a body skinned by an Armature modifier.

By default the fast guard plays in the viewport and the exact one is applied in renders.
"""
import bpy
import numpy as np

from .. import compat, scene_data
from .. import garment as garment_model
from . import exposed_skin, parts, rays

GUARD = "KimonoBodyGuard"  # the Shrinkwrap modifier's name and its vertex group's
# The ways, as the tab's and the operator's choices (identifier, name, description).
WAY_ITEMS = [("FAST", "Fast", "The body searched part by part: a few times cheaper than the exact guard; on "
                             "extreme poses a few vertices stay inside (needs a body skinned by an Armature "
                             "modifier whose other modifiers keep its vertices)"),
             ("EXACT", "Exact", "A Shrinkwrap and a ray test against the whole posed body: none measured deeper "
                                "than 2 mm inside, many times the cost of the keys"),
             ("OFF", "Off", "No body guard")]
WAYS = tuple(item[0] for item in WAY_ITEMS)
VIEWPORT, RENDER = "FAST", "EXACT"  # the defaults: fast where it plays, exact in renders


def add_body_guard(garment, body, offset=0.003, regions_only=False, exposed_only=True, ray_test=True,
                   viewport=VIEWPORT, render=RENDER):
    """Keep the garment out of ``body``, the exact way and, when the body is skinned by an
    Armature modifier, the fast way (``parts``), both after the skinning; ``viewport`` and
    ``render`` say which is evaluated where (``set_ways``).

    The exact way: a Shrinkwrap modifier after the skinning, nearest
    surface point, *outside* mode (only vertices inside the body move, to ``offset`` outside),
    on the whole garment or limited to the joints' regions (vertex group ``KimonoBodyGuard``:
    1 where any joint region is > 0; cheaper, but legs then walk through the skirt). With
    ``exposed_only`` its target is the body without the skin buried where the body meets itself
    (``exposed_skin``), else the body itself. With ``ray_test``, a geometry nodes modifier after
    it moves out what is still inside the body by a count of ray crossings (``rays``).
    Blender evaluates them natively every frame; returns the Shrinkwrap."""
    if body is None or body.type != "MESH":
        raise ValueError("the body must be a mesh object")
    if body == garment:
        raise ValueError("the body must be another object than the garment")
    for way in (viewport, render):
        if way not in WAYS:
            raise ValueError(f"a guard's way is one of {', '.join(WAYS)}, not {way!r}")
    try:  # before anything is changed
        kept = parts.parts(garment, body)
    except ValueError:
        kept = None  # no fast guard: the body is not skinned, or the garment covers none of it
    group_name = ""
    if regions_only:
        regions = [j.region for j in garment_model.joints_of(garment) if j.region]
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
        modifiers.append(rays.add_ray_test(garment, body, modifier.target, offset, group_name))
    elif rays.MODIFIER in garment.modifiers:
        garment.modifiers.remove(garment.modifiers[rays.MODIFIER])
    parts.remove_parts_guard(garment)
    if kept is not None:
        modifiers.append(parts.add_parts_guard(garment, body, offset, group_name, kept))
    # After the Armature modifier: the body is posed, so must the garment be.
    for guard in modifiers:
        to_last(garment, guard)
    set_ways(garment, viewport, render)
    return modifier


def exact_modifiers(garment):
    return [m for m in garment.modifiers if m.name in (GUARD, rays.MODIFIER)]


def set_ways(garment, viewport=VIEWPORT, render=RENDER):
    """Which of the garment's guards Blender evaluates in the viewport (and in playback) and
    which in renders: ``"FAST"``, ``"EXACT"`` or ``"OFF"``, the modifiers' own switches. Where
    the garment has no fast guard (its body is not skinned), ``"FAST"`` is the exact one."""
    fast = garment.modifiers.get(parts.MODIFIER)
    for flag, way in (("show_viewport", viewport), ("show_render", render)):
        if way == "FAST" and fast is None:
            way = "EXACT"
        for modifier in exact_modifiers(garment):
            setattr(modifier, flag, way == "EXACT")
        if fast is not None:
            setattr(fast, flag, way == "FAST")


def ways(garment):
    """(viewport, render): which guard is evaluated where (``set_ways``); ``"OFF"`` for none."""
    fast, exact = garment.modifiers.get(parts.MODIFIER), exact_modifiers(garment)

    def way(flag):
        if fast is not None and getattr(fast, flag):
            return "FAST"
        return "EXACT" if exact and all(getattr(m, flag) for m in exact) else "OFF"

    return way("show_viewport"), way("show_render")


def to_last(garment, modifier):
    """Move ``modifier`` to the end of ``garment``'s stack (where it is, if it is there)."""
    if list(garment.modifiers).index(modifier) != len(garment.modifiers) - 1:
        with bpy.context.temp_override(object=garment):
            bpy.ops.object.modifier_move_to_index(modifier=modifier.name, index=len(garment.modifiers) - 1)


def switch_body_guard(garment, body, on=True, regions_only=False, exposed_only=True, ray_test=True):
    """Switch the garment's exact guard in the viewport, made before by ``add_body_guard`` (with
    its ray test and, for ``regions_only``, its vertex group), between settings without
    rebuilding it, the fast guard off there: for measuring one setting against another."""
    fast = garment.modifiers.get(parts.MODIFIER)
    if fast is not None:
        fast.show_viewport = False
    shrinkwrap = garment.modifiers[GUARD]
    shrinkwrap.show_viewport = on
    shrinkwrap.vertex_group = GUARD if regions_only else ""
    shrinkwrap.target = exposed_skin.exposed_skin(body) if exposed_only else body
    ray_test_modifier = rays.add_ray_test(garment, body, shrinkwrap.target, shrinkwrap.offset, shrinkwrap.vertex_group)
    ray_test_modifier.show_viewport = on and ray_test
    return shrinkwrap


def guard_modifiers(garment):
    """The garment's body guard modifiers (the exact guard's Shrinkwrap and ray test, the fast
    guard's), those it has."""
    return [m for m in garment.modifiers if m.name in (GUARD, rays.MODIFIER, parts.MODIFIER)]


def remove_body_guard(garment):
    """Take ``garment``'s body guard off: its modifiers, its vertex group, the fast guard's
    helpers, and its exposed-skin helper unless another object's guard still uses it. False
    when it had none."""
    guard = guard_modifiers(garment)
    helpers = {obj for m in guard for obj in _objects_used(m) if exposed_skin.is_helper(obj)}
    parts.remove_parts_guard(garment)
    for modifier in exact_modifiers(garment):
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
