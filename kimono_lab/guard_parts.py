"""What-if for issue 20: the body guard as one search per part of the body, the part's skin
deformed by its own bones.

The add-on's guard (``kimono_addon.blender.guard.body_guard``) searches the whole posed body,
and Blender builds that search's tree again every frame: most of its cost. Here the body is cut
into overlapping parts, one per bone (the skin it owns: ``part_points``; with ``shared``, a
bone whose skin its parent shares is in its parent's part), and only the parts the garment
covers are kept (``covered``). Each part is a helper object holding that skin and the body's
Armature modifier, so that it is posed exactly as the body is (``part_helpers``), or, rigid,
its rest skin parented to its bone, whose search tree is kept between frames
(``rigid_helpers``). A geometry nodes modifier after the garment's skinning takes, per part,
the part's nearest vertex (or, with ``surface``, its nearest surface point: two searches) and
moves a garment vertex behind its plane out along its normal (``_fits`` says when the plane
answers). Where two parts press into each other each is searched alone, so the buried skin of
one does not hide the other.

Which garment vertices are searched in a part is a boolean attribute per part on the garment
(``candidates_attribute``): every vertex, or those near the part in poses sampled once
(``find_candidates``); with ``boxed``, of those only the ones near the posed part's bounding
box. Not shipped: measured by ``guard_parts_check``.
"""
import math

import bpy
import numpy as np

from kimono_addon.blender import compat, scene_data
from kimono_addon.blender.guard import body_guard, node_groups

from .geometry_nodes import sample_index

MODIFIER = "KimonoBodyParts"
TREE = "KimonoBodyParts"
FIND_TREE = "KimonoBodyPartsFind"
TAG = "kimono_body_parts"  # on the node groups and the helpers: the body's name
OWN = 0.35  # a bone owns the skin it weighs at least this much, and the skin it weighs most
MIN_POINTS = 20  # a bone owning less skin has no part (its skin is in its neighbours')
NEAR = 0.005  # metres: a garment vertex this close to a part (or inside it) in a sampled pose is its candidate
# A point inside a part is about along the normal of the part's nearest point: off to the side
# of it by at most ASIDE (the skin's vertices are about 1 cm apart) and ASIDE_SLOPE of its depth.
# 1 cm left more inside, 2.5 cm pushed more out that was not (CMU 01_01, every vertex searched).
ASIDE, ASIDE_SLOPE = 0.015, 0.5
BOX_MARGIN = 0.01  # metres: a boxed search takes the candidates this near the part's posed bounding box
REFINE = 1  # searches again in a rigid part, from where the skin found is
MAX_DEPTH = 0.12  # metres: half a body's depth; deeper behind a part is beyond it
START = "kimono_guard_start"  # the positions before the first pass, for the passes after it
CANDIDATES = "kimono_guard_{}"  # the garment's boolean attribute of a part's candidates


def part_points(body, armature, shared=None):
    """The body's parts: per deforming bone of ``armature`` owning at least ``MIN_POINTS`` of
    the body's vertices (a weight of at least ``OWN``, or its largest), the bone's name and the
    indices of its vertices. Parts overlap where the skin is shared. With ``shared``, a bone
    that shares more than that fraction of its skin with its parent (weighs at least 0.2 there)
    is in its parent's part: the torso's chain, the shoulders, the neck and the hands in the
    sample body, whose skin no one bone carries."""
    names = [g.name for g in body.vertex_groups]
    weights = scene_data.group_weights(body, names)
    if weights.size == 0:
        return []
    largest = weights.argmax(axis=1)
    bones = armature.data.bones
    owned = {name: (weights[:, column] >= OWN) | ((largest == column) & (weights[:, column] > 0))
             for column, name in enumerate(names) if name in bones and bones[name].use_deform}

    column_of = {name: column for column, name in enumerate(names)}

    def root(name):
        bone = bones[name]
        while shared is not None and bone.parent is not None and bone.parent.name in owned:
            mine = owned[bone.name]
            if (mine & (weights[:, column_of[bone.parent.name]] >= 0.2)).sum() <= shared * max(mine.sum(), 1):
                break
            bone = bone.parent
        return bone.name

    merged = {}
    for name, mask in owned.items():
        top = root(name)
        merged[top] = merged.get(top, np.zeros(len(weights), dtype=bool)) | mask
    return [(name, np.flatnonzero(mask)) for name, mask in merged.items() if mask.sum() >= MIN_POINTS]


