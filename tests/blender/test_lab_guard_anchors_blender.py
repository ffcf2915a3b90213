"""The what-if guard bound to the skin (kimono_lab.guard_anchors_blender): its geometry nodes agree
with the readable ``push_out``, binding leaves the scene as it was, and it stands aside on a
changed body."""
import bpy
import numpy as np
import pytest
from closed_meshes import box

from kimono_addon.blender.examples import cloth
from kimono_lab import guard_anchors
from kimono_lab import guard_anchors_blender as anchors


@pytest.fixture
def dressed(example):
    assert example.import_targets() == {"FINISHED"}
    from kimono_lab.example_garment import animate_t_to_a

    animate_t_to_a(example.rig)
    body_v, body_t = box(centre=(0.0, 0.0, 1.0), size=(0.2, 0.15, 0.5))
    mesh = bpy.data.meshes.new("Body")
    mesh.from_pydata(body_v.tolist(), [], body_t.tolist())
    body = bpy.data.objects.new("Body", mesh)
    bpy.context.scene.collection.objects.link(body)
    # On the spine, so that it moves under the garment.
    body.parent = example.rig
    body.parent_type, body.parent_bone = "BONE", "Spine"
    body.matrix_parent_inverse = (example.rig.matrix_world @ example.rig.data.bones["Spine"].matrix_local).inverted()
    return example.garment, body


def _anchors(garment):
    return np.stack([np.array([d.value for d in garment.data.attributes[anchors.ATTRIBUTE.format(k)].data])
                     for k in range(anchors.COUNT)], axis=1)


def _state(garment):
    rig = garment.kimono.armature
    return ({b.name: tuple(b.matrix_basis.to_quaternion()) for b in rig.pose.bones}, rig.animation_data.action,
            bpy.context.scene.frame_current, [k.value for k in garment.data.shape_keys.key_blocks],
            [m.name for m in garment.modifiers], len(bpy.data.node_groups) - 1)


def _positions(garment, modifier, on):
    modifier.show_viewport = on
    bpy.context.view_layer.update()
    return cloth.evaluated_positions(garment, bpy.context.evaluated_depsgraph_get())


def test_guard_bound_to_the_skin_agrees_with_its_readable_form(dressed):
    garment, body = dressed
    scene = bpy.context.scene
    scene.frame_set(30)
    before = _state(garment)
    seen = []
    # A few of the range's poses: enough for this garment, and the test stays short.
    anchors.bind(garment, body, poses=anchors.range_poses(garment)[::25], progress=lambda done, total: seen.append(done))
    modifier = anchors.add_anchor_guard(garment, body, 0.01)
    after = _state(garment)
    assert after[:4] == before[:4]  # pose, action, frame and keys as they were
    assert after[4] == before[4] + [anchors.MODIFIER] and after[5] == before[5] + 1
    assert seen == list(range(1, len(seen) + 1)) and len(seen) > 5
    table = _anchors(garment)
    assert 0 < np.count_nonzero(table[:, 0] >= 0) < len(table)  # the vertices that come near the body, not all
    for frame in (1, 24, 48):
        scene.frame_set(frame)
        unguarded, guarded = _positions(garment, modifier, False), _positions(garment, modifier, True)
        skin = body.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        world = np.linalg.inv(np.array(garment.matrix_world)) @ np.array(body.matrix_world)
        positions = np.array([v.co[:] for v in skin.vertices]) @ world[:3, :3].T + world[:3, 3]
        normals = np.array([v.normal[:] for v in skin.vertices]) @ world[:3, :3].T
        expected = guard_anchors.push_out(unguarded, table, positions, normals, 0.01)
        assert np.abs(guarded - expected).max() < 1e-5
    assert np.any(np.abs(guarded - unguarded).max(axis=1) > 1e-3)  # it does move vertices
    # The body's mesh changes (a vertex more): its anchors no longer name the same skin, so the
    # modifier leaves the garment alone.
    body.data.vertices.add(1)
    body.data.update()
    assert np.abs(_positions(garment, modifier, True) - _positions(garment, modifier, False)).max() < 1e-7
    anchors.remove(garment)
    assert anchors.MODIFIER not in garment.modifiers
    assert not any(a.name.startswith("kimono_guard") for a in garment.data.attributes)
