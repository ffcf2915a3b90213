"""The what-if guard bound to the skin (``guard_anchors``), in Blender: each garment vertex that
can meet the body keeps a few skin vertices it comes near in some pose (its anchors), found once
by posing the armature over the joints' range; each frame a geometry nodes modifier looks those
skin vertices up by index on the posed body (no search over the body, no tree built) and moves
the garment vertex out in front of the nearest one's tangent plane, as ``push_out`` does.

The anchors are attributes of the garment's mesh (``kimono_guard_anchor_0``...); the body's
vertex count is kept beside them, and the modifier does nothing on a body whose vertex count has
changed since.
"""
import math
from contextlib import contextmanager

import bpy
import numpy as np

from kimono_addon.blender import compat, posing, scene_data
from kimono_addon.blender.drive import runtime
from kimono_addon.blender.examples import cloth
from kimono_addon.blender.guard import body_guard, node_groups, rays
from kimono_addon.core import example_poses

from . import guard_anchors

TREE = "KimonoBodyGuardAnchors"
TAG, VERSION = "kimono_guard_anchors", 2
MODIFIER = "KimonoBodyGuardAnchors"
ATTRIBUTE = "kimono_guard_anchor_{}"
NEAREST = "kimono_guard_nearest"  # while binding only
OTHER_GUARDS = (body_guard.GUARD, rays.MODIFIER)  # the add-on's guard, off while binding
COUNT = 4  # anchors per garment vertex: its own patch of skin and up to three other parts
MARGIN = 0.15  # metres: a body vertex this near a garment vertex in some pose can be an anchor
# Metres: a garment vertex is guarded when, in some pose tried, it is this little in front of its
# nearest skin vertex's tangent plane (or behind it). The poses are 30 degrees apart, and in
# between a vertex comes nearer; the rest of the garment never reaches the body.
CLOSE = 0.015
SPACING = 0.025  # metres at rest between two anchors of one vertex (else the second is a neighbour)
REACH, NEAR, CONE = guard_anchors.REACH, guard_anchors.NEAR, guard_anchors.CONE
RANGE_STEP = 30.0  # degrees between the bone directions sampled per joint
RANGE_SWING = 150.0  # degrees: the farthest a joint's bone is sampled from rest
CHAIN_STEP = 60.0  # degrees between the directions of a joint below another (an elbow)
INPUTS = [("Geometry", "NodeSocketGeometry"), ("Body", "NodeSocketObject"), ("Offset", "NodeSocketFloat"),
          ("Body Vertices", "NodeSocketInt")]


def range_poses(garment):
    """Poses over the joints' range: every joint's bone swung in directions every ``RANGE_STEP``
    degrees up to ``RANGE_SWING`` from rest. A joint whose bone hangs from another joint's (an
    elbow below a shoulder) takes each of its directions, ``CHAIN_STEP`` apart, with each of its parent's,
    since where the forearm's sleeve goes depends on both; joints on separate chains (the two
    arms) run through their directions in different orders in the same poses. {bone: wxyz} each."""
    settings = garment.kimono
    bones = list(dict.fromkeys(j.bone for j in settings.joints if j.bone))
    armature = settings.armature
    grid = example_poses.swing_grid(RANGE_STEP, RANGE_SWING)
    below = example_poses.swing_grid(CHAIN_STEP, RANGE_SWING)
    parent_of = {}
    for bone in bones:
        data = armature.data.bones.get(bone) if armature is not None else None
        ancestor = data.parent if data is not None else None
        while ancestor is not None and ancestor.name not in bones:
            ancestor = ancestor.parent
        if ancestor is not None:
            parent_of[bone] = ancestor.name
    roots = [b for b in bones if b not in parent_of]
    children = {b: [c for c in bones if parent_of.get(c) == b] for b in bones}
    # Each chain's poses: its root's directions, each with its child's (one level: an arm).
    chains = []
    for root in roots:
        chain = [{root: q} for q in grid]
        for child in children[root]:
            chain = [dict(pose, **{child: q}) for pose in chain for q in below]
        chains.append(chain)
    if not chains:
        return []
    count = max(len(c) for c in chains)
    return [{bone: q for chain, stride in zip(chains, _coprime_strides(chains)) for bone, q in
             chain[(i * stride) % len(chain)].items()} for i in range(count)]