def covered(body, garment, parts, reach=0.05, share=0.2):
    """The ``parts`` (``part_points``) the garment covers: at least ``share`` of their skin
    within ``reach`` of a garment vertex, both at rest. A kimono leaves the head, the feet
    and the fingers out."""
    from mathutils import Vector
    from mathutils.kdtree import KDTree

    to_body = body.matrix_world.inverted() @ garment.matrix_world
    tree = KDTree(len(garment.data.vertices))
    for vertex in garment.data.vertices:
        tree.insert(to_body @ vertex.co, vertex.index)
    tree.balance()
    skin = [v.co for v in body.data.vertices]
    kept = []
    for name, indices in parts:
        near = sum(1 for i in indices if tree.find(Vector(skin[i]))[2] <= reach)
        if near >= share * len(indices):
            kept.append((name, indices))
    return kept


def part_helpers(body, armature, shared=None, garment=None):
    """The helper objects of ``body``'s parts (made or remade): per part, a copy of the body's
    mesh keeping the vertices the bone owns, deformed by the body's armature as the body is.
    Returns [(bone name, helper)]."""
    import bmesh

    remove_helpers(body)
    skinning = next((m for m in body.modifiers if m.type == "ARMATURE" and m.object == armature), None)
    if skinning is None:
        raise ValueError(f"'{body.name}' has no Armature modifier of '{armature.name}': its parts follow that armature")
    helpers = []
    parts = part_points(body, armature, shared)
    for name, indices in (parts if garment is None else covered(body, garment, parts)):
        part = body.data.copy()
        part.name = f"{body.name} Part {name}"
        keep = np.zeros(len(part.vertices), dtype=bool)
        keep[indices] = True
        if part.shape_keys is not None:
            part.shape_keys.user_clear()
        mesh = bmesh.new()
        mesh.from_mesh(part)
        mesh.verts.ensure_lookup_table()
        bmesh.ops.delete(mesh, geom=[v for v, k in zip(mesh.verts, keep) if not k], context="VERTS")
        mesh.to_mesh(part)
        mesh.free()
        helper = _helper_object(body, part)
        helper.parent, helper.parent_type = body.parent, body.parent_type
        helper.parent_bone = body.parent_bone
        helper.matrix_parent_inverse = body.matrix_parent_inverse.copy()
        helper.matrix_basis = body.matrix_basis.copy()
        for group in body.vertex_groups:
            helper.vertex_groups.new(name=group.name)
        deform = helper.modifiers.new("Armature", "ARMATURE")
        for setting in ("object", "use_deform_preserve_volume", "use_multi_modifier", "use_bone_envelopes",
                        "use_vertex_groups"):
            setattr(deform, setting, getattr(skinning, setting))
        helpers.append((name, helper))
    return helpers


def rigid_helpers(body, armature, shared=None, garment=None):
    """``part_helpers``' rigid kind: per part, the rest positions of the skin its bone owns, as
    points with attribute ``kimono_index`` (the body vertex), parented to the bone. A helper
    never deforms, so Blender keeps its search tree between frames; it stands where the bone
    would carry the skin if that skin were weighted to it alone."""
    from mathutils import Matrix

    remove_helpers(body)
    co = np.empty(len(body.data.vertices) * 3)
    body.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    to_body = armature.matrix_world.inverted() @ body.matrix_world
    helpers = []
    parts = part_points(body, armature, shared)
    for name, indices in (parts if garment is None else covered(body, garment, parts)):
        part = bpy.data.meshes.new(f"{body.name} Part {name}")
        part.vertices.add(len(indices))
        part.vertices.foreach_set("co", co[indices].ravel())
        part.attributes.new("kimono_index", "INT", "POINT").data.foreach_set("value", indices.astype(np.int32))
        helper = _helper_object(body, part)
        bone = armature.data.bones[name]
        helper.parent, helper.parent_type, helper.parent_bone = armature, "BONE", name
        # A bone's child sits at the bone's tail; at rest the helper is where the body is.
        helper.matrix_parent_inverse = (Matrix.Translation((0.0, -bone.length, 0.0)) @ bone.matrix_local.inverted()
                                        @ to_body)
        helper.matrix_basis = Matrix.Identity(4)
        helpers.append((name, helper))
    return helpers


