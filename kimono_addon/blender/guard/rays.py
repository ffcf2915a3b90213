"""The body guard's ray test: garment vertices the Shrinkwrap left inside the body, found by
counting crossings and moved out.

Shrinkwrap in outside mode takes a vertex for inside when it is behind the *nearest* face of its
target. Against the exposed skin that fails where the nearest face is at the rim of a dropped
patch, or in the crease between two parts, and faces away from a vertex that is inside. This
step asks the body itself: a ray from each garment vertex, along the garment's normal (out of
the body, through few of its parts; the other way where that meets the skin from outside), is
followed across the body's skin, and a vertex is inside when the ray leaves the body more often
than it enters it (for a closed body that overlaps itself, the number of parts around the
vertex). Those vertices move out past the nearest point of the guard's target, along its
normal. A geometry nodes modifier after the Shrinkwrap: Blender evaluates it every frame, in C.
"""
from .. import compat
from . import node_groups

TREE = "KimonoBodyGuardRays"
TAG, VERSION = "kimono_guard_rays", 4
MODIFIER = "KimonoBodyGuardRays"
CROSSINGS_ATTRIBUTE = "kimono_guard_crossings"  # while the modifier runs: the count where guarded
# Casts a ray is followed through. Turned away from the body where it first meets it from
# outside, a ray hardly ever crosses the skin more than 8 times; one that does is counted as far
# as its 8th crossing.
CROSSINGS = 8
RAY_LENGTH = 4.0  # metres: beyond any human body
# Metres past a hit before the next cast. Skinning squeezes the skin into folds whose two
# sides are a few micrometres apart, and a longer nudge would step over a crossing.
NUDGE = 1e-6
SKIP = 1e-4  # metres: a hit this close on the skin crossed last is that skin again
LIFT = 1e-5  # metres off the skin before a ray from a point on it starts
# Metres: the farthest a vertex is taken out through another part (about a thigh's thickness).
# A ray that slips through a crack in the skin can report a part 35 cm long, and the vertex
# would leap across the body.
MAX_EXIT = 0.1
INPUTS = [("Geometry", "NodeSocketGeometry"), ("Body", "NodeSocketObject"), ("Target", "NodeSocketObject"),
          ("Offset", "NodeSocketFloat"), ("Weight", "NodeSocketFloat")]


def add_ray_test(garment, body, target, offset, vertex_group=""):
    """The ray test modifier on ``garment`` (made or updated): vertices inside ``body`` move
    ``offset`` out past ``target``'s nearest point; only where ``vertex_group`` is above 0, when
    one is given."""
    tree = node_groups.tagged_tree(TREE, TAG, VERSION, INPUTS, _build)
    modifier = garment.modifiers.get(MODIFIER) or garment.modifiers.new(MODIFIER, "NODES")
    modifier.node_group = tree
    modifier.show_viewport = modifier.show_render = True
    ids = {name: node_groups.input_identifier(tree, name) for name, _ in INPUTS[1:]}
    for name, value in (("Body", body), ("Target", target), ("Offset", offset), ("Weight", 1.0)):
        compat.set_modifier_input(modifier, ids[name], value)
    compat.set_modifier_input_attribute(modifier, ids["Weight"], vertex_group)
    garment.update_tag()
    return modifier


