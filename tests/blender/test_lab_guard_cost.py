"""The coarse cage of the cost check (kimono_lab.guard_cost_check.cage): fewer faces, posed by
the body's bones as the body is."""
import bpy
import numpy as np

from kimono_addon.blender.examples import cloth
from kimono_lab import guard_cost_check


def test_the_cage_is_coarser_and_follows_the_bones(example):
    rig = example.rig
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.1, location=rig.pose.bones["Spine"].tail, segments=48,
                                         ring_count=24)
    body = bpy.context.active_object
    body.vertex_groups.new(name="Spine").add(list(range(len(body.data.vertices))), 1.0, "REPLACE")
    body.modifiers.new("Armature", "ARMATURE").object = rig
    cage = guard_cost_check.cage(body, 0.1)
    assert cage is not body and cage.data is not body.data
    triangles = sum(len(p.vertices) - 2 for p in body.data.polygons)
    assert 0 < len(cage.data.polygons) <= 0.11 * triangles  # Decimate's ratio is of triangles
    assert [m.type for m in cage.modifiers] == ["ARMATURE"] and cage.modifiers[0].object == rig
    assert len(body.data.polygons) == 48 * 24  # the body is untouched
    spine = rig.pose.bones["Spine"]
    spine.rotation_mode = "XYZ"
    spine.rotation_euler = (1.5708, 0.0, 0.0)  # the bone's tail swings: the cage must follow, as the body does
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    body_moved = cloth.evaluated_positions(body, depsgraph).mean(axis=0)
    cage_moved = cloth.evaluated_positions(cage, depsgraph).mean(axis=0)
    assert np.linalg.norm(cage_moved - body_moved) < 0.01
    rest = np.array([v.co[:] for v in cage.data.vertices]).mean(axis=0)
    assert np.linalg.norm(cage_moved - rest) > 0.5 * spine.length
