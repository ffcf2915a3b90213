"""The fast body guard (kimono_addon.blender.guard.parts, the body searched part by part): a garment
vertex inside a posed part of the body moves out of it and one outside stays; by default it plays
in the viewport and the exact guard is applied in renders; taking the guard off leaves nothing;
and a file with it evaluates the same in plain Blender, without the add-on (a farm worker)."""
import bpy
import numpy as np
import pytest
from conftest import SPHERE_RADIUS
from mathutils import Vector

from kimono_addon.blender import scene_data
from kimono_addon.blender.examples import cloth
from kimono_addon.blender.guard import body_guard, parts

TURNED = (0.9659, 0.2588, 0.0, 0.0)  # 30 degrees about x: the part must follow its bone


def _positions(garment):
    bpy.context.view_layer.update()
    return cloth.evaluated_positions(garment, bpy.context.evaluated_depsgraph_get())


def _turn_spine(garment):
    spine = garment.kimono.armature.pose.bones["Spine"]
    spine.rotation_mode = "QUATERNION"
    spine.rotation_quaternion = TURNED


def _radii(garment, body, positions):
    """Each garment vertex's distance from the posed sphere's centre."""
    skin = body.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    world = np.array(body.matrix_world)
    posed = np.array([v.co[:] for v in skin.vertices]) @ world[:3, :3].T + world[:3, 3]
    to_garment = np.linalg.inv(np.array(garment.matrix_world))
    middle = to_garment[:3, :3] @ posed.mean(axis=0) + to_garment[:3, 3]
    return np.linalg.norm(positions - middle, axis=1)


def _out_and_others_still(garment, body, before, after):
    inside = _radii(garment, body, before) < SPHERE_RADIUS - 0.005
    assert inside.sum() > 10  # the sphere does catch some of the garment
    assert _radii(garment, body, after)[inside].min() > SPHERE_RADIUS - 0.002  # out to the skin's facets
    far = _radii(garment, body, before) > SPHERE_RADIUS + 0.02
    assert np.abs(after[far] - before[far]).max() < 1e-6
    return inside


def test_by_default_the_fast_guard_plays_and_moves_out_what_is_inside_the_posed_part(dressed):
    garment, body = dressed
    _turn_spine(garment)
    before = _positions(garment)
    objects = set(bpy.data.objects)
    body_guard.add_body_guard(garment, body, 0.003)
    assert body_guard.ways(garment) == ("FAST", "EXACT")
    fast = garment.modifiers[parts.MODIFIER]
    assert fast.show_viewport and not fast.show_render
    assert all(not m.show_viewport and m.show_render for m in body_guard.exact_modifiers(garment))
    assert len(body_guard.exact_modifiers(garment)) == 2
    assert list(garment.modifiers)[-1] == fast  # after the skinning
    helpers = parts.helpers_of(garment)
    assert [h.name for h in helpers] == ["Body Part Spine"]  # the one bone with skin
    assert all(h.hide_viewport and h.hide_render and h.parent == body for h in helpers)
    _out_and_others_still(garment, body, before, _positions(garment))
    # The exact guard in the viewport instead: it moves the same vertices out.
    body_guard.set_ways(garment, "EXACT", "EXACT")
    assert body_guard.ways(garment) == ("EXACT", "EXACT") and not fast.show_viewport
    _out_and_others_still(garment, body, before, _positions(garment))
    body_guard.set_ways(garment, "OFF", "OFF")
    assert np.abs(_positions(garment) - before).max() < 1e-7
    assert body_guard.remove_body_guard(garment)
    assert set(bpy.data.objects) == objects and body_guard.guard_modifiers(garment) == []
    assert not [t for t in bpy.data.node_groups if t.get(parts.OWNER) is not None]
    assert np.abs(_positions(garment) - before).max() < 1e-7


