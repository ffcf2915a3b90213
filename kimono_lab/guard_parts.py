"""What-ifs around the add-on's fast guard (``kimono_addon.blender.guard.parts``: the body searched
part by part, each part's skin posed by the body's bones), measured by ``guard_parts_check``.

Beside the add-on's way (parts merged where the skin is shared, only those the garment covers,
each searching the garment vertices near its posed bounding box, twice), these vary: every
bone's part (``shared`` None) and every covered or not; each part rigid, its rest skin
parented to its bone, whose search tree Blender keeps between frames (``rigid_helpers``); the
part's nearest surface point instead of its nearest vertex (``surface``: two searches); and
which garment vertices a part searches, a boolean attribute per part on the garment
(``candidates_attribute``): every vertex, or those near the part in poses sampled once
(``find_candidates``).
"""
import math

import bpy
import numpy as np

from kimono_addon.blender import compat, scene_data
from kimono_addon.blender.guard import body_guard, node_groups, parts

MODIFIER = "KimonoBodyParts"
FIND_TREE = "KimonoBodyPartsFind"
# On the what-if's node groups: the garment (the add-on's fast guard's are tagged parts.OWNER).
# The helpers are the add-on's (parts.make_helpers): a garment has the what-if or the fast guard.
TREE_TAG, FIND_TAG = "kimono_lab_parts_of", "kimono_lab_parts_find_of"
NEAR = 0.005  # metres: a garment vertex this close to a part (or inside it) in a sampled pose is its candidate
REFINE = 1  # searches again in a rigid part, from where the skin found is
CANDIDATES = "kimono_guard_{}"  # the garment's boolean attribute of a part's candidates


def rigid_helpers(garment, body, kept):
    """The add-on's helpers' rigid kind: per part of ``kept``, the rest positions of the skin
    its bone owns, as points with attribute ``kimono_index`` (the body vertex), parented to the
    bone. A helper never deforms, so Blender keeps its search tree between frames; it stands
    where the bone would carry the skin if that skin were weighted to it alone."""
    from mathutils import Matrix

    parts.remove_helpers(garment)
    armature = parts.body_armature(body).object
    co = scene_data.vertex_positions(body.data)
    to_body = armature.matrix_world.inverted() @ body.matrix_world
    helpers = []
    for name, indices in kept:
        mesh = bpy.data.meshes.new(f"{body.name} Part {name}")
        mesh.vertices.add(len(indices))
        mesh.vertices.foreach_set("co", co[indices].ravel())
        mesh.attributes.new("kimono_index", "INT", "POINT").data.foreach_set("value", indices.astype(np.int32))
        helper = bpy.data.objects.new(mesh.name, mesh)
        for collection in body.users_collection:
            collection.objects.link(helper)
        helper.hide_viewport = helper.hide_render = helper.hide_select = True
        helper[parts.OWNER] = garment
        bone = armature.data.bones[name]
        helper.parent, helper.parent_type, helper.parent_bone = armature, "BONE", name
        # A bone's child sits at the bone's tail; at rest the helper is where the body is.
        helper.matrix_parent_inverse = (Matrix.Translation((0.0, -bone.length, 0.0)) @ bone.matrix_local.inverted()
                                        @ to_body)
        helper.matrix_basis = Matrix.Identity(4)
        helpers.append((name, helper))
    return helpers


def _nearest_rigid(nodes, helper, body, self_transform, x):
    """As ``_nearest`` for a rigid helper (``rigid_helpers``): the nearest of its points to
    ``x`` taken into its space names a body vertex, and the plane is that vertex's, posed
    (``body``: the posed body in the garment's space)."""
    link = nodes.id_data.links.new
    info = nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "ORIGINAL"  # the helper's own points: their search tree is kept
    info.inputs["Object"].default_value = helper
    inverse = nodes.new("FunctionNodeInvertMatrix")
    link(info.outputs["Transform"], inverse.inputs[0])
    into = nodes.new("FunctionNodeMatrixMultiply")
    link(inverse.outputs[0], into.inputs[0])
    link(self_transform, into.inputs[1])
    back = nodes.new("FunctionNodeInvertMatrix")
    link(into.outputs[0], back.inputs[0])
    points = info.outputs["Geometry"]
    position = nodes.new("GeometryNodeInputPosition").outputs[0]
    shift = (0.0, 0.0, 0.0)
    for step in range(1 + REFINE):
        there = nodes.new("FunctionNodeTransformPoint")
        link(node_groups.vector_math(nodes, "SUBTRACT", x, shift), there.inputs[0])
        link(into.outputs[0], there.inputs[1])
        nearest = nodes.new("GeometryNodeSampleNearest")
        nearest.domain = "POINT"
        link(points, nearest.inputs[0])
        link(there.outputs[0], nearest.inputs["Sample Position"])
        index = node_groups.named_attribute(nodes, "INT", "kimono_index")
        vertex = node_groups.sample_index(nodes, points, "INT", index, nearest.outputs[0])
        posed = node_groups.sample_index(nodes, body, "FLOAT_VECTOR", position, vertex)
        if step < REFINE:
            # How far the skin there is from where the bone alone would carry it: search again
            # from the vertex taken back by that much.
            carried = nodes.new("FunctionNodeTransformPoint")
            link(node_groups.sample_index(nodes, points, "FLOAT_VECTOR", position, nearest.outputs[0]), carried.inputs[0])
            link(back.outputs[0], carried.inputs[1])
            shift = node_groups.vector_math(nodes, "SUBTRACT", posed, carried.outputs[0])
    normal = node_groups.sample_index(nodes, body, "FLOAT_VECTOR", nodes.new("GeometryNodeInputNormal").outputs[0], vertex)
    return parts.fits(nodes, x, posed, normal)


