"""The body's exposed skin, for the body guard to keep the garment outside of.

Where a posed body meets itself (an upper arm pressed into the side, a thigh bent into the
belly), linear blend skinning pushes one part's skin inside the other. Shrinkwrap in outside
mode reads the side of the *nearest* surface, and a garment vertex caught between the two parts
is outside the buried skin it is nearest to, so it stays inside the body. This helper object
holds the body without that skin: geometry nodes cast a ray from each body vertex along its
normal, and a vertex whose ray first meets the surface from the inside is buried and dropped,
with the ring of vertices beside it (their faces are partly buried, and a ray from the edge of a
buried patch can slip out between the two parts).
Blender evaluates it every frame, in C, before the guard (it is the guard's target); it stays
hidden, and is evaluated even so because the guard depends on it.
"""
import bpy

TREE = "KimonoExposedSkin"  # the node group; one for every body (the body is its input)
TAG, VERSION = "kimono_exposed_skin", 1  # the node group's tag, and the version of its nodes
MODIFIER = "KimonoExposedSkin"
RAY_LENGTH = 1.0  # metres: across any part of a body, so a ray from deep in a fold still gets out
NUDGE = 1e-4  # metres off the skin before the ray starts, so it does not hit its own triangle
GROW = 1  # rings of vertices dropped around the buried ones


def helper_name(body):
    return f"{body.name} Exposed Skin"


def exposed_skin(body):
    """The helper object for ``body`` (made on first use, reused after, also when the body has
    been renamed): a mesh object at the world origin whose geometry nodes give ``body``'s posed
    surface without its buried skin."""
    tree = _tree()
    socket = _body_socket(tree).identifier
    helper = next((obj for obj in bpy.data.objects if obj.modifiers.get(MODIFIER) is not None
                   and obj.modifiers[MODIFIER].get(socket) == body), None)
    if helper is None:
        name = helper_name(body)
        helper = bpy.data.objects.new(name, bpy.data.meshes.new(name))
        for collection in body.users_collection:
            collection.objects.link(helper)
    helper.hide_viewport = helper.hide_render = True
    helper.hide_select = True
    modifier = helper.modifiers.get(MODIFIER) or helper.modifiers.new(MODIFIER, "NODES")
    modifier.node_group = tree
    modifier[socket] = body
    return helper


def _body_socket(tree):
    return next(item for item in tree.interface.items_tree if item.item_type == "SOCKET" and item.in_out == "INPUT")


def _tree():
    """The node group, found by its tag (not its name, which a user may take); its nodes are
    rebuilt when a file holds an older version of them."""
    tree = next((t for t in bpy.data.node_groups if t.get(TAG) is not None), None)
    if tree is None:
        tree = bpy.data.node_groups.new(TREE, "GeometryNodeTree")
        tree.interface.new_socket("Body", in_out="INPUT", socket_type="NodeSocketObject")
        tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    if tree.get(TAG) != VERSION:
        tree.nodes.clear()
        _build(tree)
        tree[TAG] = VERSION
    return tree


def _build(tree):
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    info = nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "RELATIVE"  # the helper sits at the origin: the body's surface in world space
    link(group_in.outputs[0], info.inputs["Object"])
    body = info.outputs["Geometry"]
    position, normal = nodes.new("GeometryNodeInputPosition").outputs[0], nodes.new("GeometryNodeInputNormal").outputs[0]
    start = _vector_math(nodes, link, "MULTIPLY_ADD", normal, (NUDGE,) * 3, position)
    ray = nodes.new("GeometryNodeRaycast")
    link(body, ray.inputs["Target Geometry"])
    link(start, ray.inputs["Source Position"])
    link(normal, ray.inputs["Ray Direction"])
    ray.inputs["Ray Length"].default_value = RAY_LENGTH
    # The ray leaves the vertex's own part; meeting the next surface from behind (its normal
    # along the ray) means it runs inside another part: the vertex is buried.
    facing = _vector_math(nodes, link, "DOT_PRODUCT", ray.outputs["Hit Normal"], normal, output=1)
    buried = nodes.new("FunctionNodeBooleanMath")
    buried.operation = "AND"
    link(ray.outputs["Is Hit"], buried.inputs[0])
    link(_above_zero(nodes, link, facing), buried.inputs[1])
    # Grown by GROW rings: averaging over neighbours is above 0 wherever one of them is buried.
    grow = nodes.new("GeometryNodeBlurAttribute")
    grow.data_type = "FLOAT"
    link(buried.outputs[0], grow.inputs["Value"])
    grow.inputs["Iterations"].default_value = GROW
    drop = nodes.new("GeometryNodeDeleteGeometry")
    drop.domain = "POINT"
    link(body, drop.inputs["Geometry"])
    link(_above_zero(nodes, link, grow.outputs["Value"]), drop.inputs["Selection"])
    link(drop.outputs["Geometry"], group_out.inputs[0])


def _above_zero(nodes, link, value):
    """A Compare node: whether the float ``value`` is above 0; its output."""
    compare = nodes.new("FunctionNodeCompare")
    compare.data_type, compare.operation = "FLOAT", "GREATER_THAN"
    link(value, compare.inputs[0])
    compare.inputs[1].default_value = 0.0
    return compare.outputs["Result"]


def _vector_math(nodes, link, operation, a, b, c=None, output=0):
    """A Vector Math node on ``a``, ``b`` (and ``c``): sockets are linked, values set. Its output
    by index (0 the vector, 1 the value): by name, Blender finds only the one in use."""
    node = nodes.new("ShaderNodeVectorMath")
    node.operation = operation
    for socket, value in zip(node.inputs, (a, b, c)):
        if value is None:
            continue
        if isinstance(value, bpy.types.NodeSocket):
            link(value, socket)
        else:
            socket.default_value = value
    return node.outputs[output]