def test_a_copy_of_the_garment_keeps_its_guard_when_the_original_loses_its_own(dressed):
    garment, body = dressed
    _turn_spine(garment)
    body_guard.add_body_guard(garment, body, 0.003)
    guarded = _positions(garment)
    copy = garment.copy()  # as Duplicate does: the same node group, the same helpers
    copy.data = garment.data.copy()
    bpy.context.scene.collection.objects.link(copy)
    body_guard.remove_body_guard(garment)
    assert parts.helpers_of(garment) and copy.modifiers[parts.MODIFIER].node_group is not None
    np.testing.assert_allclose(_positions(copy), guarded, atol=1e-6)
    body_guard.remove_body_guard(copy)  # the last user: all of it goes
    assert not parts.helpers_of(garment) and not [t for t in bpy.data.node_groups if t.get(parts.OWNER)]


def test_the_helpers_leave_the_body_and_its_shape_keys_as_they_were(dressed):
    garment, body = dressed
    body.shape_key_add(name="Basis")
    key = body.shape_key_add(name="Breathe")
    key.value = 0.5
    before = scene_data.vertex_positions(body.data)
    body_guard.add_body_guard(garment, body, 0.003)
    helpers = parts.helpers_of(garment)
    assert helpers and all(h.data.shape_keys is None and h.data is not body.data for h in helpers)
    assert [k.name for k in body.data.shape_keys.key_blocks] == ["Basis", "Breathe"] and key.value == 0.5
    np.testing.assert_array_equal(scene_data.vertex_positions(body.data), before)
    # The helper's vertices are the part's skin: as many as the part holds, at the body's rest.
    (name, indices), = parts.parts(garment, body)
    assert len(helpers[0].data.vertices) == len(indices)
    np.testing.assert_allclose(np.sort(scene_data.vertex_positions(helpers[0].data), axis=0),
                               np.sort(before[indices], axis=0))


def test_the_parts_follow_whatever_deforms_the_body_after_its_armature(dressed):
    # A body smoothed after its skinning (the sample body's Corrective Smooth) and breathing by a
    # shape key: the parts must be where the evaluated body is, or the guard would push the
    # garment out of skin that is not there.
    garment, body = dressed
    _turn_spine(garment)
    body.shape_key_add(name="Basis")
    breathe = body.shape_key_add(name="Breathe")
    rest = scene_data.vertex_positions(body.data)
    middle = rest.mean(axis=0)
    breathe.data.foreach_set("co", (middle + (rest - middle) * 1.25).ravel())  # the sphere 25% larger
    breathe.value = 1.0
    swell = body.modifiers.new("Swell", "DISPLACE")  # after the Armature modifier, as a Corrective Smooth is
    swell.strength, swell.mid_level = 0.01, 0.0
    before = _positions(garment)
    body_guard.add_body_guard(garment, body, 0.003)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    posed = scene_data.vertex_positions(body.evaluated_get(depsgraph).data)
    helpers = parts.helpers_of(garment)
    (name, indices), = parts.parts(garment, body)
    part = scene_data.vertex_positions(helpers[0].evaluated_get(depsgraph).data)
    np.testing.assert_allclose(part, posed[indices], atol=1e-6)
    # The garment is pushed out of the larger body: to its radius, not the plain sphere's.
    radius = SPHERE_RADIUS * 1.25 + 0.01
    start = _radii(garment, body, before)
    inside = (start > radius - 0.05) & (start < radius - 0.005)  # not as deep as the guard gives up at
    assert (inside & (start > SPHERE_RADIUS + 0.005)).sum() >= 5  # outside the sphere as it was modelled
    assert _radii(garment, body, _positions(garment))[inside].min() > radius - 0.004


def test_a_body_whose_modifiers_change_its_vertices_gets_the_exact_guard_only(dressed):
    garment, body = dressed
    body.modifiers.new("Subdivision", "SUBSURF").levels = 1  # the parts take the body's vertices by index
    body_guard.add_body_guard(garment, body, 0.003)
    assert parts.MODIFIER not in garment.modifiers and not parts.helpers_of(garment)
    assert body_guard.ways(garment) == ("EXACT", "EXACT")