def _self_transform(nodes):
    info = nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "ORIGINAL"
    nodes.id_data.links.new(nodes.new("GeometryNodeSelfObject").outputs[0], info.inputs["Object"])
    return info.outputs["Transform"]


def _part_geometry(nodes, helper):
    """The part's posed skin, in the garment's space."""
    info = nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "RELATIVE"
    info.inputs["Object"].default_value = helper
    return info.outputs["Geometry"]


def _searches(nodes, body, helpers, surface, rigid):
    """Per part, (name, function of ``x`` giving ``parts.nearest_vertex``'s three fields, the
    part's posed skin or None): ``parts.push_out``'s searches."""
    if not rigid:
        search = _nearest_surface if surface else parts.nearest_vertex
        geometry = [(name, _part_geometry(nodes, helper)) for name, helper in helpers]
        return [(name, lambda x, part=part: search(nodes, part, x), part) for name, part in geometry]
    posed = nodes.new("GeometryNodeObjectInfo")
    posed.transform_space = "RELATIVE"
    posed.inputs["Object"].default_value = body
    self_transform = _self_transform(nodes)
    return [(name, lambda x, helper=helper: _nearest_rigid(nodes, helper, posed.outputs["Geometry"], self_transform, x),
             None) for name, helper in helpers]


def _nearest_surface(nodes, part, x):
    link = nodes.id_data.links.new
    nearest = node_groups.set_inputs(nodes.new("GeometryNodeProximity"), part)
    nearest.target_element = "FACES"
    link(x, nearest.inputs[1])
    outward = nodes.new("GeometryNodeSampleNearestSurface")
    outward.data_type = "FLOAT_VECTOR"
    link(part, outward.inputs["Mesh"])
    link(nodes.new("GeometryNodeInputNormal").outputs[0], outward.inputs["Value"])
    link(x, outward.inputs["Sample Position"])
    # Normalised: between the corners of a smooth face the interpolated normal is shorter.
    normal = node_groups.vector_math(nodes, "NORMALIZE", outward.outputs[0], None)
    return parts.fits(nodes, x, nearest.outputs["Position"], normal)


def candidates_attribute(name):
    """The garment's boolean attribute of the candidates of bone ``name``'s part."""
    return CANDIDATES.format(name)


def guard_tree(garment, body, helpers, surface=False, rigid=False, boxed=False, passes=1):
    """The what-if's node group (``parts.push_out``) on the part ``helpers``: a part searches
    its candidates (``candidates_attribute``), with ``boxed`` only those near its posed
    bounding box, ``passes`` times."""
    tree = parts.node_tree(garment, f"{MODIFIER} {garment.name}", TREE_TAG)
    nodes = tree.nodes

    def step(search, part):
        return lambda nodes, geometry, offset, selection: parts.push(nodes, geometry, offset, search, part, selection)

    steps = [(name, step(search, part if boxed else None))
             for name, search, part in _searches(nodes, body, helpers, surface, rigid)]
    return parts.push_out(tree, steps, passes,
                          lambda name: node_groups.named_attribute(nodes, "BOOLEAN", candidates_attribute(name)))


def find_tree(garment, body, helpers, surface=False, rigid=False):
    """The node group that finds candidates: every garment vertex searched in every part, and
    per part whether it is behind the plane of the part's nearest point or within ``NEAR`` of
    it, stored in the part's candidates attribute (read back by ``find_candidates``)."""
    tree = parts.node_tree(garment, f"{FIND_TREE} {garment.name}", FIND_TAG)
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    geometry = group_in.outputs["Geometry"]
    for name, search, _part_geometry in _searches(nodes, body, helpers, surface, rigid):
        distance, _normal, fits = search(nodes.new("GeometryNodeInputPosition").outputs[0])
        near = node_groups.boolean(nodes, "AND", node_groups.compare(nodes, distance, "LESS_THAN", NEAR),
                                   fits)
        geometry = node_groups.store_attribute(nodes, geometry, "BOOLEAN", candidates_attribute(name), near)
    link(geometry, group_out.inputs[0])
    return tree


def _add_last(garment, name, tree):
    modifier = garment.modifiers.get(name) or garment.modifiers.new(name, "NODES")
    modifier.node_group = tree
    body_guard.to_last(garment, modifier)
    return modifier


