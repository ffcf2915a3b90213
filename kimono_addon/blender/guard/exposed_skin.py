"""The body's exposed skin, for the body guard to keep the garment outside of.

Where a posed body meets itself (an upper arm pressed into the side, a thigh bent into the
belly), linear blend skinning pushes one part's skin inside the other. Shrinkwrap in outside
mode reads the side of the *nearest* surface, and a garment vertex caught between the two parts
is outside the buried skin it is nearest to, so it stays inside the body. This helper object
holds the body without that skin: geometry nodes cast a ray from each body vertex along its
normal, and a vertex whose ray first meets the surface from the inside is buried and dropped,
with the two rings of vertices beside it (their faces are partly buried, a ray from the edge of
a buried patch can slip out between the two parts, and cloth pushed out of skin at the edge of a
patch would land in the other part).
Blender evaluates it every frame, in C, before the guard (it is the guard's target); it stays
hidden, and is evaluated even so because the guard depends on it.
"""
import bpy

from .. import compat
from . import node_groups

TREE = "KimonoExposedSkin"  # the node group; one for every body (the body is its input)
TAG, VERSION = "kimono_exposed_skin", 2  # the node group's tag, and the version of its nodes
MODIFIER = "KimonoExposedSkin"
RAY_LENGTH = 1.0  # metres: across any part of a body, so a ray from deep in a fold still gets out
NUDGE = 1e-4  # metres off the skin before the ray starts, so it does not hit its own triangle
GROW = 2  # rings of vertices dropped around the buried ones


def helper_name(body):
    return f"{body.name} Exposed Skin"


def is_helper(obj):
    return obj.modifiers.get(MODIFIER) is not None


def exposed_skin(body):
    """The helper object for ``body`` (made on first use, reused after, also when the body has
    been renamed): a mesh object at the world origin whose geometry nodes give ``body``'s posed
    surface without its buried skin."""
    tree = node_groups.tagged_tree(TREE, TAG, VERSION, [("Body", "NodeSocketObject")], _build)
    socket = node_groups.input_identifier(tree, "Body")
    helper = next((obj for obj in bpy.data.objects
                   if is_helper(obj) and compat.modifier_input(obj.modifiers[MODIFIER], socket) == body),
                  None)
    if helper is None:
        name = helper_name(body)
        helper = bpy.data.objects.new(name, bpy.data.meshes.new(name))
        for collection in body.users_collection:
            collection.objects.link(helper)
    helper.hide_viewport = helper.hide_render = True
    helper.hide_select = True
    modifier = helper.modifiers.get(MODIFIER) or helper.modifiers.new(MODIFIER, "NODES")
    modifier.node_group = tree
    compat.set_modifier_input(modifier, socket, body)
    return helper


def _build(tree):
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    # The helper sits at the origin: the body's surface in world space.
    body = node_groups.object_geometry(nodes, group_in.outputs["Body"])
    position, normal = nodes.new("GeometryNodeInputPosition").outputs[0], nodes.new("GeometryNodeInputNormal").outputs[0]
    start = node_groups.vector_math(nodes, "MULTIPLY_ADD", normal, (NUDGE,) * 3, position)
    ray = node_groups.set_inputs(nodes.new("GeometryNodeRaycast"), body)
    link(start, ray.inputs["Source Position"])
    link(normal, ray.inputs["Ray Direction"])
    ray.inputs["Ray Length"].default_value = RAY_LENGTH
    # The ray leaves the vertex's own part; meeting the next surface from behind (its normal
    # along the ray) means it runs inside another part: the vertex is buried.
    facing = node_groups.vector_math(nodes, "DOT_PRODUCT", ray.outputs["Hit Normal"], normal, output=1)
    buried = node_groups.boolean(nodes, "AND", ray.outputs["Is Hit"], node_groups.compare(nodes, facing, "GREATER_THAN", 0.0))
    # Grown by GROW rings: averaging over neighbours is above 0 wherever one of them is buried.
    grow = nodes.new("GeometryNodeBlurAttribute")
    grow.data_type = "FLOAT"
    link(buried, grow.inputs["Value"])
    grow.inputs["Iterations"].default_value = GROW
    drop = nodes.new("GeometryNodeDeleteGeometry")
    drop.domain = "POINT"
    link(body, drop.inputs["Geometry"])
    link(node_groups.compare(nodes, grow.outputs["Value"], "GREATER_THAN", 0.0), drop.inputs["Selection"])
    link(drop.outputs["Geometry"], group_out.inputs[0])
