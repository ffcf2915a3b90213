"""The lab's what-ifs around the fast guard (kimono_lab.guard_parts): with each variant, a garment
vertex inside a posed part of the body moves out of it, one outside stays, and taking it off
leaves nothing."""
import bpy
import numpy as np
import pytest
from conftest import SPHERE_RADIUS

from kimono_addon.blender.examples import cloth
from kimono_lab import guard_parts

RADIUS = SPHERE_RADIUS


def _positions(garment):
    bpy.context.view_layer.update()
    return cloth.evaluated_positions(garment, bpy.context.evaluated_depsgraph_get())


@pytest.mark.parametrize("settings", [{}, {"surface": True}, {"shared": 0.19, "boxed": True, "passes": 2},
                                      {"rigid": True, "passes": 2}, {"poses": 3, "covered_only": True}])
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
    guard_parts.remove(garment)
    assert set(bpy.data.objects) == objects and modifier.name not in garment.modifiers
    assert not [a for a in garment.data.attributes if a.name.startswith("kimono_guard_")]
    assert np.abs(_positions(garment) - before).max() < 1e-7
