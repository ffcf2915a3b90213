"""Reading a garment and its armature into numpy arrays (foreach_get, no per-vertex loops
except where Blender offers no bulk access: vertex-group weights, read once at import)."""
import numpy as np


def vertex_positions(mesh):
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def key_positions(key_block):
    co = np.empty(len(key_block.data) * 3, dtype=np.float64)
    key_block.data.foreach_get("co", co)
    return co.reshape(-1, 3)


def edges(mesh):
    """The mesh's edges as (E, 2) vertex indices."""
    out = np.empty(len(mesh.edges) * 2, dtype=np.int64)
    mesh.edges.foreach_get("vertices", out)
    return out.reshape(-1, 2)


def face_topology(mesh):
    """(corners per face, vertex index per corner) in Blender's polygon and loop order."""
    sizes = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("loop_total", sizes)
    corners = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", corners)
    return sizes, corners


def group_weights(obj, group_names):
    """(V, len(group_names)) weights of the named vertex groups (0 where a vertex is not in one)."""
    column = {}
    for i, name in enumerate(group_names):
        group = obj.vertex_groups.get(name)
        if group is not None:
            column[group.index] = i
    weights = np.zeros((len(obj.data.vertices), len(group_names)))
    if column:
        for vertex in obj.data.vertices:
            for element in vertex.groups:
                i = column.get(element.group)
                if i is not None:
                    weights[vertex.index, i] = element.weight
    return weights


def set_group_weights(obj, name, weights):
    """Create or overwrite vertex group ``name`` with per-vertex ``weights`` (zeros left out)."""
    group = obj.vertex_groups.get(name) or obj.vertex_groups.new(name=name)
    group.remove(list(range(len(weights))))
    weights = np.clip(np.asarray(weights, dtype=float), 0.0, 1.0)
    # One call per distinct weight rather than per vertex.
    values, inverse = np.unique(weights, return_inverse=True)
    for k, value in enumerate(values):
        if value > 0.0:
            group.add(np.flatnonzero(inverse == k).tolist(), float(value), "REPLACE")
    return group


def armature_modifier(obj):
    """The garment's first enabled Armature modifier, or None."""
    for modifier in obj.modifiers:
        if modifier.type == "ARMATURE" and modifier.object is not None and modifier.show_viewport:
            return modifier
    return None


def bone_hierarchy(armature_obj):
    """Bones in parents-first order: names, parent indices, rest matrices (armature space)."""
    bones = list(armature_obj.data.bones)
    order, seen = [], set()

    def visit(bone):
        if bone.name in seen:
            return
        if bone.parent is not None:
            visit(bone.parent)
        seen.add(bone.name)
        order.append(bone)

    for bone in bones:
        visit(bone)
    index = {bone.name: i for i, bone in enumerate(order)}
    names = [bone.name for bone in order]
    parents = np.array([index[b.parent.name] if b.parent else -1 for b in order], dtype=int)
    rest = np.array([np.array(b.matrix_local) for b in order])
    deform = np.array([b.use_deform for b in order], dtype=bool)
    return names, parents, rest, deform


def matrix(m):
    return np.array(m, dtype=float)


def plain_driver(owner, path):
    """A driver on ``owner``'s ``path`` whose F-curve passes the driver's value through unchanged
    (new or reused). Blender 4.x adds an identity Generator modifier to a new driver's F-curve
    and 5.0 two Bezier keys at (0, 0) and (1, 1), which bend values near 0 and 1: both go."""
    fcurve = owner.driver_add(path)
    for modifier in list(fcurve.modifiers):
        fcurve.modifiers.remove(modifier)
    while len(fcurve.keyframe_points):
        fcurve.keyframe_points.remove(fcurve.keyframe_points[0], fast=True)
    return fcurve

