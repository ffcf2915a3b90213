"""The fast body guard: the body searched part by part, each part's skin posed by the body's bones.

The exact guard (``body_guard``: a Shrinkwrap and a ray test) searches the whole posed body, and
Blender builds that search's tree again every frame: most of its cost. Here the body is cut
into overlapping parts by its weights (``kimono_addon.core.body_parts``), and only the parts the
garment covers are kept. Each part is a hidden helper object holding that skin, whose geometry
nodes put each of its vertices where the evaluated body has it (``_build_skin``): posed as the body
is, by whatever deforms it (its Armature modifier, a Corrective Smooth after it, shape keys). A
geometry nodes modifier after the
garment's skinning takes, per part and for the garment vertices near the posed part's bounding
box, the part's nearest vertex, and moves a vertex behind that vertex's tangent plane out along
its normal to ``Offset`` in front of it, where the plane answers for it (``fits``). All the
parts twice: a vertex pushed out of one part into the next comes out on the second pass.

It is an approximation: on extreme poses a few vertices stay inside, and a few are pushed that
were not (measured in docs/fidelity.md). Blender evaluates it every frame, in C; a file with it
needs no add-on.
"""
import bmesh
import bpy
import numpy as np

from ...core import body_parts
from .. import compat, scene_data
from . import node_groups

MODIFIER = "KimonoBodyGuardParts"
TREE = "KimonoBodyGuardParts"
OWNER = "kimono_guard_parts_of"  # on the node group and the helpers: the garment they guard
PASSES = 2
# A point inside a part is about along the normal of the part's nearest point: off to the side
# of it by at most ASIDE (the skin's vertices are about 1 cm apart) and ASIDE_SLOPE of its depth.
# 1 cm left more inside, 2.5 cm pushed more out that was not (CMU 01_01, every vertex searched).
ASIDE, ASIDE_SLOPE = 0.015, 0.5
BOX_MARGIN = 0.01  # metres: a part searches the garment vertices this near its posed bounding box
MAX_DEPTH = 0.12  # metres: half a body's depth; deeper behind a part is beyond it
START = "kimono_guard_start"  # the positions before the first pass, for the second
BODY_INDEX = "kimono_body_index"  # on a helper's mesh: each of its vertices' index in the body
SKIN_MODIFIER = "KimonoBodyGuardPartSkin"  # a helper's modifier: its vertices where the posed body's are
SKIN_TREE, SKIN_TAG, SKIN_VERSION = "KimonoBodyGuardPartSkin", "kimono_guard_part_skin", 1


def body_armature(body):
    """The body's first Armature modifier with an armature: the parts are posed by it."""
    return next((m for m in body.modifiers if m.type == "ARMATURE" and m.object is not None), None)


def parts(garment, body, shared=body_parts.SHARED, covered_only=True):
    """The parts of ``body`` the garment covers (``body_parts``; with ``covered_only`` False,
    all of them): [(bone name, vertex indices)]."""
    skinning = body_armature(body)
    if skinning is None:
        raise ValueError(f"'{body.name}' has no Armature modifier: the fast guard's parts follow its bones")
    evaluated = body.evaluated_get(bpy.context.evaluated_depsgraph_get())
    if len(evaluated.data.vertices) != len(body.data.vertices):  # the helpers take its vertices by index
        raise ValueError(f"'{body.name}''s modifiers change its vertices: the fast guard's parts follow them one by one")
    bones = skinning.object.data.bones
    parents = {b.name: (b.parent.name if b.parent else None) for b in bones if b.use_deform}
    names = [g.name for g in body.vertex_groups]
    found = body_parts.part_points(scene_data.group_weights(body, names), names, parents, shared)
    if not covered_only:
        return found
    to_body = np.array(body.matrix_world.inverted() @ garment.matrix_world)
    cloth = scene_data.vertex_positions(garment.data) @ to_body[:3, :3].T + to_body[:3, 3]
    kept = body_parts.covered(found, scene_data.vertex_positions(body.data), cloth)
    if not kept:
        raise ValueError(f"the garment covers no part of '{body.name}' (its bones' skin at rest): "
                         "is it dressed on that body?")
    return kept