def _helper_object(body, mesh):
    """A hidden helper object of ``body`` holding ``mesh``, in the body's collections."""
    helper = bpy.data.objects.new(mesh.name, mesh)
    for collection in body.users_collection:
        collection.objects.link(helper)
    helper.hide_viewport = helper.hide_render = helper.hide_select = True
    helper[TAG] = body.name
    return helper


def remove_helpers(body):
    for obj in [o for o in bpy.data.objects if o.get(TAG) == body.name and o.type == "MESH"]:
        mesh = obj.data
        bpy.data.objects.remove(obj)
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)


def _part(nodes, helper):
    """The part's posed skin, in the garment's space."""
    info = nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "RELATIVE"
    info.inputs["Object"].default_value = helper
    return info.outputs["Geometry"]


def _nearest(nodes, part, x, surface=False):
    """``x``'s signed distance from the plane of the part's nearest vertex (below 0: behind
    it), that vertex's normal, and whether the plane answers for ``x`` (``_fits``). With
    ``surface``, the part's nearest surface point and the normal there instead: two searches."""
    if surface:
        return _nearest_surface(nodes, part, x)
    link = nodes.id_data.links.new
    nearest = nodes.new("GeometryNodeSampleNearest")
    nearest.domain = "POINT"
    link(part, nearest.inputs[0])
    link(x, nearest.inputs["Sample Position"])
    return _fits(nodes, x, *(sample_index(nodes, part, "FLOAT_VECTOR", field, nearest.outputs[0])
                             for field in (nodes.new("GeometryNodeInputPosition").outputs[0],
                                           nodes.new("GeometryNodeInputNormal").outputs[0])))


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
        vertex = sample_index(nodes, points, "INT", node_groups.named_attribute(nodes, "INT", "kimono_index"), nearest.outputs[0])
        posed = sample_index(nodes, body, "FLOAT_VECTOR", position, vertex)
        if step < REFINE:
            # How far the skin there is from where the bone alone would carry it: search again
            # from the vertex taken back by that much.
            carried = nodes.new("FunctionNodeTransformPoint")
            link(sample_index(nodes, points, "FLOAT_VECTOR", position, nearest.outputs[0]), carried.inputs[0])
            link(back.outputs[0], carried.inputs[1])
            shift = node_groups.vector_math(nodes, "SUBTRACT", posed, carried.outputs[0])
    normal = sample_index(nodes, body, "FLOAT_VECTOR", nodes.new("GeometryNodeInputNormal").outputs[0], vertex)
    return _fits(nodes, x, posed, normal)


def _in_box(nodes, part):
    """Whether a garment vertex is within ``BOX_MARGIN`` of the posed part's bounding box: the
    only ones its search can move (a vertex deeper than the margin inside a part is inside
    its box)."""
    link = nodes.id_data.links.new
    box = nodes.new("GeometryNodeBoundBox")
    link(part, box.inputs[0])
    position = nodes.new("GeometryNodeInputPosition").outputs[0]
    low = node_groups.vector_math(nodes, "SUBTRACT", box.outputs["Min"], (BOX_MARGIN,) * 3)
    high = node_groups.vector_math(nodes, "ADD", box.outputs["Max"], (BOX_MARGIN,) * 3)
    # Inside on every axis: the smallest of (p - low) and (high - p) is not negative.
    gap = node_groups.vector_math(nodes, "MINIMUM", node_groups.vector_math(nodes, "SUBTRACT", position, low),
                                  node_groups.vector_math(nodes, "SUBTRACT", high, position))
    axes = nodes.new("ShaderNodeSeparateXYZ")
    link(gap, axes.inputs[0])
    least = node_groups.math(nodes, "MINIMUM", axes.outputs[2],
                             node_groups.math(nodes, "MINIMUM", axes.outputs[0], axes.outputs[1]))
    return node_groups.compare(nodes, least, "GREATER_EQUAL", 0.0)


