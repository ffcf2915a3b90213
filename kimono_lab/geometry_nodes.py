"""Geometry node pieces only the lab's what-if guards use (the add-on's are in
``kimono_addon.blender.guard.node_groups``)."""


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