def _coprime_strides(chains):
    """A stride per chain, coprime with its length: each chain runs through every pose once, the
    chains in different orders."""
    out = []
    for k, chain in enumerate(chains):
        stride = 1 + 7 * k
        while math.gcd(stride, len(chain)) != 1:
            stride += 1
        out.append(stride)
    return out


def example_poses_of(garment):
    """Each example's pose: its joint's bone at the example's rotation."""
    bones = {j.name: j.bone for j in garment.kimono.joints}
    return [{bones[t.joint]: tuple(t.rotation)} for t in garment.kimono.targets if bones.get(t.joint)]


def bind(garment, body, poses=None, progress=None):
    """Find the anchors of ``garment`` on ``body`` (``pick_anchors``) over the rest pose, each
    example's pose and ``poses`` (``range_poses`` by default), the garment driven in each as it
    plays; write them to the garment's mesh. The pose, the keys and the rest of the scene are left
    as they were. The number of garment vertices with an anchor."""
    armature = garment.kimono.armature
    if armature is None:
        raise ValueError(f"garment {garment.name!r} has no armature: the guard follows the body's bones")
    runs = [{}] + example_poses_of(garment) + (range_poses(garment) if poses is None else list(poses))
    indices = np.full((len(runs), len(garment.data.vertices)), guard_anchors.NONE, dtype=np.int64)
    heights = np.full(indices.shape, np.inf)
    key = garment.data.shape_keys
    values = [b.value for b in key.key_blocks] if key is not None else []
    try:
        with posing.rest_pose(armature) as bones, _searching(garment, body):
            for run, pose in enumerate(runs):
                for name, bone in bones.items():
                    bone.rotation_quaternion = pose.get(name, (1.0, 0.0, 0.0, 0.0))
                bpy.context.view_layer.update()
                depsgraph = bpy.context.evaluated_depsgraph_get()
                if key is not None and runtime.drive_from_pose(garment, depsgraph) is not None:
                    bpy.context.view_layer.update()
                indices[run], heights[run] = _nearest(garment, body, depsgraph)
                if progress is not None:
                    progress(run + 1, len(runs))
    finally:
        if key is not None:
            for block, value in zip(key.key_blocks, values):
                block.value = value
        bpy.context.view_layer.update()
    anchors = guard_anchors.pick_anchors(indices, heights, scene_data.vertex_positions(body.data), COUNT, SPACING)
    anchors[~(heights.min(axis=0) < CLOSE)] = guard_anchors.NONE
    # Empty slots repeat the first anchor: the modifier then needs no test for them (a vertex's
    # nearest anchor is the same whichever copy it takes).
    anchors = np.where(anchors >= 0, anchors, anchors[:, :1])
    mesh = garment.data
    for slot in range(COUNT):
        name = ATTRIBUTE.format(slot)
        if name in mesh.attributes:
            mesh.attributes.remove(mesh.attributes[name])
        mesh.attributes.new(name, "INT", "POINT").data.foreach_set("value", anchors[:, slot])
    return int(np.count_nonzero(anchors[:, 0] >= 0))


def add(garment, body, offset=0.003, progress=None):
    """Bind ``garment`` to ``body`` and put the modifier at the end of its stack; the modifier."""
    bind(garment, body, progress=progress)
    modifier = add_anchor_guard(garment, body, offset)
    body_guard.to_last(garment, modifier)
    return modifier


def remove(garment):
    if MODIFIER in garment.modifiers:
        garment.modifiers.remove(garment.modifiers[MODIFIER])
    unbind(garment)