def _build(tree):
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    tree.interface.items_tree["Weight"].default_value = 1.0
    body = node_groups.object_geometry(nodes, group_in.outputs["Body"])
    target = node_groups.object_geometry(nodes, group_in.outputs["Target"])
    geometry, crossings = _crossings(nodes, group_in.outputs["Geometry"], body)
    # The count stored where the weight is above 0 only: Store Named Attribute evaluates its
    # value where selected, so the rays are cast from the guarded vertices alone (a field
    # combined with the weight would cast them from every vertex).
    counted = node_groups.store_attribute(nodes, geometry, "INT", CROSSINGS_ATTRIBUTE, crossings,
                                          node_groups.compare(nodes, group_in.outputs["Weight"], "GREATER_THAN", 0.0))
    moved = nodes.new("GeometryNodeSetPosition")
    link(counted, moved.inputs["Geometry"])
    link(node_groups.compare(nodes, node_groups.named_attribute(nodes, "INT", CROSSINGS_ATTRIBUTE), "GREATER_THAN", 0.5),
         moved.inputs["Selection"])
    # Set Position evaluates the position only where selected: the searches behind it run for
    # the vertices inside alone.
    link(_out_past_target(nodes, body, target, group_in.outputs["Offset"]), moved.inputs["Position"])
    link(node_groups.remove_attribute(nodes, moved.outputs[0], CROSSINGS_ATTRIBUTE), group_out.inputs[0])


def _crossings(nodes, geometry, body):
    """Per vertex, how many more times a ray leaves ``body`` than enters it: a repeat zone, one
    cast per crossing. The zone's geometry, and the count (a field).

    The ray goes along the vertex's normal. Where the first cast meets the skin from outside (a
    layer of cloth facing the body: a sleeve's inner side), the walk starts again the other way:
    the count is the same either way, and a ray that would cross the body from side to side,
    each cast a costly one, usually meets nothing."""
    link = nodes.id_data.links.new
    position, normal = nodes.new("GeometryNodeInputPosition").outputs[0], nodes.new("GeometryNodeInputNormal").outputs[0]
    crossing, after, hit_normal = _cast(nodes, body, position, normal)
    turn = node_groups.compare(nodes, crossing, "LESS_THAN", 0.0)
    backwards = node_groups.vector_math(nodes, "SCALE", normal, None)
    backwards.node.inputs["Scale"].default_value = -1.0
    direction = node_groups.switch(nodes, "VECTOR", turn, backwards, normal)
    begin, end = nodes.new("GeometryNodeRepeatInput"), nodes.new("GeometryNodeRepeatOutput")
    begin.pair_with_output(end)
    starts = (("VECTOR", "Origin", node_groups.switch(nodes, "VECTOR", turn, position, after)),
              ("INT", "Crossings", node_groups.switch(nodes, "INT", turn, 0, crossing)),
              ("VECTOR", "Last", node_groups.switch(nodes, "VECTOR", turn, (0.0, 0.0, 0.0), hit_normal)))
    for kind, name, value in starts:
        end.repeat_items.new(kind, name)
        link(value, begin.inputs[name])
    begin.inputs["Iterations"].default_value = CROSSINGS
    link(geometry, begin.inputs["Geometry"])
    crossing, after, last = _cast(nodes, body, begin.outputs["Origin"], direction, begin.outputs["Last"])
    link(node_groups.math(nodes, "ADD", crossing, begin.outputs["Crossings"]), end.inputs["Crossings"])
    link(after, end.inputs["Origin"])
    link(last, end.inputs["Last"])
    link(begin.outputs["Geometry"], end.inputs["Geometry"])
    return end.outputs["Geometry"], end.outputs["Crossings"]