def sampled_poses(armature, count, seed=0, swing=math.radians(100.0)):
    """``count`` poses of ``armature``'s deforming bones: each a random turn of up to
    ``swing`` about a random axis from its rest (seeded). With a bone's limits unknown, wide
    turns put every part near every garment vertex it can reach, and more."""
    rng = np.random.default_rng(seed)
    names = [b.name for b in armature.pose.bones if b.bone.use_deform]
    poses = []
    for _ in range(count):
        axes = rng.normal(size=(len(names), 3))
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        angles = rng.uniform(0.0, swing, len(names)) * rng.uniform(0.0, 1.0, len(names)) ** 0.5
        half = angles[:, None] / 2
        poses.append(dict(zip(names, np.concatenate([np.cos(half), axes * np.sin(half)], axis=1))))
    return poses


def find_candidates(garment, body, helpers, poses, surface=False, rigid=False):
    """Per part, the garment vertices that came near it (``NEAR``) in any of ``poses`` (bone
    name -> quaternion; the current pose, too), the garment's keys driven for each: written as
    the garment's boolean attributes (``candidates_attribute``). The armature's pose is put
    back. Returns the number of candidates per part."""
    from kimono_addon.blender.drive import runtime

    armature = garment.kimono.armature
    finder = find_tree(garment, body, helpers, surface, rigid)
    modifier = _add_last(garment, FIND_TREE, finder)
    saved = {b.name: (b.rotation_mode, tuple(b.rotation_quaternion)) for b in armature.pose.bones}
    found = np.zeros((len(helpers), len(garment.data.vertices)), dtype=bool)
    buffer = np.zeros(len(garment.data.vertices), dtype=bool)
    try:
        for pose in [{}, *poses]:
            for name, rotation in pose.items():
                bone = armature.pose.bones[name]
                bone.rotation_mode = "QUATERNION"
                bone.rotation_quaternion = rotation
            depsgraph = bpy.context.evaluated_depsgraph_get()
            depsgraph.update()
            runtime.drive_from_pose(garment, depsgraph)
            depsgraph.update()
            mesh = garment.evaluated_get(depsgraph).data
            for row, (name, _helper) in enumerate(helpers):
                mesh.attributes[candidates_attribute(name)].data.foreach_get("value", buffer)
                found[row] |= buffer
    finally:
        garment.modifiers.remove(modifier)
        bpy.data.node_groups.remove(finder)
        for name, (mode, quaternion) in saved.items():
            bone = armature.pose.bones[name]
            bone.rotation_mode, bone.rotation_quaternion = mode, quaternion
        bpy.context.view_layer.update()
    for row, (name, _helper) in enumerate(helpers):
        _write_candidates(garment, name, found[row])
    return {name: int(found[row].sum()) for row, (name, _helper) in enumerate(helpers)}


def _write_candidates(garment, name, values):
    """Part ``name``'s candidates attribute on the garment, made again with ``values``."""
    attribute = garment.data.attributes.get(candidates_attribute(name))
    if attribute is not None:
        garment.data.attributes.remove(attribute)
    garment.data.attributes.new(candidates_attribute(name), "BOOLEAN", "POINT").data.foreach_set("value", values)


def add(garment, body, offset=0.003, surface=False, poses=None, seed=0, rigid=False, shared=None, covered_only=False,
        boxed=False, passes=1):
    """The what-if guard on ``garment`` against ``body``: the part helpers (``rigid`` or
    skinned; merged by ``shared``, only the parts the garment covers with ``covered_only``),
    the candidates (every garment vertex in every part when ``poses`` is None, else those
    found in that many sampled poses) and the modifier (``guard_tree``), last in the stack.
    Returns the modifier and the number of candidates per part."""
    armature = garment.kimono.armature
    if armature is None:
        raise ValueError("the garment has no armature: its parts follow the armature's bones")
    kept = parts.parts(garment, body, shared, covered_only)
    helpers = (rigid_helpers if rigid else parts.make_helpers)(garment, body, kept)
    if poses is None:
        every = np.ones(len(garment.data.vertices), dtype=bool)
        for name, _helper in helpers:
            _write_candidates(garment, name, every)
        counts = {name: len(every) for name, _helper in helpers}
    else:
        counts = find_candidates(garment, body, helpers, sampled_poses(armature, poses, seed), surface, rigid)
    modifier = _add_last(garment, MODIFIER, guard_tree(garment, body, helpers, surface, rigid, boxed, passes))
    compat.set_modifier_input(modifier, node_groups.input_identifier(modifier.node_group, "Offset"), offset)
    garment.update_tag()
    return modifier, counts


def remove(garment):
    """The what-if guard off ``garment``: its modifier, node group, attributes and helpers."""
    modifier = garment.modifiers.get(MODIFIER)
    if modifier is not None:
        garment.modifiers.remove(modifier)
    for tree in [t for t in bpy.data.node_groups if t.get(TREE_TAG) == garment]:
        bpy.data.node_groups.remove(tree)
    for attribute in [a for a in garment.data.attributes if a.name.startswith(CANDIDATES.format(""))]:
        garment.data.attributes.remove(attribute)
    parts.remove_helpers(garment)