def _self_transform(nodes):
    info = nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "ORIGINAL"
    nodes.id_data.links.new(nodes.new("GeometryNodeSelfObject").outputs[0], info.inputs["Object"])
    return info.outputs["Transform"]


def _searches(nodes, body, helpers, surface, rigid):
    """Per part, (name, function of ``x`` giving ``_nearest``'s three fields, the part's posed
    skin or None)."""
    if not rigid:
        parts = [(name, _part(nodes, helper)) for name, helper in helpers]
        return [(name, lambda x, part=part: _nearest(nodes, part, x, surface), part) for name, part in parts]
    posed = nodes.new("GeometryNodeObjectInfo")
    posed.transform_space = "RELATIVE"
    posed.inputs["Object"].default_value = body
    self_transform = _self_transform(nodes)
    return [(name, lambda x, helper=helper: _nearest_rigid(nodes, helper, posed.outputs["Geometry"], self_transform, x),
             None) for name, helper in helpers]


def _fits(nodes, x, point, normal):
    """``x``'s signed distance from the plane through ``point`` with ``normal``, the normal, and
    whether the plane answers for ``x``: a point inside a part is about along the normal of
    its nearest point (off to its side by at most ``ASIDE`` and ``ASIDE_SLOPE`` of its depth);
    one behind an open part's edge, or far behind a small part, is not; nor one deeper than
    ``MAX_DEPTH``."""
    m = node_groups.math
    away = node_groups.vector_math(nodes, "SUBTRACT", x, point)
    distance = node_groups.vector_math(nodes, "DOT_PRODUCT", away, normal, output=1)
    aside = m(nodes, "SUBTRACT", node_groups.vector_math(nodes, "DOT_PRODUCT", away, away, output=1),
              m(nodes, "MULTIPLY", distance, distance))
    allowed = m(nodes, "MULTIPLY_ADD", m(nodes, "ABSOLUTE", distance), ASIDE_SLOPE, ASIDE)
    fits = node_groups.boolean(nodes, "AND",
                               node_groups.compare(nodes, aside, "LESS_THAN", m(nodes, "MULTIPLY", allowed, allowed)),
                               node_groups.compare(nodes, distance, "GREATER_THAN", -MAX_DEPTH))
    return distance, normal, fits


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
    return _fits(nodes, x, nearest.outputs["Position"], node_groups.vector_math(nodes, "NORMALIZE", outward.outputs[0], None))


def candidates_attribute(name):
    """The garment's boolean attribute of the candidates of bone ``name``'s part."""
    return CANDIDATES.format(name)


def _tree(name, body):
    """The node group ``name`` (made when missing), emptied."""
    tree = bpy.data.node_groups.get(name)
    if tree is None or tree.get(TAG) != body.name:
        tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
        tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        tree.interface.new_socket("Offset", in_out="INPUT", socket_type="NodeSocketFloat")
        tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
        tree[TAG] = body.name
    tree.nodes.clear()
    return tree


