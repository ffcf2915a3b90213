"""The what-if guard searched part by part (kimono_lab.guard_parts): a garment vertex inside a
posed part of the body moves out of it, one outside stays, taking it off leaves nothing, and a
file with it evaluates the same in plain Blender, without the add-on (a farm worker)."""
import bpy
import numpy as np
import pytest
from mathutils import Vector

from kimono_addon.blender.examples import cloth
from kimono_lab import guard_parts

RADIUS = 0.12


@pytest.fixture
def dressed(example):
    assert example.import_targets() == {"FINISHED"}
    rig, garment = example.rig, example.garment
    co = np.array([v.co[:] for v in garment.data.vertices])
    # On the garment, so that it has vertices inside; skinned to the spine, so that it moves.
    centre = garment.matrix_world @ Vector(co[np.argmin(np.linalg.norm(co - co.mean(axis=0), axis=1))])
    bpy.ops.mesh.primitive_uv_sphere_add(radius=RADIUS, location=centre, segments=48, ring_count=24)
    body = bpy.context.active_object
    body.name = "Body"
    group = body.vertex_groups.new(name="Spine")
    group.add(list(range(len(body.data.vertices))), 1.0, "REPLACE")
    body.modifiers.new("Armature", "ARMATURE").object = rig
    return garment, body


def _positions(garment):
    bpy.context.view_layer.update()
    return cloth.evaluated_positions(garment, bpy.context.evaluated_depsgraph_get())


@pytest.mark.parametrize("settings", [{}, {"surface": True}, {"shared": 0.19, "boxed": True, "passes": 2},
                                      {"rigid": True, "passes": 2}])
def test_vertices_inside_the_posed_part_move_out_and_the_others_stay(dressed, settings):
    garment, body = dressed
    rig = garment.kimono.armature
    spine = rig.pose.bones["Spine"]
    spine.rotation_mode = "QUATERNION"
    spine.rotation_quaternion = (0.9659, 0.2588, 0.0, 0.0)  # 30 degrees: the part must follow its bone
    before = _positions(garment)
    objects = set(bpy.data.objects)
    modifier, counts = guard_parts.add(garment, body, offset=0.003, **settings)
    assert set(counts) == {"Spine"}  # the one bone with skin
    after = _positions(garment)
    skin = body.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    world = np.array(body.matrix_world)
    posed = np.array([v.co[:] for v in skin.vertices]) @ world[:3, :3].T + world[:3, 3]
    middle = posed.mean(axis=0)
    to_garment = np.linalg.inv(np.array(garment.matrix_world))
    middle = to_garment[:3, :3] @ middle + to_garment[:3, 3]
    radius_before = np.linalg.norm(before - middle, axis=1)
    radius_after = np.linalg.norm(after - middle, axis=1)
    inside = radius_before < RADIUS - 0.005
    assert inside.sum() > 10  # the sphere does catch some of the garment
    assert radius_after[inside].min() > RADIUS - 0.002  # out to the skin's facets, within 2 mm
    far = radius_before > RADIUS + 0.02
    assert np.abs(after[far] - before[far]).max() < 1e-6
    guard_parts.remove(garment, body)
    assert set(bpy.data.objects) == objects and modifier.name not in garment.modifiers
    assert not [a for a in garment.data.attributes if a.name.startswith("kimono_guard_")]
    assert np.abs(_positions(garment) - before).max() < 1e-7


def test_a_file_with_the_guard_evaluates_the_same_without_the_add_on(dressed, tmp_path):
    # A farm worker opens the file with plain Blender: the helpers, their Armature modifiers and
    # the geometry nodes must do all the guard's work.
    from test_lifecycle import run_blender_python

    garment, body = dressed
    spine = garment.kimono.armature.pose.bones["Spine"]
    spine.rotation_mode = "QUATERNION"
    spine.rotation_quaternion = (0.9659, 0.2588, 0.0, 0.0)
    unguarded = _positions(garment)
    guard_parts.add(garment, body, offset=0.003, shared=0.19, covered_only=True, boxed=True, passes=2)
    guarded = _positions(garment)
    assert np.abs(guarded - unguarded).max() > 0.005  # the guard does move the garment here
    path = tmp_path / "guarded.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    plain = run_blender_python(f"""
        import json, bpy
        import numpy as np
        import addon_utils
        assert not any(m.__name__.startswith("kimono") for m in addon_utils.modules() if addon_utils.check(m.__name__)[1])
        bpy.ops.wm.open_mainfile(filepath={str(path)!r})
        garment = bpy.data.objects[{garment.name!r}]
        mesh = garment.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        co = np.empty(len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("co", co)
        print("RESULT " + json.dumps(co.tolist()))
    """, tmp_path)
    assert np.abs(np.array(plain).reshape(-1, 3) - guarded).max() < 1e-5
