"""What-if (not shipped): Simulate Examples' cloth on a coarser copy of the garment, its shape
carried back onto the garment by a Surface Deform bound at rest. A cloth frame costs about
what the cloth's vertices do, so a copy with a quarter of them could make an example in a
quarter of the time; ``scripts/examples_bench.py --variants coarse=2`` measures what it costs in
millimetres against the garment's own simulation.
"""
from contextlib import contextmanager

import bmesh
import bpy
import numpy as np

from kimono_addon.blender import scene_data
from kimono_addon.blender.examples import capture, cloth, part, simulate

from .silk import changed


def coarse_copy(garment, iterations):
    """A copy of ``garment``'s rest mesh un-subdivided ``iterations`` times and triangulated (the
    Surface Deform binds to convex faces only), with its vertex groups (pins, regions) and an
    Armature modifier on the garment's armature. Un-Subdivide keeps a subset of the vertices
    where they were, so the pin and region weights stay exact on those kept."""
    mesh = garment.data.copy()
    copy = bpy.data.objects.new(garment.name + "Coarse", mesh)
    bpy.context.scene.collection.objects.link(copy)
    if mesh.shape_keys is not None:
        copy.shape_key_clear()
    copy.matrix_world = garment.matrix_world
    decimate = copy.modifiers.new("Coarse", "DECIMATE")
    decimate.decimate_type, decimate.iterations = "UNSUBDIV", iterations
    copy.modifiers.new("Triangles", "TRIANGULATE")
    with bpy.context.temp_override(object=copy, active_object=copy):
        for name in ("Coarse", "Triangles"):
            bpy.ops.object.modifier_apply(modifier=name)
    coarse = copy.data
    work = bmesh.new()
    work.from_mesh(coarse)
    slivers = [f for f in work.faces if f.calc_area() < 1e-10]  # Surface Deform refuses them
    if slivers:
        bmesh.ops.delete(work, geom=slivers, context="FACES_ONLY")
    work.to_mesh(coarse)
    work.free()
    copy.modifiers.new("Armature", "ARMATURE").object = garment.kimono.armature
    return copy


def remove(copy):
    mesh = copy.data
    bpy.data.objects.remove(copy)
    bpy.data.meshes.remove(mesh)


@contextmanager
def bound_to(garment, copy):
    """``garment`` deformed by ``copy`` alone: a Surface Deform bound with both at rest (the
    garment's other modifiers and keys off, the copy's Armature too: it blocks the bind), all
    put back after."""
    key = garment.data.shape_keys
    saved = ([(m, m.show_viewport) for m in garment.modifiers], [b.value for b in key.key_blocks] if key else [],
             garment.kimono.enabled)
    garment.kimono.enabled = False
    for m in garment.modifiers:
        m.show_viewport = False
    for block in key.key_blocks if key else ():
        block.value = 0.0
    skinning = copy.modifiers["Armature"]
    skinning.show_viewport = False
    deform = garment.modifiers.new("KimonoCoarse", "SURFACE_DEFORM")
    try:
        deform.target = copy
        with bpy.context.temp_override(object=garment, active_object=garment):
            bpy.ops.object.surfacedeform_bind(modifier=deform.name)
        bpy.context.view_layer.update()  # the bind is taken at the next evaluation
        if not deform.is_bound:
            raise capture.ExampleFailure(f"the coarse copy of {garment.name!r} could not be bound")
        yield deform
    finally:
        garment.modifiers.remove(deform)
        skinning.show_viewport = True
        for m, shown in saved[0]:
            m.show_viewport = shown
        for block, value in zip(key.key_blocks if key else (), saved[1]):
            block.value = value
        garment.kimono.enabled = saved[2]


@contextmanager
def matched_silk(garment, copy, stiffness=True):
    """The silk's numbers scaled so the copy behaves like the garment (put back after). Blender's
    cloth (SIM_mass_spring.cc) takes mass per vertex; divides the tension, compression and shear
    stiffness by the mesh's mean spring length, so a sheet of longer springs is softer in
    proportion; and multiplies the angular bending stiffness by each hinge's length, so it is
    stiffer in proportion. The copy gets the garment's mass in all, the stretch stiffness times
    the edge ratio and the bending stiffness divided by it (``stiffness``; the mass alone else)."""
    silk = dict(cloth.CLOTH)
    ratio = part.mean_edge(copy.data) / part.mean_edge(garment.data)
    values = {"mass": silk["mass"] * len(garment.data.vertices) / len(copy.data.vertices)}
    if stiffness:
        for name in part.STRETCH:
            values[name] = silk[name] * ratio
        values["bending_stiffness"] = silk["bending_stiffness"] / ratio
    with changed(values):
        yield ratio


def simulation(garment, joint_name, rotation, body, pins, quality, name, iterations, stiffness=True):
    """Step by step like ``simulate.simulation``: the example's rest-space positions, simulated on
    the coarse copy (its silk ``matched_silk``) and carried onto ``garment``."""
    joint = capture.joint_of(garment, joint_name)
    pose = {joint.bone: tuple(rotation)}
    copy = coarse_copy(garment, iterations)
    try:
        with bound_to(garment, copy) as deform:
            deform.show_viewport = False  # the bind is kept; the garment need not follow every frame
            region = None
            if joint.region in copy.vertex_groups:
                region = scene_data.group_weights(copy, [joint.region])[:, 0] > 0
            with matched_silk(garment, copy, stiffness):
                posed = yield from simulate.settling(copy, garment.kimono.armature, pose, body, pins, quality, name,
                                                     region=region)
            copy.modifiers["Armature"].show_viewport = False
            deform.show_viewport = True
            copy.data.vertices.foreach_set("co", posed.astype(np.float32).ravel())
            copy.data.update()
            bpy.context.view_layer.update()
            carried = cloth.evaluated_positions(garment, bpy.context.evaluated_depsgraph_get())
    finally:
        remove(copy)
    return capture.to_rest(garment, pose, carried, name)