def _cast(nodes, body, origin, direction, last=None):
    """One cast from ``origin``: the skin it crossed, +1 where it leaves (the skin's normal
    along the ray), -1 where it enters and 0 where it crossed none; where the next cast starts;
    and the normal of the skin crossed (``last`` where it crossed none). A hit on the skin
    crossed last (``last``), within ``SKIP``, is that skin again, met by a ray grazing it: not a
    crossing."""
    link = nodes.id_data.links.new
    ray = node_groups.set_inputs(nodes.new("GeometryNodeRaycast"), body)
    link(origin, ray.inputs["Source Position"])
    link(direction, ray.inputs["Ray Direction"])
    ray.inputs["Ray Length"].default_value = RAY_LENGTH
    hit, normal = ray.outputs["Is Hit"], ray.outputs["Hit Normal"]
    crossed, crossed_normal = hit, normal
    if last is not None:
        again = node_groups.boolean(nodes, "AND", node_groups.compare(
            nodes, node_groups.vector_math(nodes, "DISTANCE", normal, last, output=1), "LESS_THAN", 1e-6),
            node_groups.compare(nodes, ray.outputs["Hit Distance"], "LESS_THAN", SKIP))
        crossed = node_groups.boolean(nodes, "AND", hit, node_groups.boolean(nodes, "NOT", again, None))
        crossed_normal = node_groups.switch(nodes, "VECTOR", crossed, normal, last)
    leaving = node_groups.math(nodes, "SIGN", node_groups.vector_math(nodes, "DOT_PRODUCT", normal, direction, output=1))
    # Past the hit, also one not counted; with no hit, the rest of the way is clear: past the ray's end.
    after = node_groups.switch(nodes, "VECTOR", hit,
                               node_groups.vector_math(nodes, "MULTIPLY_ADD", direction, (NUDGE,) * 3,
                                                       ray.outputs["Hit Position"]),
                               node_groups.vector_math(nodes, "MULTIPLY_ADD", direction, (RAY_LENGTH,) * 3, origin))
    return node_groups.math(nodes, "MULTIPLY", leaving, crossed), after, crossed_normal


def _out_past_target(nodes, body, target, offset):
    """Where a vertex inside goes: from the target's nearest point along its normal, ``offset``
    far; or, where that normal meets skin first (an arm resting on the side, the cloth caught
    between), half way to it; or, where it meets skin from behind (the point is inside another
    part), ``offset`` past where it leaves that part when that is within ``MAX_EXIT``, else on
    the point itself."""
    link = nodes.id_data.links.new
    nearest = node_groups.set_inputs(nodes.new("GeometryNodeProximity"), target)
    nearest.target_element = "FACES"
    point = nearest.outputs["Position"]
    outward = nodes.new("GeometryNodeSampleNearestSurface")
    outward.data_type = "FLOAT_VECTOR"
    link(target, outward.inputs["Mesh"])
    link(nodes.new("GeometryNodeInputNormal").outputs[0], outward.inputs["Value"])
    # Normalised: between the corners of a smooth face the interpolated normal is shorter.
    unit = node_groups.vector_math(nodes, "NORMALIZE", outward.outputs[0], None)
    ahead = node_groups.set_inputs(nodes.new("GeometryNodeRaycast"), body)
    link(node_groups.vector_math(nodes, "MULTIPLY_ADD", unit, (LIFT,) * 3, point), ahead.inputs["Source Position"])
    link(unit, ahead.inputs["Ray Direction"])
    ahead.inputs["Ray Length"].default_value = RAY_LENGTH
    hit = ahead.outputs["Is Hit"]
    facing = node_groups.vector_math(nodes, "DOT_PRODUCT", ahead.outputs["Hit Normal"], unit, output=1)
    behind = node_groups.boolean(nodes, "AND", hit, node_groups.compare(nodes, facing, "GREATER_THAN", 0.0))
    from_behind = node_groups.boolean(nodes, "AND", behind,
                                      node_groups.compare(nodes, ahead.outputs["Hit Distance"], "LESS_THAN", MAX_EXIT))
    room = node_groups.switch(nodes, "FLOAT", hit,
                   node_groups.math(nodes, "MINIMUM", node_groups.math(nodes, "MULTIPLY", ahead.outputs["Hit Distance"], 0.5),
                                    offset), offset)
    # The point inside a part too thick to cross: any step along the normal goes deeper into
    # it, so the vertex stays on the point (kept skin is buried only at the rim of a patch,
    # where the two parts meet: shallowly).
    room = node_groups.switch(nodes, "FLOAT", behind, 0.0, room)
    start = node_groups.switch(nodes, "VECTOR", from_behind, ahead.outputs["Hit Position"], point)
    scaled = node_groups.vector_math(nodes, "SCALE", unit, None)
    link(node_groups.switch(nodes, "FLOAT", from_behind, offset, room), scaled.node.inputs["Scale"])
    return node_groups.vector_math(nodes, "ADD", start, scaled)