def make_helpers(garment, body, kept):
    """Per part of ``kept``, a hidden helper object (made again): the body's mesh keeping the
    part's vertices, a child of the body, posed as the evaluated body is (``_build_skin``).
    Returns [(bone name, helper)]."""
    remove_helpers(garment)
    tree = node_groups.tagged_tree(SKIN_TREE, SKIN_TAG, SKIN_VERSION, [("Geometry", "NodeSocketGeometry"),
                                                                      ("Body", "NodeSocketObject")], _build_skin)
    helpers = []
    for name, indices in kept:
        mesh = body.data.copy()
        mesh.name = f"{body.name} Part {name}"
        helper = bpy.data.objects.new(mesh.name, mesh)
        if mesh.shape_keys is not None:  # the evaluated body's positions stand for them
            helper.shape_key_clear()
        index = mesh.attributes.new(BODY_INDEX, "INT", "POINT")
        index.data.foreach_set("value", np.arange(len(mesh.vertices), dtype=np.int32))
        drop = np.ones(len(mesh.vertices), dtype=bool)
        drop[indices] = False
        editable = bmesh.new()
        editable.from_mesh(mesh)
        editable.verts.ensure_lookup_table()
        bmesh.ops.delete(editable, geom=[editable.verts[i] for i in np.flatnonzero(drop).tolist()], context="VERTS")
        editable.to_mesh(mesh)
        editable.free()
        for collection in body.users_collection:
            collection.objects.link(helper)
        helper.hide_viewport = helper.hide_render = helper.hide_select = True
        helper[OWNER] = garment
        # A child of the body at its origin: the helper stands where the body does, however it moves.
        helper.parent = body
        helper.matrix_parent_inverse.identity()
        helper.matrix_basis.identity()
        skin = helper.modifiers.new(SKIN_MODIFIER, "NODES")
        skin.node_group = tree
        compat.set_modifier_input(skin, node_groups.input_identifier(tree, "Body"), body)
        helpers.append((name, helper))
    return helpers


def _build_skin(tree):
    """A helper's geometry nodes: each of its vertices moved to where the evaluated body (its Body input)
    has the body vertex it was cut from (its ``BODY_INDEX``), so that every deformation of the
    body reaches the part as Blender evaluates it, in C."""
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    body = node_groups.object_geometry(nodes, group_in.outputs["Body"])
    posed = node_groups.sample_index(nodes, body, "FLOAT_VECTOR", nodes.new("GeometryNodeInputPosition").outputs[0],
                                     node_groups.named_attribute(nodes, "INT", BODY_INDEX))
    moved = nodes.new("GeometryNodeSetPosition")
    link(group_in.outputs["Geometry"], moved.inputs["Geometry"])
    link(posed, moved.inputs["Position"])
    link(moved.outputs[0], group_out.inputs[0])


def helpers_of(garment):
    return [obj for obj in bpy.data.objects if obj.get(OWNER) == garment]


def remove_helpers(garment):
    for obj in helpers_of(garment):
        mesh = obj.data
        bpy.data.objects.remove(obj)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)


def nearest_vertex(nodes, part, x):
    """``x``'s signed distance from the tangent plane of the part's nearest vertex (below 0:
    behind it), that vertex's normal, and whether the plane answers for ``x`` (``fits``)."""
    link = nodes.id_data.links.new
    nearest = nodes.new("GeometryNodeSampleNearest")
    nearest.domain = "POINT"
    link(part, nearest.inputs[0])
    link(x, nearest.inputs["Sample Position"])
    return fits(nodes, x, *(node_groups.sample_index(nodes, part, "FLOAT_VECTOR", field, nearest.outputs[0])
                            for field in (nodes.new("GeometryNodeInputPosition").outputs[0],
                                          nodes.new("GeometryNodeInputNormal").outputs[0])))


def fits(nodes, x, point, normal):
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
    answers = node_groups.boolean(nodes, "AND",
                                  node_groups.compare(nodes, aside, "LESS_THAN", m(nodes, "MULTIPLY", allowed, allowed)),
                                  node_groups.compare(nodes, distance, "GREATER_THAN", -MAX_DEPTH))
    return distance, normal, answers


def in_box(nodes, part):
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


def push(nodes, geometry, offset, search, part=None, selection=None):
    """One part's push on ``geometry``: the vertices its part can move (near the posed part's
    bounding box when ``part`` is given, and where ``selection`` is true) that are behind the
    plane ``search(x)`` finds (``nearest_vertex``'s three fields) and that answers for them
    move out along its normal to ``offset`` in front of it. The geometry out."""
    link = nodes.id_data.links.new
    distance, normal, answers = search(nodes.new("GeometryNodeInputPosition").outputs[0])
    inside = node_groups.boolean(nodes, "AND", node_groups.compare(nodes, distance, "LESS_THAN", 0.0), answers)
    scaled = node_groups.vector_math(nodes, "SCALE", normal, None)
    link(node_groups.math(nodes, "SUBTRACT", offset, distance), scaled.node.inputs["Scale"])
    moved = nodes.new("GeometryNodeSetPosition")
    link(geometry, moved.inputs["Geometry"])
    # Set Position evaluates its offset only where selected: only those vertices are searched.
    chosen = node_groups.all_of(nodes, (None if part is None else in_box(nodes, part), selection))
    if chosen is not None:
        link(chosen, moved.inputs["Selection"])
    link(node_groups.switch(nodes, "VECTOR", inside, scaled, (0.0, 0.0, 0.0)), moved.inputs["Offset"])
    return moved.outputs[0]


PART_TREE = "KimonoBodyGuardPart"  # one part's push, a node group every garment's guard shares
PART_TAG, PART_VERSION = "kimono_guard_part", 1
PART_INPUTS = [("Geometry", "NodeSocketGeometry"), ("Part", "NodeSocketObject"), ("Offset", "NodeSocketFloat"),
               ("Selection", "NodeSocketBool")]


