"""The automatic-threshold, -power and -region operators, the CLI's build --auto-regions
--auto-thresholds --auto-powers, and the body guard."""
import json
import os
import subprocess
import sys

import bpy
import numpy as np
import pytest

from kimono_addon.blender import compat, scene_data
from kimono_addon.blender import garment as garment_model
from kimono_addon.blender.fit import choose
from kimono_addon.blender.guard import body_guard
from kimono_addon.blender.guard import rays as guard_rays
from kimono_addon.core import fidelity

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
KIMONO = os.path.join(REPO, "assets", "kimono")
CLI = os.path.join(REPO, "scripts", "kimono_cli.py")


def _chosen_by_core(garment, fit):
    """What ``fit`` (a ``fidelity.auto_*``) chooses for the garment, with its database and regions."""
    database = garment_model.database_of(garment)
    deltas, weights = choose.key_space(garment, database)
    return database, weights, fit(database, deltas, weights)


def test_operator_sets_the_thresholds_core_chooses(example):
    example.import_targets()
    garment = example.garment
    *_, expected = _chosen_by_core(garment, fidelity.auto_thresholds)
    assert bpy.ops.kimono.auto_thresholds() == {"FINISHED"}
    for joint in garment.kimono.joints:
        assert joint.threshold == pytest.approx(expected[joint.name]["threshold"], rel=1e-6)
    scored = [c for c in expected.values() if c["error_mm"] is not None]
    assert scored and all(c["error_mm"] <= c["current_error_mm"] + 1e-9 for c in scored)
    assert garment_model.database_of(garment).joints[0].threshold == garment.kimono.joints[0].threshold


def test_operator_sets_the_powers_core_chooses_and_keeps_the_mode(example):
    example.import_targets()
    garment = example.garment
    garment.kimono.mode = "smooth"
    *_, expected = _chosen_by_core(garment, fidelity.auto_powers)
    assert bpy.ops.kimono.auto_powers() == {"FINISHED"}
    assert garment.kimono.mode == "smooth"
    for joint in garment.kimono.joints:
        assert joint.power == pytest.approx(expected[joint.name]["power"])
    scored = [c for c in expected.values() if c["error_mm"] is not None]
    assert scored and all(c["error_mm"] <= c["current_error_mm"] + 1e-9 for c in scored)
    garment.kimono.mode = "fitted"
    assert [j.power for j in garment_model.database_of(garment).joints] == [j.power for j in garment.kimono.joints]


def test_operator_splits_overlapping_regions_as_core_chooses(example):
    example.import_targets()
    garment = example.garment
    database, weights, expected = _chosen_by_core(garment, fidelity.auto_regions)
    assert expected["overlapping"] > 0 and expected["error_mm"] < expected["current_error_mm"]
    assert bpy.ops.kimono.auto_regions() == {"FINISHED"}
    _, written = choose.key_space(garment, database)
    for joint in database.joints:  # vertex group weights are float32
        np.testing.assert_allclose(written[joint.name], expected["weights"][joint.name], atol=1e-6)
    np.testing.assert_allclose(sum(written.values()), sum(weights.values()), atol=1e-6)
    # The keys' masks are the groups: the evaluated garment follows the new regions.
    assert all(garment.data.shape_keys.key_blocks[t.name].vertex_group for t in database.targets)


def test_auto_regions_refuse_joints_sharing_a_group_and_change_nothing(example):
    example.import_targets()
    garment = example.garment
    joints = garment.kimono.joints
    joints[1].region = joints[0].region
    before = choose.key_space(garment, garment_model.database_of(garment))[1]
    with pytest.raises(RuntimeError, match="share the region vertex group"):
        bpy.ops.kimono.auto_regions()
    after = choose.key_space(garment, garment_model.database_of(garment))[1]
    assert all(np.array_equal(before[j], after[j]) for j in before)


@pytest.mark.parametrize("operator, setting", [("auto_thresholds", "threshold"), ("auto_powers", "power"),
                                               ("auto_regions", "region")])
