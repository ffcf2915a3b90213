"""Small pieces for building the body guard's geometry node groups from Python.

A group is found by a custom property tag, not by its name (which a user may take), and its
nodes are rebuilt when a file holds an older version of them.
"""
import bpy


def new_tree(name, inputs):
    """A new geometry node group ``name`` with the ``inputs`` sockets (name, socket type) and a
    Geometry output."""
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    for socket_name, socket_type in inputs:
        tree.interface.new_socket(socket_name, in_out="INPUT", socket_type=socket_type)
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    return tree


def tagged_tree(name, tag, version, inputs, build):
    """The geometry node group tagged ``tag``: made by ``new_tree`` when missing, its nodes
    built by ``build(tree)`` unless it already holds ``version`` of them."""
    tree = next((t for t in bpy.data.node_groups if t.get(tag) is not None), None)
    if tree is None:
        tree = new_tree(name, inputs)
    if tree.get(tag) != version:
        tree.nodes.clear()
        build(tree)
        tree[tag] = version
    return tree


def input_identifier(tree, name):
    """The identifier of the group input ``name``: a modifier's inputs are keyed by it."""
    return next(item.identifier for item in tree.interface.items_tree
                if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.name == name)


def set_inputs(node, *values):
    """Link the sockets among ``values`` to ``node``'s inputs in order and set the others; None
    leaves an input as it is."""
    link = node.id_data.links.new
    for socket, value in zip(node.inputs, values):
        if value is None:
            continue
        if isinstance(value, bpy.types.NodeSocket):
            link(value, socket)
        else:
            socket.default_value = value
    return node


def vector_math(nodes, operation, a, b, c=None, output=0):
    """A Vector Math node on ``a``, ``b`` (and ``c``). Its output by index (0 the vector, 1 the
    value): by name, Blender finds only the one in use."""
    node = nodes.new("ShaderNodeVectorMath")
    node.operation = operation
    return set_inputs(node, a, b, c).outputs[output]


def math(nodes, operation, a, b=None, c=None):
    node = nodes.new("ShaderNodeMath")
    node.operation = operation
    return set_inputs(node, a, b, c).outputs[0]


def compare(nodes, value, operation, than):
    """A float Compare node: ``value`` against ``than``; its result."""
    node = nodes.new("FunctionNodeCompare")
    node.data_type, node.operation = "FLOAT", operation
    return set_inputs(node, value, than).outputs["Result"]


def boolean(nodes, operation, a, b):
    node = nodes.new("FunctionNodeBooleanMath")
    node.operation = operation
    return set_inputs(node, a, b).outputs[0]


def all_of(nodes, fields):
    """The boolean fields among ``fields`` (None left out) joined by AND; None when there are none."""
    fields = [field for field in fields if field is not None]
    if not fields:
        return None
    joined = fields[0]
    for field in fields[1:]:
        joined = boolean(nodes, "AND", joined, field)
    return joined


def switch(nodes, kind, condition, if_true, if_false):
    """A Switch node of ``kind`` (``"FLOAT"``, ``"VECTOR"``...): ``if_true`` where ``condition``."""
    node = nodes.new("GeometryNodeSwitch")
    node.input_type = kind
    return set_inputs(node, condition, if_false, if_true).outputs[0]  # its inputs: Switch, False, True


def object_geometry(nodes, obj_socket):
    """The geometry of the object in ``obj_socket``, in the modified object's space."""
    info = nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "RELATIVE"
    nodes.id_data.links.new(obj_socket, info.inputs["Object"])
    return info.outputs["Geometry"]


def named_attribute(nodes, kind, name):
    """A Named Attribute node reading ``name`` as ``kind`` (``"INT"``, ``"BOOLEAN"``...); its value."""
    node = nodes.new("GeometryNodeInputNamedAttribute")
    node.data_type = kind
    node.inputs["Name"].default_value = name
    return node.outputs[0]


def store_attribute(nodes, geometry, kind, name, value, selection=None):
    """A Store Named Attribute node writing ``value`` into the points' attribute ``name`` of
    ``kind`` (only where ``selection``, when given: the value is evaluated there alone); the
    geometry out."""
    node = nodes.new("GeometryNodeStoreNamedAttribute")
    node.data_type, node.domain = kind, "POINT"
    node.inputs["Name"].default_value = name
    link = nodes.id_data.links.new
    link(geometry, node.inputs["Geometry"])
    if selection is not None:
        link(selection, node.inputs["Selection"])
    link(value, node.inputs["Value"])
    return node.outputs[0]


def remove_attribute(nodes, geometry, name):
    """A Remove Named Attribute node taking ``name`` off ``geometry``; the geometry out."""
    node = nodes.new("GeometryNodeRemoveAttribute")
    node.inputs["Name"].default_value = name
    nodes.id_data.links.new(geometry, node.inputs["Geometry"])
    return node.outputs[0]


def sample_index(nodes, geometry, kind, field, index):
    """A Sample Index node: ``field`` (of ``kind``: ``"FLOAT_VECTOR"``, ``"INT"``...) on
    ``geometry``'s points, at point ``index``; its value."""
    link = nodes.id_data.links.new
    node = nodes.new("GeometryNodeSampleIndex")
    node.data_type, node.domain = kind, "POINT"
    link(geometry, node.inputs["Geometry"])
    link(field, node.inputs["Value"])
    link(index, node.inputs["Index"])
    return node.outputs[0]