def add_anchor_guard(garment, body, offset):
    """The what-if's modifier on ``garment`` (made or updated), after ``bind``."""
    tree = node_groups.tagged_tree(TREE, TAG, VERSION, INPUTS, _build)
    modifier = garment.modifiers.get(MODIFIER) or garment.modifiers.new(MODIFIER, "NODES")
    modifier.node_group = tree
    modifier.show_viewport = modifier.show_render = True
    ids = {name: node_groups.input_identifier(tree, name) for name, _ in INPUTS[1:]}
    for name, value in (("Body", body), ("Offset", offset), ("Body Vertices", len(body.data.vertices))):
        compat.set_modifier_input(modifier, ids[name], value)
    garment.update_tag()
    return modifier


def unbind(garment):
    for slot in range(COUNT):
        attribute = garment.data.attributes.get(ATTRIBUTE.format(slot))
        if attribute is not None:
            garment.data.attributes.remove(attribute)


def _nearest(garment, body, depsgraph):
    """Per garment vertex, the nearest vertex of the posed body within ``MARGIN`` and how far the
    garment vertex is in front of that vertex's tangent plane (``NONE`` and inf where there is
    none). The search is Blender's (a geometry nodes Sample Nearest on a modifier put on for it)."""
    mesh = garment.evaluated_get(depsgraph).data
    found = np.empty(len(mesh.vertices), dtype=np.int32)
    mesh.attributes[NEAREST].data.foreach_get("value", found)
    index = found.astype(np.int64)
    points = cloth.evaluated_positions(garment, depsgraph)
    skin = _in_space_of(cloth.evaluated_positions(body, depsgraph), body, garment)
    mesh = body.evaluated_get(depsgraph).data
    normals = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("normal", normals)
    to_garment = np.linalg.inv(np.array(garment.matrix_world)[:3, :3]) @ np.array(body.matrix_world)[:3, :3]
    normals = normals.reshape(-1, 3) @ np.linalg.inv(to_garment)  # normals go by the inverse transpose
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    ok = (index >= 0) & (index < len(skin))
    away = points[ok] - skin[index[ok]]
    distance, height = np.full(len(points), np.inf), np.full(len(points), np.inf)
    distance[ok] = np.linalg.norm(away, axis=1)
    height[ok] = np.einsum("ij,ij->i", away, normals[index[ok]])
    far = ~ok | (distance >= MARGIN)
    index[far], height[far] = guard_anchors.NONE, np.inf
    return index, height


def _in_space_of(positions, obj, other):
    """``obj``'s object-space positions in ``other``'s object space."""
    matrix = np.linalg.inv(np.array(other.matrix_world)) @ np.array(obj.matrix_world)
    return positions @ matrix[:3, :3].T + matrix[:3, 3]


@contextmanager
def _searching(garment, body):
    """While binding: a modifier at the end of the garment's stack that stores, per vertex, the
    index of the nearest vertex of ``body`` (``NEAREST``); the garment's other guard modifiers off."""
    tree = node_groups.new_tree("KimonoBodyGuardNearest", [("Geometry", "NodeSocketGeometry"),
                                                           ("Body", "NodeSocketObject")])
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    nearest = nodes.new("GeometryNodeSampleNearest")
    nearest.domain = "POINT"
    link(node_groups.object_geometry(nodes, group_in.outputs["Body"]), nearest.inputs["Geometry"])
    link(node_groups.store_attribute(nodes, group_in.outputs["Geometry"], "INT", NEAREST, nearest.outputs["Index"]),
         group_out.inputs["Geometry"])
    hidden = [(m, m.show_viewport) for m in garment.modifiers if m.name in (MODIFIER, *OTHER_GUARDS)]
    modifier = None
    try:
        for m, _ in hidden:
            m.show_viewport = False
        modifier = garment.modifiers.new("KimonoBodyGuardNearest", "NODES")
        modifier.node_group = tree
        compat.set_modifier_input(modifier, node_groups.input_identifier(tree, "Body"), body)
        yield
    finally:
        if modifier is not None:
            garment.modifiers.remove(modifier)
        bpy.data.node_groups.remove(tree)
        for m, shown in hidden:
            m.show_viewport = shown


