"""The part of the garment one joint's example is simulated on: the joint's region and a margin
around it, cut out as a temporary copy whose rim follows the skinning.

An example is a shape key limited to the joint's region, so only the region's shape is kept of a
simulation. A cloth frame costs about what its vertices do, and the sample kimono's shoulder
region is a fifth of the garment: simulating the region with a margin around it, instead of
the whole garment, makes an example several times faster. The margin stands in for the cloth
the region hangs from; its outer rim is pinned, so it follows the garment's skinning, as the
garment far from a moving arm does in a whole simulation (``docs/examples.md`` measures the
difference).
"""
from contextlib import contextmanager

import bmesh
import bpy
import numpy as np

from ...core import mesh_graph
from .. import scene_data

MARGIN = 0.20  # metres along the surface around the region; docs/examples.md measures others
RIM_RINGS = 2  # rings of the cut's edge pinned to the skinning: a bending hinge spans two edges
INDEX = "kimono_part_index"  # the garment's vertex index, carried through the cut
# The cloth stiffnesses Blender divides by the mesh's mean edge length (SIM_mass_spring.cc).
STRETCH = ("tension_stiffness", "compression_stiffness", "shear_stiffness")


def keep_mask(garment, region, margin=MARGIN):
    """The vertices the part keeps (bool mask): ``region`` and those within ``margin`` metres of
    it along the garment's edges (at rest). All vertices when the region is all or none of them,
    or ``margin`` is None."""
    region = np.asarray(region, dtype=bool)
    if margin is None or region.all() or not region.any():
        return np.ones(len(region), dtype=bool)
    mesh = garment.data
    distance = mesh_graph.edge_distances(scene_data.vertex_positions(mesh), scene_data.edges(mesh), region, margin)
    return np.isfinite(distance)


@contextmanager
def cut(garment, keep, pin_weights):
    """A temporary copy of ``garment`` with only the ``keep`` vertices (their faces, vertex groups
    and shape keys), skinned by the same Armature modifier and with no other, no drivers on its
    keys. Yields ``(copy, indices, pins)``: the garment's index of each of the copy's vertices,
    and the copy's pin weights: ``pin_weights`` (per garment vertex, 0 to 1) and the cut's rim,
    which follows the skinning. Removed after."""
    mesh = garment.data.copy()
    copy = None
    try:
        index = mesh.attributes.new(INDEX, "INT", "POINT")
        index.data.foreach_set("value", np.arange(len(mesh.vertices), dtype=np.int32))
        work = bmesh.new()
        work.from_mesh(mesh)
        work.verts.ensure_lookup_table()
        drop = np.flatnonzero(~np.asarray(keep, dtype=bool))
        bmesh.ops.delete(work, geom=[work.verts[i] for i in drop], context="VERTS")
        work.to_mesh(mesh)
        work.free()
        indices = np.empty(len(mesh.vertices), dtype=np.int32)
        mesh.attributes[INDEX].data.foreach_get("value", indices)
        mesh.attributes.remove(mesh.attributes[INDEX])
        if mesh.shape_keys is not None and mesh.shape_keys.animation_data is not None:
            mesh.shape_keys.animation_data_clear()  # the garment's drivers must not move the copy
        copy = bpy.data.objects.new(garment.name + " Cloth Part", mesh)
        copy.matrix_world = garment.matrix_world
        copy.hide_render = True
        bpy.context.scene.collection.objects.link(copy)
        skinning = scene_data.armature_modifier(garment)
        if skinning is not None:
            _copy_settings(skinning, copy.modifiers.new(skinning.name, "ARMATURE"))
        inside = np.zeros(len(garment.data.vertices), dtype=bool)
        inside[indices] = True
        pinned = mesh_graph.rim(scene_data.edges(garment.data), inside, RIM_RINGS)
        weights = np.maximum(np.asarray(pin_weights, dtype=float), pinned.astype(float))
        yield copy, indices, weights[indices]
    finally:
        if copy is not None:
            bpy.data.objects.remove(copy)
        bpy.data.meshes.remove(mesh)


def match_springs(settings, garment, copy):
    """Scale the copy's cloth ``settings`` so its springs pull as the garment's would. Blender's
    cloth divides the tension, compression and shear stiffness by the mesh's mean edge length
    (``SIM_mass_spring.cc``); the part's mean differs from the garment's by a percent or two."""
    ratio = mean_edge(copy.data) / mean_edge(garment.data)
    for name in STRETCH:
        setattr(settings, name, getattr(settings, name) * ratio)
    return ratio


def mean_edge(mesh):
    """The mean length of ``mesh``'s edges, at rest."""
    co, edges = scene_data.vertex_positions(mesh), scene_data.edges(mesh)
    return float(np.linalg.norm(co[edges[:, 0]] - co[edges[:, 1]], axis=1).mean()) if len(edges) else 1.0


def _copy_settings(source, target):
    for prop in source.bl_rna.properties:
        if not prop.is_readonly and prop.identifier not in {"name", "show_expanded"}:
            setattr(target, prop.identifier, getattr(source, prop.identifier))
