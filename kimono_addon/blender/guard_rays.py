"""The body guard's ray test: garment vertices the Shrinkwrap left inside the body, found by
counting crossings and moved out.

Shrinkwrap in outside mode takes a vertex for inside when it is behind the *nearest* face of its
target. Against the exposed skin that fails where the nearest face is at the rim of a dropped
patch, or in the crease between two parts, and faces away from a vertex that is inside. This
step asks the body itself: a ray from each garment vertex, along the garment's normal (out of
the body, through few of its parts), is followed across the body's skin, and a vertex is inside
when the ray leaves the body more often than it enters it (for a closed body that overlaps
itself, the number of parts around the vertex). Those vertices move out past the nearest point
of the guard's target, along its normal. A geometry nodes modifier after the Shrinkwrap:
Blender evaluates it every frame, in C.
"""
from . import node_groups

TREE = "KimonoBodyGuardRays"
TAG, VERSION = "kimono_guard_rays", 2
MODIFIER = "KimonoBodyGuardRays"
CROSSINGS = 12  # surfaces a ray is followed through: most leave the body in 2-4, through it 9
RAY_LENGTH = 4.0  # metres: beyond any human body
NUDGE = 1e-5  # metres past a hit before the next cast: far below the 2 mm that matters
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
    modifier[ids["Body"]], modifier[ids["Target"]], modifier[ids["Offset"]] = body, target, offset
    modifier[ids["Weight"]] = 1.0
    modifier[ids["Weight"] + "_use_attribute"] = bool(vertex_group)
    modifier[ids["Weight"] + "_attribute_name"] = vertex_group
    garment.update_tag()
    return modifier


def _build(tree):
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    tree.interface.items_tree["Weight"].default_value = 1.0
    body = node_groups.object_geometry(nodes, group_in.outputs["Body"])
    target = node_groups.object_geometry(nodes, group_in.outputs["Target"])
    geometry, crossings = _crossings(nodes, group_in.outputs["Geometry"], body)
    moved = nodes.new("GeometryNodeSetPosition")
    link(geometry, moved.inputs["Geometry"])
    link(node_groups.boolean(nodes, "AND", node_groups.compare(nodes, crossings, "GREATER_THAN", 0.5),
                             node_groups.compare(nodes, group_in.outputs["Weight"], "GREATER_THAN", 0.0)),
         moved.inputs["Selection"])
    # Set Position evaluates the position only where selected: the searches behind it run for
    # the vertices inside alone.
    link(_out_past_target(nodes, body, target, group_in.outputs["Offset"]), moved.inputs["Position"])
    link(moved.outputs[0], group_out.inputs[0])


def _crossings(nodes, geometry, body):
    """Per vertex, how many more times a ray along its normal leaves ``body`` than enters it:
    a repeat zone, one cast per crossing. The zone's geometry, and the count (a field)."""
    link = nodes.id_data.links.new
    position, normal = nodes.new("GeometryNodeInputPosition").outputs[0], nodes.new("GeometryNodeInputNormal").outputs[0]
    begin, end = nodes.new("GeometryNodeRepeatInput"), nodes.new("GeometryNodeRepeatOutput")
    begin.pair_with_output(end)
    end.repeat_items.new("VECTOR", "Origin")
    end.repeat_items.new("INT", "Crossings")
    begin.inputs["Iterations"].default_value = CROSSINGS
    link(geometry, begin.inputs["Geometry"])
    link(position, begin.inputs["Origin"])
    ray = node_groups.set_inputs(nodes.new("GeometryNodeRaycast"), body)
    link(begin.outputs["Origin"], ray.inputs["Source Position"])
    link(normal, ray.inputs["Ray Direction"])
    ray.inputs["Ray Length"].default_value = RAY_LENGTH
    hit = ray.outputs["Is Hit"]
    # +1 where the ray leaves through the skin (its normal along the ray), -1 where it enters.
    leaving = node_groups.math(nodes, "SIGN", node_groups.vector_math(nodes, "DOT_PRODUCT", ray.outputs["Hit Normal"],
                                                                      normal, output=1))
    crossed = node_groups.math(nodes, "ADD", node_groups.math(nodes, "MULTIPLY", leaving, hit), begin.outputs["Crossings"])
    link(crossed, end.inputs["Crossings"])
    # Past the hit; with no hit, the rest of the way is clear: past the ray's end.
    link(node_groups.switch(nodes, "VECTOR", hit,
                 node_groups.vector_math(nodes, "MULTIPLY_ADD", normal, (NUDGE,) * 3, ray.outputs["Hit Position"]),
                 node_groups.vector_math(nodes, "MULTIPLY_ADD", normal, (RAY_LENGTH,) * 3, begin.outputs["Origin"])),
         end.inputs["Origin"])
    link(begin.outputs["Geometry"], end.inputs["Geometry"])
    return end.outputs["Geometry"], end.outputs["Crossings"]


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
    link(node_groups.vector_math(nodes, "MULTIPLY_ADD", unit, (NUDGE,) * 3, point), ahead.inputs["Source Position"])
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