def _build(tree):
    """Per garment vertex with anchors: the anchors' posed positions and normals by index, and the
    vertex moved ``Offset`` in front of the nearest one's tangent plane when it is behind that;
    nothing when the body's vertex count is not the one bound.

    Set Position evaluates its offset only where selected: the selection is the vertices with
    anchors, read from an attribute, so the rest of the garment costs nothing but that read."""
    nodes, link = tree.nodes, tree.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    offset = group_in.outputs["Offset"]
    body = node_groups.object_geometry(nodes, group_in.outputs["Body"])
    size = nodes.new("GeometryNodeAttributeDomainSize")
    size.component = "MESH"
    link(body, size.inputs["Geometry"])
    same_body = node_groups.compare(nodes, node_groups.math(nodes, "ABSOLUTE", node_groups.math(
        nodes, "SUBTRACT", size.outputs["Point Count"], group_in.outputs["Body Vertices"])), "LESS_THAN", 0.5)
    position = nodes.new("GeometryNodeInputPosition").outputs[0]
    body_position = nodes.new("GeometryNodeInputPosition").outputs[0]
    body_normal = nodes.new("GeometryNodeInputNormal").outputs[0]  # unit length, as Blender gives it
    best_gap = best_height = best_normal = candidate = None
    for slot in range(COUNT):
        index = node_groups.named_attribute(nodes, "INT", ATTRIBUTE.format(slot))
        normal = node_groups.sample_index(nodes, body, "FLOAT_VECTOR", body_normal, index)
        skin = node_groups.sample_index(nodes, body, "FLOAT_VECTOR", body_position, index)
        away = node_groups.vector_math(nodes, "SUBTRACT", position, skin)
        height = node_groups.vector_math(nodes, "DOT_PRODUCT", away, normal, output=1)
        gap = node_groups.vector_math(nodes, "DOT_PRODUCT", away, away, output=1)  # squared: only compared
        if candidate is None:
            candidate = node_groups.compare(nodes, index, "GREATER_THAN", -0.5)
            best_gap, best_height, best_normal = gap, height, normal
        else:
            nearer = node_groups.compare(nodes, gap, "LESS_THAN", best_gap)
            best_height = node_groups.switch(nodes, "FLOAT", nearer, height, best_height)
            best_normal = node_groups.switch(nodes, "VECTOR", nearer, normal, best_normal)
            best_gap = node_groups.math(nodes, "MINIMUM", gap, best_gap)
    moved = nodes.new("GeometryNodeSetPosition")
    link(group_in.outputs["Geometry"], moved.inputs["Geometry"])
    link(node_groups.boolean(nodes, "AND", same_body, candidate), moved.inputs["Selection"])
    # Out to the nearest anchor's plane, when that is the one behind and it is within reach.
    lift = node_groups.math(nodes, "MAXIMUM", node_groups.math(nodes, "SUBTRACT", offset, best_height), 0.0)
    # Inside by the core's test: within NEAR of the anchor, or deep behind it (height below
    # -CONE times the distance, squared here: the gap is kept squared), and within REACH.
    deep = node_groups.boolean(nodes, "AND", node_groups.compare(nodes, best_height, "LESS_THAN", 0.0), node_groups.compare(
        nodes, node_groups.math(nodes, "MULTIPLY", best_height, best_height), "GREATER_THAN",
        node_groups.math(nodes, "MULTIPLY", best_gap, CONE ** 2)))
    inside = node_groups.boolean(nodes, "AND", node_groups.compare(nodes, best_gap, "LESS_THAN", REACH ** 2),
                                 node_groups.boolean(nodes, "OR", node_groups.compare(nodes, best_gap, "LESS_THAN", NEAR ** 2),
                                                     deep))
    lift = node_groups.switch(nodes, "FLOAT", inside, lift, 0.0)
    push = node_groups.vector_math(nodes, "SCALE", best_normal, None)
    link(lift, push.node.inputs["Scale"])
    link(push, moved.inputs["Offset"])
    link(moved.outputs[0], group_out.inputs[0])