def test_operator_refuses_a_garment_whose_keys_are_gone(example, operator, setting):
    example.import_targets()
    garment = example.garment
    # The operator, as from the UI: Object.shape_key_remove from Python crashes Blender 4.5 and
    # 5.0 at the next update when the Key has drivers with variables (README, Known issues).
    garment.active_shape_key_index = 1
    with bpy.context.temp_override(object=garment, active_object=garment):
        assert bpy.ops.object.shape_key_remove() == {"FINISHED"}
    before = [getattr(j, setting) for j in garment.kimono.joints]
    groups = scene_data.group_weights(garment, [j.region for j in garment.kimono.joints])
    with pytest.raises(RuntimeError, match="shape keys missing"):
        getattr(bpy.ops.kimono, operator)()
    assert [getattr(j, setting) for j in garment.kimono.joints] == before
    assert np.array_equal(scene_data.group_weights(garment, [j.region for j in garment.kimono.joints]), groups)


def test_cli_build_with_auto_thresholds_and_powers(tmp_path):
    out = tmp_path / "kimono.blend"
    done = subprocess.run([sys.executable, CLI, "build", "--garment", "Kimono", "--manifest",
                           os.path.join(KIMONO, "manifest.json"), "--armature", os.path.join(KIMONO, "base.blend"),
                           "--out", str(out), "--auto-regions", "--auto-thresholds", "--auto-powers", "--body-guard", "Body"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "body guard: 'Kimono' kept outside 'Body'" in done.stdout
    regions = next(s for s in done.stdout.splitlines() if s.startswith("automatic regions:"))
    assert "10143 vertices in more than one region split anew (leave-one-out " in regions
    line = next(s for s in done.stdout.splitlines() if s.startswith("automatic thresholds:"))
    assert "ShoulderLeft 0.024 -> " in line and "ElbowRight 0.056 -> " in line
    powers = next(s for s in done.stdout.splitlines() if s.startswith("automatic powers:"))
    assert "ShoulderLeft 2 -> " in powers and "leave-one-out" in powers
    evaluated = subprocess.run([sys.executable, CLI, "evaluate", str(out), "--frames", "1:1"],
                               capture_output=True, text=True, timeout=120)
    assert evaluated.returncode == 0, evaluated.stderr
    first = next(s for s in evaluated.stdout.splitlines() if s.startswith("{"))
    joints = json.loads(first)["database"]["joints"]
    manifest = json.load(open(os.path.join(KIMONO, "manifest.json")))["joints"]
    assert all(joints[name]["threshold"] != pytest.approx(manifest[name]["threshold"]) for name in manifest)
    bpy.ops.wm.open_mainfile(filepath=str(out))
    garment = bpy.data.objects["Kimono"]
    guard = garment.modifiers["KimonoBodyGuard"]
    assert guard.target == bpy.data.objects["Body Exposed Skin"]  # saved with the scene
    from kimono_addon.blender.pipeline import render

    # render --skinning-only (and the demo's cloth) compare with the garment as if without the add-on.
    render.skinning_only([garment])
    switched = body_guard.guard_modifiers(garment)
    assert [m.type for m in switched] == ["SHRINKWRAP", "NODES", "NODES"]  # the exact guard's two, the fast one
    assert not any(m.show_render or m.show_viewport for m in switched)
    assert not garment.kimono.enabled and all(garment.data.shape_keys.key_blocks[t.name].value == 0.0
                                              for t in garment.kimono.targets)


def test_cli_build_refuses_a_missing_body(tmp_path):
    out = tmp_path / "kimono.blend"
    done = subprocess.run([sys.executable, CLI, "build", "--garment", "Kimono", "--manifest",
                           os.path.join(KIMONO, "manifest.json"), "--armature", os.path.join(KIMONO, "base.blend"),
                           "--out", str(out), "--body-guard", "Bdoy"], capture_output=True, text=True, timeout=120)
    assert done.returncode != 0 and "no object named 'Bdoy' (meshes: Body)" in done.stderr
    assert not out.exists()


def test_cli_build_guards_the_regions_only_when_asked(tmp_path):
    out = tmp_path / "kimono.blend"
    base = [sys.executable, CLI, "build", "--garment", "Kimono", "--manifest", os.path.join(KIMONO, "manifest.json"),
            "--armature", os.path.join(KIMONO, "base.blend"), "--out", str(out), "--body-guard-regions-only"]
    refused = subprocess.run(base, capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2 and "--body-guard-regions-only needs --body-guard BODY" in refused.stderr
    refused = subprocess.run(base[:-1] + ["--body-guard-render", "fast"], capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2 and "--body-guard-render need --body-guard BODY" in refused.stderr
    assert not out.exists()
    done = subprocess.run(base + ["--body-guard", "Body", "--body-guard-viewport", "exact"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "body guard: the joints' regions of 'Kimono' kept outside 'Body': exact in the viewport, exact in renders" \
        in done.stdout
    bpy.ops.wm.open_mainfile(filepath=str(out))
    garment = bpy.data.objects["Kimono"]
    assert body_guard.ways(garment) == ("EXACT", "EXACT")
    shrinkwrap, rays, _fast = body_guard.guard_modifiers(garment)
    assert shrinkwrap.vertex_group == body_guard.GUARD
    weight = guard_rays.node_groups.input_identifier(rays.node_group, "Weight")
    assert compat.modifier_input_attribute(rays, weight) == body_guard.GUARD


def _inside(garment, body, sleeves_only=True):
    """How many sleeve (or garment) vertices are inside the body, and the deepest (the
    analysis's measure; the body and garment stand at the origin unrotated)."""
    from kimono_addon.blender import scene_data
    from kimono_lab import fidelity_motion

    depsgraph = bpy.context.evaluated_depsgraph_get()
    co = scene_data.vertex_positions(garment.evaluated_get(depsgraph).data)
    sleeves = scene_data.group_weights(garment, [j.region for j in garment.kimono.joints]).max(axis=1) > 0
    depth = fidelity_motion.signed_depths(fidelity_motion.body_surface(body, depsgraph), co[sleeves] if sleeves_only else co)
    return int(np.count_nonzero(depth < 0)), float(max(0.0, -depth.min()))


def test_body_guard_keeps_the_garment_outside_the_body(tmp_path):
    from kimono_lab import accuracy

    bpy.ops.wm.open_mainfile(filepath=accuracy.build_scene(str(tmp_path)))
    scene = accuracy.Scene()
    garment, body = scene.garment, bpy.data.objects["Body"]
    database = garment_model.database_of(garment)
    bones = {"LeftArm": (0.9239, 0.0, 0.0, -0.3827), "RightArm": (0.9239, 0.0, 0.0, 0.3827)}  # 45 deg down
    scene.pose(bones)
    ratios = database.evaluate(accuracy.joint_rotations(database, bones)).ratios
    scene.evaluated({t.name: float(r) for t, r in zip(database.targets, ratios)})
    count, _ = _inside(garment, body)
    assert count > 100  # the blend alone leaves sleeve vertices inside the body
    bpy.context.view_layer.objects.active = garment
    assert bpy.ops.kimono.add_body_guard(body="Body", offset=0.003, regions_only=True, viewport="EXACT") == {"FINISHED"}
    modifier, rays, fast = garment.modifiers[-3:]
    assert fast.name == "KimonoBodyGuardParts" and not fast.show_viewport
    assert modifier.type == "SHRINKWRAP" and modifier.wrap_mode == "OUTSIDE" and modifier.vertex_group == "KimonoBodyGuard"
    assert rays.type == "NODES" and rays.node_group.get("kimono_guard_rays") is not None
    assert garment.modifiers[0].type == "ARMATURE"
    bpy.context.view_layer.update()
    count, deepest = _inside(garment, body)
    assert deepest < 0.002, (count, deepest)
    assert bpy.ops.kimono.add_body_guard(body="Body", viewport="EXACT") == {"FINISHED"}  # the whole garment
    assert list(garment.modifiers[-3:-1]) == [modifier, rays] and modifier.vertex_group == ""
    assert "KimonoBodyGuard" not in garment.vertex_groups  # the regions' group goes with them
    bpy.context.view_layer.update()
    count, deepest = _inside(garment, body, sleeves_only=False)
    assert deepest < 0.002, (count, deepest)
    body_guard.set_ways(garment, "FAST")  # the default in the viewport
    bpy.context.view_layer.update()
    count, deepest = _inside(garment, body, sleeves_only=False)
    assert count <= 10 and deepest < 0.005, (count, deepest)  # an approximation: a few stay, shallow
    with pytest.raises(RuntimeError, match="another object"):
        bpy.ops.kimono.add_body_guard(body="Kimono")


def test_body_guard_refuses_a_missing_body(example):
    example.import_targets()
    with pytest.raises(RuntimeError, match="no object named"):
        bpy.ops.kimono.add_body_guard(body="NoSuchBody")
    with pytest.raises(RuntimeError, match="choose the body"):
        bpy.ops.kimono.add_body_guard()  # from the tab's button, nothing chosen in its dialog
    assert "KimonoBodyGuard" not in example.garment.modifiers


def test_body_guard_picks_the_other_selected_mesh(blank):
    garment = _mesh_object("Cloth", [(0.0, 0.0, 0.0)], [])
    body = _mesh_object("Body", [(0.0, 0.0, 0.0)], [])
    rig = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
    assert body_guard.selected_body(garment, [garment, body, rig]) == body
    assert body_guard.selected_body(garment, [garment]) is None
    other = _mesh_object("Other", [(0.0, 0.0, 0.0)], [])
    assert body_guard.selected_body(garment, [garment, body, other]) is None  # which one: the dialog asks


def _mesh_object(name, vertices, faces):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v) for v in vertices], [], [tuple(f) for f in faces])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _arm(rings_x, half=0.1):
    """A closed square tube along x with a ring of four vertices at each of ``rings_x``."""
    square = [(-half, -half), (half, -half), (half, half), (-half, half)]
    vertices = [(x, y, z) for x in rings_x for y, z in square]
    faces = [(4 * r + i, 4 * r + (i + 1) % 4, 4 * (r + 1) + (i + 1) % 4, 4 * (r + 1) + i)
             for r in range(len(rings_x) - 1) for i in range(4)]
    last = 4 * (len(rings_x) - 1)
    return vertices, faces + [(3, 2, 1, 0), (last, last + 1, last + 2, last + 3)]


def _trunk_and_arm():
    import bmesh
    from closed_meshes import box

    trunk_vertices, trunk_triangles = box(size=(1.2, 1.2, 1.2))
    arm_vertices, arm_faces = _arm((0.5, 0.53, 0.56, 0.59, 0.615, 0.64))
    body = _mesh_object("Body", list(map(tuple, trunk_vertices)) + arm_vertices,
                        [tuple(t) for t in trunk_triangles] + [tuple(8 + i for i in f) for f in arm_faces])
    mesh = bmesh.new()
    mesh.from_mesh(body.data)
    bmesh.ops.recalc_face_normals(mesh, faces=mesh.faces)  # outwards, whatever the winding above
    mesh.to_mesh(body.data)
    mesh.free()
    return body


def _evaluated(obj):
    bpy.context.view_layer.update()
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    return np.array([v.co[:] for v in mesh.vertices])


def _patch(center, half=0.01):
    """The four corners of a small square facing +x at ``center``, and its face."""
    x, y, z = center
    return [(x, y - half, z - half), (x, y + half, z - half), (x, y + half, z + half), (x, y - half, z + half)]


def test_ray_test_moves_out_what_is_inside_the_body_by_crossings(blank):
    # One body mesh of four closed boxes: a trunk (-0.6 to 0.6), an arm resting 2 mm off its
    # +x side (0.602 to 1.0, |y| and |z| up to 0.1), a hand pushed into it 2 cm below its top
    # (z from 0.5 to 0.58), and a leg pushed 1 mm into its -x side (-0.9 to -0.599, around
    # z = -0.3). Small patches facing +x (the way their rays go) stand in for cloth.
    from closed_meshes import box, joined

    vertices, triangles = joined(box(size=(1.2, 1.2, 1.2)), box((0.801, 0.0, 0.0), (0.398, 0.2, 0.2)),
                                 box((-0.2, 0.3, 0.54), (0.2, 0.2, 0.08)), box((-0.7495, 0.0, -0.3), (0.301, 0.2, 0.2)))
    body = _mesh_object("Body", list(map(tuple, vertices)), [tuple(t) for t in triangles])
    centers = [(0.55, 0.0, 0.0), (0.55, 0.3, 0.0), (0.8, 0.05, 0.02), (-0.2, 0.3, 0.56), (-0.595, 0.0, -0.3),
               (0.0, 0.0, 1.5), (0.0, -0.3, 0.0)]
    garment = _mesh_object("Cloth", [v for c in centers for v in _patch(c)],
                           [tuple(range(4 * i, 4 * i + 4)) for i in range(len(centers))])
    group = garment.vertex_groups.new(name="Guarded")
    group.add(list(range(24)), 1.0, "REPLACE")  # all but the last patch
    guard_rays.add_ray_test(garment, body, body, 0.003, vertex_group="Guarded")
    co = _evaluated(garment)
    # Inside the trunk, the arm 2 mm ahead of its side: half way to the arm.
    assert co[0:4, 0] == pytest.approx([0.601] * 4, abs=1e-5)
    assert co[4:8, 0] == pytest.approx([0.603] * 4, abs=1e-5)  # nothing ahead: 3 mm out
    assert co[8:12, 1] == pytest.approx([0.103] * 4, abs=1e-5)  # in the arm: out of its nearer side
    # In the hand and the trunk both: the hand's nearest side (its top) is inside the trunk, so
    # out past where its normal leaves the trunk, 2 cm on.
    assert co[12:16, 2] == pytest.approx([0.603] * 4, abs=1e-5)
    # In the trunk, nearest the leg's buried end, whose normal runs on inside the trunk for
    # longer than MAX_EXIT: any step along it goes deeper, so on the end itself, 1 mm deep.
    assert co[16:20, 0] == pytest.approx([-0.599] * 4, abs=1e-5)
    # Outside, and inside but without weight: not moved.
    assert co[20:] == pytest.approx(np.array([v for c in centers[5:] for v in _patch(c)]))
    assert garment.modifiers["KimonoBodyGuardRays"].node_group.get("kimono_guard_rays") == guard_rays.VERSION
    evaluated = garment.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    assert guard_rays.CROSSINGS_ATTRIBUTE not in evaluated.attributes  # the count is the modifier's own


def test_ray_test_counts_skin_crossed_micrometres_apart_and_turns_from_the_body(blank):
    # A part (x from 0.2 to 0.4), and beyond it a fold of skin 3 micrometres thick (a closed
    # slab at x = 0.5), as skinning squeezes skin. A patch inside the part, facing the fold, is
    # inside only if the ray's count takes in both sides of the fold. A second patch inside the
    # part faces a small box nested in it: its ray first meets skin from outside, so the walk
    # turns and counts from the part's -x side instead.
    from closed_meshes import box, joined

    vertices, triangles = joined(box((0.3, 0.0, 0.0), (0.2, 0.4, 0.4)), box((0.5000015, 0.0, 0.0), (0.000003, 0.4, 0.4)),
                                 box((0.31, 0.1, 0.0), (0.02, 0.1, 0.1)))
    body = _mesh_object("Body", list(map(tuple, vertices)), [tuple(t) for t in triangles])
    centers = [(0.35, 0.0, -0.1), (0.24, 0.1, 0.0)]
    garment = _mesh_object("Cloth", [v for c in centers for v in _patch(c)],
                           [tuple(range(4 * i, 4 * i + 4)) for i in range(len(centers))])
    guard_rays.add_ray_test(garment, body, body, 0.003)
    co = _evaluated(garment)
    assert co[0:4, 0] == pytest.approx([0.403] * 4, abs=1e-5)  # out of the part's nearer side, +x
    assert co[4:8, 0] == pytest.approx([0.197] * 4, abs=1e-5)  # and -x


def test_body_guard_pushes_cloth_out_of_a_part_another_is_buried_in(blank):
    # A trunk (box from -0.6 to 0.6) with a stub of an arm (rings at x = 0.5 ... 0.64) pushed into
    # its side, one mesh, as skinning leaves a body. A garment vertex at x = 0.45 is inside the
    # trunk; its nearest surface is the arm's buried end at 0.5, whose side it is outside of.
    body = _trunk_and_arm()
    garment = _mesh_object("Cloth", [(0.45, 0.0, 0.0), (0.0, 0.0, 1.5)], [])

    def guarded(**options):
        body_guard.add_body_guard(garment, body, 0.003, **options)
        return _evaluated(garment)

    assert guarded(exposed_only=False, ray_test=False)[0] == pytest.approx((0.45, 0.0, 0.0))  # left inside the trunk
    assert "KimonoBodyGuardRays" not in garment.modifiers
    # Against the exposed skin, the Shrinkwrap alone moves it out of the trunk through its side,
    # into the arm; the ray test then finds it inside the arm and moves it out past the arm's end.
    assert guarded(ray_test=False)[0] == pytest.approx((0.603, 0.0, 0.0), abs=1e-5)
    co = guarded()  # the defaults
    helper = bpy.data.objects["Body Exposed Skin"]
    assert garment.modifiers["KimonoBodyGuard"].target == helper and helper.hide_viewport and helper.hide_render
    assert co[0] == pytest.approx((0.643, 0.0, 0.0), abs=1e-5)
    assert co[1] == pytest.approx((0.0, 0.0, 1.5))  # outside already: not moved
    # The measuring scripts switch settings without rebuilding the guard.
    body_guard.switch_body_guard(garment, body, ray_test=False)
    assert _evaluated(garment)[0] == pytest.approx((0.603, 0.0, 0.0), abs=1e-5)
    body_guard.switch_body_guard(garment, body, on=False)
    assert _evaluated(garment)[0] == pytest.approx((0.45, 0.0, 0.0))
    body_guard.switch_body_guard(garment, body)
    assert _evaluated(garment)[0] == pytest.approx((0.643, 0.0, 0.0), abs=1e-5)
    exposed = helper.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    kept = np.array([v.co[:] for v in exposed.vertices])
    # Dropped: the arm's rings inside the trunk (their rays run inside it) and the two beyond
    # them, here the whole stub.
    assert len(kept) == 8 and sorted(set(np.round(kept[:, 0], 6))) == [-0.6, 0.6]
    body.name = "Torso"
    tree = helper.modifiers[0].node_group
    tree["kimono_exposed_skin"] = 0  # as a file from an older version would hold it
    tree.nodes.clear()
    body_guard.add_body_guard(garment, body, 0.003)  # again: the same helper, not a second one
    assert [o.name for o in bpy.data.objects if "Exposed" in o.name] == ["Body Exposed Skin"]
    assert helper.modifiers[0].node_group == tree and len(tree.nodes) > 5  # rebuilt in place


def test_without_a_skinned_body_the_exact_guard_stands_in_for_the_fast_one(example):
    example.import_targets()
    garment, settings = example.garment, example.garment.kimono
    from test_panel import draw

    def shown():
        return [args[1] for name, args, kwargs in draw(bpy.context) if name == "prop" and len(args) > 1]

    assert "guard_viewport" not in shown()
    body = bpy.data.objects.new("Body", bpy.data.meshes.new("Body"))  # no Armature modifier: no parts
    bpy.context.scene.collection.objects.link(body)
    body_guard.add_body_guard(garment, body)
    guard = body_guard.guard_modifiers(garment)
    assert [m.name for m in guard] == ["KimonoBodyGuard", "KimonoBodyGuardRays"]
    assert (settings.guard_viewport, settings.guard_render) == ("EXACT", "EXACT")
    settings.guard_viewport = "OFF"
    assert not any(m.show_viewport for m in guard) and all(m.show_render for m in guard)
    guard[0].show_viewport = True  # switched in the modifier stack: one on is not the guard on
    assert settings.guard_viewport == "OFF"
    settings.guard_viewport = "FAST"  # there is none: the exact one
    assert all(m.show_viewport for m in guard)
    settings.guard_render = "OFF"
    assert not any(m.show_render for m in guard)
    assert {"guard_viewport", "guard_render"} <= set(shown())  # the tab shows them with a guard
    garment.select_set(True)
    bpy.context.view_layer.objects.active = garment
    assert bpy.ops.kimono.add_body_guard(body="Body") == {"FINISHED"}  # warns: the exact guard only
    assert body_guard.ways(garment) == ("EXACT", "EXACT")


def test_removing_the_guard_takes_off_all_it_added_and_leaves_a_shared_helper(blank):
    body = _trunk_and_arm()
    cloth = _mesh_object("Cloth", [(0.45, 0.0, 0.0), (0.0, 0.0, 1.5)], [])
    other = _mesh_object("Other", [(0.0, 0.45, 0.0)], [])
    cloth.vertex_groups.new(name="KimonoBodyGuard")  # as Regions Only leaves it
    for garment in (cloth, other):
        body_guard.add_body_guard(garment, body, 0.003)
    helper = bpy.data.objects["Body Exposed Skin"]
    assert _evaluated(cloth)[0][0] == pytest.approx(0.643, abs=1e-5)
    bpy.context.view_layer.objects.active = cloth
    assert bpy.ops.kimono.remove_body_guard() == {"FINISHED"}
    assert body_guard.guard_modifiers(cloth) == [] and "KimonoBodyGuard" not in cloth.vertex_groups
    assert _evaluated(cloth)[0] == pytest.approx((0.45, 0.0, 0.0))  # back where the cloth put it
    assert bpy.data.objects.get("Body Exposed Skin") == helper  # the other garment's guard uses it
    assert _evaluated(other)[0][1] > 0.6  # still guarded
    assert not bpy.ops.kimono.remove_body_guard.poll()  # nothing left to remove
    assert body_guard.remove_body_guard(other)
    assert "Body Exposed Skin" not in bpy.data.objects and "Body Exposed Skin" not in bpy.data.meshes
    assert not body_guard.remove_body_guard(other)
    assert {o.name for o in bpy.data.objects} == {"Body", "Cloth", "Other"}