def _build_part(tree):
    nodes = tree.nodes
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    tree.interface.items_tree["Selection"].default_value = True
    part = node_groups.object_geometry(nodes, group_in.outputs["Part"])
    pushed = push(nodes, group_in.outputs["Geometry"], group_in.outputs["Offset"],
                  lambda x: nearest_vertex(nodes, part, x), part, group_in.outputs["Selection"])
    tree.links.new(pushed, group_out.inputs[0])


def part_step(helper):
    """``push_out``'s step for the part held by ``helper``: a node of the shared group
    ``PART_TREE``, the helper its Part."""
    def step(nodes, geometry, offset, selection):
        node = nodes.new("GeometryNodeGroup")
        node.node_tree = node_groups.tagged_tree(PART_TREE, PART_TAG, PART_VERSION, PART_INPUTS, _build_part)
        link = nodes.id_data.links.new
        link(geometry, node.inputs["Geometry"])
        node.inputs["Part"].default_value = helper
        link(offset, node.inputs["Offset"])
        if selection is not None:
            link(selection, node.inputs["Selection"])
        return node.outputs[0]

    return step


def push_out(tree, steps, passes=PASSES, selection=None):
    """Fill ``tree`` (emptied but for the steps' own nodes; inputs Geometry and Offset): the
    ``steps`` (name, ``step(nodes, geometry, offset, selection)`` giving the geometry pushed out
    of that part: ``part_step``, or ``push`` with a search of one's own), one after the other,
    each limited to ``selection(name)`` when given. All of them ``passes`` times; a pass after
    the first searches only the vertices the passes before it moved: the others are where they
    were, and each part would find them outside again."""
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    geometry = group_in.outputs["Geometry"]

    def position():
        return nodes.new("GeometryNodeInputPosition").outputs[0]

    if passes > 1:
        geometry = node_groups.store_attribute(nodes, geometry, "FLOAT_VECTOR", START, position())
        gone = node_groups.vector_math(nodes, "DISTANCE", position(),
                                       node_groups.named_attribute(nodes, "FLOAT_VECTOR", START), output=1)
        moved = node_groups.compare(nodes, gone, "GREATER_THAN", 0.0)
    for index, (name, step) in enumerate(list(steps) * passes):
        chosen = node_groups.all_of(nodes, (None if selection is None else selection(name),
                                            moved if index >= len(steps) else None))
        geometry = step(nodes, geometry, group_in.outputs["Offset"], chosen)
    if passes > 1:
        geometry = node_groups.remove_attribute(nodes, geometry, START)
    link(geometry, group_out.inputs[0])
    return tree


def node_tree(garment, name=None, tag=OWNER):
    """The node group whose ``tag`` is ``garment`` (made when missing, named ``name`` or after
    the garment; inputs Geometry and Offset), emptied: its nodes name the garment's helpers."""
    tree = next((t for t in bpy.data.node_groups if t.get(tag) == garment), None)
    if tree is None:
        tree = node_groups.new_tree(name or f"{TREE} {garment.name}",
                                    [("Geometry", "NodeSocketGeometry"), ("Offset", "NodeSocketFloat")])
        tree[tag] = garment
    tree.nodes.clear()
    return tree


def add_parts_guard(garment, body, offset=0.003, vertex_group="", kept=None):
    """The fast guard on ``garment`` against ``body`` (made again when it has one): the helpers
    of the parts it covers (``kept``, else found by ``parts``) and the geometry nodes modifier,
    which the caller puts after the skinning. With ``vertex_group``, only the vertices where it
    is above 0 are guarded. Returns the modifier."""
    if kept is None:
        kept = parts(garment, body)
    helpers = make_helpers(garment, body, kept)
    tree = node_tree(garment)
    guarded = None
    if vertex_group:  # one field for every part
        guarded = node_groups.compare(tree.nodes, node_groups.named_attribute(tree.nodes, "FLOAT", vertex_group),
                                      "GREATER_THAN", 0.0)
    push_out(tree, [(name, part_step(helper)) for name, helper in helpers], PASSES,
             None if guarded is None else (lambda _name: guarded))
    modifier = garment.modifiers.get(MODIFIER) or garment.modifiers.new(MODIFIER, "NODES")
    modifier.node_group = tree
    modifier.show_viewport = modifier.show_render = True
    compat.set_modifier_input(modifier, node_groups.input_identifier(tree, "Offset"), offset)
    garment.update_tag()
    return modifier


def remove_parts_guard(garment):
    """The fast guard off ``garment``: its modifier, and its node group with the helpers the
    group names once no object's modifier uses that group (a copy of the garment made with the
    guard shares them)."""
    modifier = garment.modifiers.get(MODIFIER)
    trees = {t for t in bpy.data.node_groups if t.get(OWNER) == garment}
    if modifier is not None:
        if modifier.node_group is not None and modifier.node_group.get(OWNER) is not None:
            trees.add(modifier.node_group)
        garment.modifiers.remove(modifier)
    for tree in trees:
        if tree.users:
            continue
        owner = tree.get(OWNER)
        bpy.data.node_groups.remove(tree)
        if owner is not None and not any(t.get(OWNER) == owner for t in bpy.data.node_groups):
            remove_helpers(owner)