def test_regions_only_limits_the_fast_guard_too(dressed):
    garment, body = dressed
    # The sphere moved onto the edge of the joints' regions, so that it takes in both kinds.
    regions = [j.region for j in garment.kimono.joints if j.region]
    in_region = (scene_data.group_weights(garment, regions) > 0).any(axis=1)
    co = scene_data.vertex_positions(garment.data)
    edge = np.flatnonzero(in_region)[np.argmin(
        np.linalg.norm(co[in_region][:, None] - co[~in_region][None, ::7], axis=2).min(axis=1))]
    body.location = garment.matrix_world @ Vector(co[edge])
    before = _positions(garment)
    body_guard.add_body_guard(garment, body, 0.003)
    everywhere = _positions(garment)
    body_guard.add_body_guard(garment, body, 0.003, regions_only=True)
    limited = _positions(garment)
    guarded = scene_data.group_weights(garment, [body_guard.GUARD])[:, 0] > 0
    moved = np.linalg.norm(everywhere - before, axis=1) > 1e-6
    assert moved[guarded].any() and moved[~guarded].any()  # the sphere reaches both kinds
    assert np.abs(limited[~guarded] - before[~guarded]).max() < 1e-7
    np.testing.assert_allclose(limited[guarded], everywhere[guarded], atol=1e-6)


def test_the_tab_switches_which_guard_runs_where(dressed):
    garment, body = dressed
    settings = garment.kimono
    assert (settings.guard_viewport, settings.guard_render) == ("OFF", "OFF")  # no guard yet
    settings.guard_viewport = "FAST"  # nothing to switch: no error, nothing made
    assert body_guard.guard_modifiers(garment) == []
    assert bpy.ops.kimono.add_body_guard(body="Body") == {"FINISHED"}
    assert (settings.guard_viewport, settings.guard_render) == ("FAST", "EXACT")
    settings.guard_render = "FAST"
    assert garment.modifiers[parts.MODIFIER].show_render
    assert not any(m.show_render for m in body_guard.exact_modifiers(garment))
    settings.guard_viewport = "OFF"
    assert not any(m.show_viewport for m in body_guard.guard_modifiers(garment))
    garment.modifiers[parts.MODIFIER].show_viewport = True  # switched in the modifier stack
    assert settings.guard_viewport == "FAST"
    assert bpy.ops.kimono.add_body_guard(body="Body", viewport="EXACT", render="OFF") == {"FINISHED"}
    assert (settings.guard_viewport, settings.guard_render) == ("EXACT", "OFF")


class _ReadEngine(bpy.types.RenderEngine):
    """A render engine that renders nothing: it keeps the garment's positions as the render sees them."""
    bl_idname = "KIMONO_TEST_READ"
    bl_label = "Read positions"
    seen = {}

    def render(self, depsgraph):
        garment = bpy.data.objects[_ReadEngine.seen["name"]]
        _ReadEngine.seen["co"] = cloth.evaluated_positions(garment, depsgraph)
        result = self.begin_result(0, 0, self.size_x, self.size_y)
        self.end_result(result)


@pytest.fixture
def read_engine():
    bpy.utils.register_class(_ReadEngine)
    yield _ReadEngine
    bpy.utils.unregister_class(_ReadEngine)


@pytest.mark.parametrize("render", ["EXACT", "FAST", "OFF"])
def test_a_render_applies_the_guard_chosen_for_renders(dressed, read_engine, render):
    garment, body = dressed
    _turn_spine(garment)
    unguarded = _positions(garment)
    body_guard.add_body_guard(garment, body, 0.003, viewport="OFF" if render != "OFF" else "FAST", render=render)
    scene = bpy.context.scene
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.render.engine = read_engine.bl_idname
    scene.render.resolution_x = scene.render.resolution_y = 8
    read_engine.seen.clear()
    read_engine.seen["name"] = garment.name
    bpy.ops.render.render()
    rendered = read_engine.seen["co"]
    body_guard.set_ways(garment, render, "OFF")  # the same way, in the viewport
    np.testing.assert_allclose(rendered, _positions(garment), atol=1e-6)
    assert (np.abs(rendered - unguarded).max() > 0.005) == (render != "OFF")


def test_a_file_with_the_fast_guard_evaluates_the_same_without_the_add_on(dressed, tmp_path):
    # A farm worker opens the file with plain Blender: the helpers, their Armature modifiers and
    # the geometry nodes must do all the guard's work.
    from test_lifecycle import run_blender_python

    garment, body = dressed
    _turn_spine(garment)
    unguarded = _positions(garment)
    body_guard.add_body_guard(garment, body, 0.003)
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