def guard_tree(body, helpers, surface=False, rigid=False, boxed=False, passes=1):
    """The guard's node group for ``body``'s part ``helpers``: per part, its candidates (with
    ``boxed``, only those near the posed part's bounding box); one behind the plane of the
    part's nearest point (that answers for it) moves out along that point's normal to
    ``Offset`` in front of it. All parts ``passes`` times, one after the other: a vertex
    pushed out of one part into the next comes out on the next pass. A pass after the first
    searches only the vertices the passes before it moved: the others are where they were,
    and each part would find them outside again."""
    tree = _tree(f"{TREE} {body.name}", body)
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    geometry = group_in.outputs["Geometry"]
    if passes > 1:
        geometry = node_groups.store_attribute(nodes, geometry, "FLOAT_VECTOR", START,
                                               nodes.new("GeometryNodeInputPosition").outputs[0])
    searches = _searches(nodes, body, helpers, surface, rigid)
    for step, (name, search, part) in enumerate(searches * passes):
        distance, normal, fits = search(nodes.new("GeometryNodeInputPosition").outputs[0])
        inside = node_groups.boolean(nodes, "AND", node_groups.compare(nodes, distance, "LESS_THAN", 0.0),
                                     fits)
        scaled = node_groups.vector_math(nodes, "SCALE", normal, None)
        link(node_groups.math(nodes, "SUBTRACT", group_in.outputs["Offset"], distance), scaled.node.inputs["Scale"])
        moved = nodes.new("GeometryNodeSetPosition")
        link(geometry, moved.inputs["Geometry"])
        # Set Position evaluates its offset only where selected: the candidates alone are searched.
        selection = node_groups.named_attribute(nodes, "BOOLEAN", candidates_attribute(name))
        if boxed and part is not None:
            selection = node_groups.boolean(nodes, "AND", selection, _in_box(nodes, part))
        if step >= len(searches):
            gone = node_groups.vector_math(nodes, "DISTANCE", nodes.new("GeometryNodeInputPosition").outputs[0],
                                           node_groups.named_attribute(nodes, "FLOAT_VECTOR", START), output=1)
            selection = node_groups.boolean(nodes, "AND", node_groups.compare(nodes, gone, "GREATER_THAN", 0.0),
                                            selection)
        link(selection, moved.inputs["Selection"])
        link(node_groups.switch(nodes, "VECTOR", inside, scaled, (0.0, 0.0, 0.0)), moved.inputs["Offset"])
        geometry = moved.outputs[0]
    if passes > 1:
        geometry = node_groups.remove_attribute(nodes, geometry, START)
    link(geometry, group_out.inputs[0])
    return tree


def find_tree(body, helpers, surface=False, rigid=False):
    """The node group that finds candidates: every garment vertex searched in every part, and
    per part whether it is behind the plane of the part's nearest point or within ``NEAR`` of
    it, stored in the part's candidates attribute (read back by ``find_candidates``)."""
    tree = _tree(f"{FIND_TREE} {body.name}", body)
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
    modifier = _add_last(garment, "KimonoBodyPartsFind", find_tree(body, helpers, surface, rigid))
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
        bpy.data.node_groups.remove(bpy.data.node_groups[f"{FIND_TREE} {body.name}"])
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
    helpers = (rigid_helpers if rigid else part_helpers)(body, armature, shared, garment if covered_only else None)
    if poses is None:
        every = np.ones(len(garment.data.vertices), dtype=bool)
        for name, _helper in helpers:
            _write_candidates(garment, name, every)
        counts = {name: len(every) for name, _helper in helpers}
    else:
        counts = find_candidates(garment, body, helpers, sampled_poses(armature, poses, seed), surface, rigid)
    modifier = _add_last(garment, MODIFIER, guard_tree(body, helpers, surface, rigid, boxed, passes))
    compat.set_modifier_input(modifier, node_groups.input_identifier(modifier.node_group, "Offset"), offset)
    garment.update_tag()
    return modifier, counts


def remove(garment, body):
    """The what-if guard off ``garment``: its modifier, node group, attributes and helpers."""
    modifier = garment.modifiers.get(MODIFIER)
    if modifier is not None:
        garment.modifiers.remove(modifier)
    tree = bpy.data.node_groups.get(f"{TREE} {body.name}")
    if tree is not None:
        bpy.data.node_groups.remove(tree)
    for attribute in [a for a in garment.data.attributes if a.name.startswith(CANDIDATES.format(""))]:
        garment.data.attributes.remove(attribute)
    remove_helpers(body)
