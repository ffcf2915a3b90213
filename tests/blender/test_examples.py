"""Making examples inside Blender (Simulate Examples, Add Example at Current Pose) on the small
example garment, in draft quality: a few short simulations."""
import json
import os
import subprocess
import sys

import bpy
import numpy as np
import pytest
from closed_meshes import box
from helpers import scene_fingerprint

from kimono_addon.blender import scene_data
from kimono_addon.blender.examples import capture, simulate
from kimono_addon.core import example_poses
from kimono_addon.core import quaternion as qn
from kimono_lab.example_garment import animate_t_to_a

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.path.join(REPO, "scripts", "kimono_cli.py")


@pytest.fixture
def garment(example):
    assert example.import_targets() == {"FINISHED"}
    animate_t_to_a(example.rig)  # an action the simulation must leave in place
    body_v, body_t = box(centre=(0.0, 0.0, 1.0), size=(0.2, 0.15, 0.5))  # a torso between the sleeves
    mesh = bpy.data.meshes.new("Body")
    mesh.from_pydata(body_v.tolist(), [], body_t.tolist())
    body = bpy.data.objects.new("Body", mesh)
    bpy.context.scene.collection.objects.link(body)
    return example.garment


def _scene_state(garment):
    rig = garment.kimono.armature
    return (scene_fingerprint(garment), [m.name for m in garment.modifiers], [m.name for m in bpy.data.objects["Body"].modifiers],
            {b.name: tuple(b.matrix_basis.to_quaternion()) for b in rig.pose.bones}, rig.animation_data.action,
            bpy.context.scene.frame_current, garment.kimono.enabled)


def _simulate(**options):
    # The example garment hangs from its torso (the Spine group), as a kimono from its collar and obi.
    return bpy.ops.kimono.simulate_examples(**{"joint": "ShoulderRight", "poses": "ANGLES", "axis": "Z",
                                               "angles": "30, 60", "body": "Body", "pins": "Spine", "quality": "draft",
                                               **options})


def test_simulate_examples_adds_each_pose_as_the_joints_example_and_leaves_the_rest_as_it_was(garment):
    before_targets = {t.name for t in garment.kimono.targets}
    state = _scene_state(garment)
    assert _simulate() == {"FINISHED"}
    made = [t for t in garment.kimono.targets if t.name not in before_targets]
    wanted = example_poses.about_axis("Z", [30, 60])
    assert [t.name for t in made] == [example_poses.example_name("ShoulderRight", q) for q in wanted]
    keys = garment.data.shape_keys.key_blocks
    basis = scene_data.key_positions(keys[0])
    region = garment.kimono.joints["ShoulderRight"].region
    for target, rotation in zip(made, wanted):
        assert target.joint == "ShoulderRight" and np.allclose(tuple(target.rotation), rotation)
        assert target.source == "simulated:draft"
        block = keys[target.name]
        assert block.vertex_group == region and block.relative_key == keys[0]
        shape = scene_data.key_positions(block)
        assert np.all(np.isfinite(shape)) and np.abs(shape - basis).max() > 1e-4  # the cloth moved
        # ... and hangs from the pinned torso, which stays where the skinning puts it (unpinned, the
        # garment drops 0.8 m in these frames).
        pinned = scene_data.group_weights(garment, ["Spine"])[:, 0] >= 0.999
        assert pinned.any() and np.abs(shape - basis)[pinned].max() < 2e-3
    # Everything but the two new examples is as it was (keys, modifiers, pose, action, frame, driving).
    after = _scene_state(garment)
    assert after[1:] == state[1:]
    # A second run skips the poses that have an example; Redo simulates them again in place.
    count = len(garment.kimono.targets)
    assert _simulate() == {"FINISHED"} and len(garment.kimono.targets) == count
    assert _simulate(redo=True, angles="30") == {"FINISHED"} and len(garment.kimono.targets) == count


@pytest.mark.parametrize("options, message", [
    ({"body": ""}, "choose the body mesh"),
    ({"body": "Armature"}, "is not a mesh object"),
    ({"pins": "Collar"}, "has no vertex group 'Collar' to pin"),
    ({"angles": "30, sixty"}, "angles must be numbers"),
    ({"poses": "GRID", "grid_step": 1.0, "max_swing": 180.0, "twists": "-30, 0, 30"}, "poses asked for; at most"),
])
def test_bad_input_is_one_clear_error_and_changes_nothing(garment, options, message):
    state = _scene_state(garment)
    with pytest.raises(RuntimeError, match=message):
        _simulate(**options)
    assert _scene_state(garment) == state


def test_a_joint_whose_bone_is_gone_is_refused(garment):
    garment.kimono.joints["ShoulderRight"].bone = "NoSuchBone"
    state = _scene_state(garment)
    with pytest.raises(RuntimeError, match="bone 'NoSuchBone' is not in armature"):
        _simulate()
    assert _scene_state(garment) == state


def test_an_exploding_cloth_names_the_example_and_changes_nothing(garment, monkeypatch):
    monkeypatch.setattr(simulate, "MAX_STEP", 1e-9)  # any motion counts as an explosion
    state = _scene_state(garment)
    name = example_poses.example_name("ShoulderRight", example_poses.about_axis("Z", [30])[0])
    with pytest.raises(RuntimeError, match=f"example '{name}': the cloth exploded at frame"):
        _simulate(angles="30")
    assert _scene_state(garment) == state


def test_add_example_at_the_current_pose_from_the_garment_and_from_a_shape_key(garment):
    rig = garment.kimono.armature
    bone = rig.pose.bones[garment.kimono.joints["ShoulderRight"].bone]
    bone.rotation_mode = "QUATERNION"
    bone.rotation_quaternion = example_poses.about_axis("Z", [45])[0]
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    rotation = capture.current_rotation(garment, garment.kimono.joints["ShoulderRight"], depsgraph)
    posed = scene_data.vertex_positions(garment.evaluated_get(depsgraph).data)
    assert bpy.ops.kimono.add_example(joint="ShoulderRight", source="EVALUATED", name="Posed45") == {"FINISHED"}
    target = garment.kimono.targets["Posed45"]
    assert np.allclose(tuple(target.rotation), qn.as_unit(rotation), atol=1e-6)
    # The key is the evaluated shape brought to rest space: skinned again, it is that shape.
    rest = scene_data.key_positions(garment.data.shape_keys.key_blocks["Posed45"])
    expected = capture.to_rest(garment, {b.name: tuple(b.matrix_basis.to_quaternion()) for b in rig.pose.bones}, posed, "x")
    assert np.abs(rest - expected).max() < 1e-5
    # A sculpted shape key is kept as it is (rest space already).
    sculpt = garment.shape_key_add(name="Sculpt", from_mix=False)
    co = scene_data.key_positions(sculpt) + np.array([0.0, 0.0, 0.01])
    sculpt.data.foreach_set("co", co.astype(np.float32).ravel())
    assert bpy.ops.kimono.add_example(joint="ShoulderRight", source="SHAPE_KEY", shape_key="Sculpt", name="S2") == {"FINISHED"}
    assert np.abs(scene_data.key_positions(garment.data.shape_keys.key_blocks["S2"]) - co).max() < 1e-6
    with pytest.raises(RuntimeError, match="63 bytes"):
        bpy.ops.kimono.add_example(joint="ShoulderRight", source="EVALUATED", name="x" * 64)


def test_cli_simulate_writes_the_examples_and_refuses_bad_input(garment, tmp_path):
    scene = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    out = tmp_path / "examples.blend"
    base = [sys.executable, CLI, "simulate", str(scene), "--joint", "ShoulderLeft", "--angles", "40", "--axis", "Z",
            "--pin", "Spine", "--out", str(out)]
    refused = subprocess.run(base + ["--body", "Nobody"], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "choose the body mesh" in refused.stderr and not out.exists()
    refused = subprocess.run(base + ["--body", "Body", "--margin", "-0.1"], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "--margin must be 0 or more" in refused.stderr and not out.exists()
    done = subprocess.run(base + ["--body", "Body"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "1 examples simulated for ShoulderLeft" in done.stdout and "ETA" in done.stderr
    bpy.ops.wm.open_mainfile(filepath=str(out))
    name = example_poses.example_name("ShoulderLeft", example_poses.about_axis("Z", [40])[0])
    assert name in bpy.data.objects["Garment"].kimono.targets
    again = [sys.executable, CLI, "simulate", str(out), "--joint", "ShoulderLeft", "--angles", "40", "--axis", "Z",
             "--pin", "Spine", "--body", "Body", "--out", str(out)]
    refused = subprocess.run(again, capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "is the input scene: pass --overwrite" in refused.stderr  # never in place unasked
    done = subprocess.run(again + ["--overwrite"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "1 of 1 poses have an example already" in done.stderr
    # Poses that repeat another (frames where the joint does not move) make one example, said.
    again[again.index("40")] = "40,40.2,40"
    done = subprocess.run(again + ["--overwrite"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "2 of the 3 poses asked for repeat another" in done.stderr
    assert "1 of 1 poses have an example already" in done.stderr


def _run(steps):
    """Step a simulation to its end: (the frames it planned, the shape)."""
    planned = []
    shape = simulate.run(steps, lambda frame, frames: planned.append(frames))
    return planned[0], shape


def test_starting_from_the_nearest_example_moves_less_and_leaves_the_scene_as_it_was(garment):
    from kimono_addon.blender.examples import cloth

    assert _simulate(angles="30") == {"FINISHED"}
    first = example_poses.example_name("ShoulderRight", example_poses.about_axis("Z", [30])[0])
    target = example_poses.about_axis("Z", [40])[0]
    start = simulate.nearest_example(garment, "ShoulderRight", target)
    assert start is not None and start[0] == first  # 10 degrees away, nearer than rest (40)
    state = _scene_state(garment)
    body = bpy.data.objects["Body"]
    cold, _ = _run(simulate.simulation(garment, "ShoulderRight", target, body, ["Spine"], "draft"))
    warm, shape = _run(simulate.simulation(garment, "ShoulderRight", target, body, ["Spine"], "draft", start=start))
    preset = cloth.QUALITY["draft"]
    assert cold <= 1 + preset.move_frames + preset.hold_frames
    assert cold >= warm  # both settle early; the warm start has a quarter of the move's 12 frames to go
    assert np.all(np.isfinite(shape))
    assert _scene_state(garment) == state


def test_a_rest_drape_holds_the_rest_pose_for_the_frames_asked(garment):
    # The asset build drapes a freshly cut garment this way: no pose to reach, a fixed hold.
    state = _scene_state(garment)
    body = bpy.data.objects["Body"]
    ran = []
    shape = simulate.run(simulate.settling(garment, garment.kimono.armature, {}, body, ["Spine"], "draft",
                                           "rest drape", hold=8, stop_early=False),
                         lambda frame, frames: ran.append((frame, frames)))
    assert ran == [(f, 1 + 2 + 8) for f in range(1, 12)]  # no move frames, every frame of the hold
    basis = scene_data.key_positions(garment.data.shape_keys.key_blocks[0])
    pinned = scene_data.group_weights(garment, ["Spine"])[:, 0] >= 0.999
    moved = np.sqrt(((shape - basis) ** 2).sum(1))
    assert moved[pinned].max() < 2e-3 and moved[~pinned].max() > 1e-3  # the sleeves sag, the torso holds
    assert _scene_state(garment) == state


@pytest.mark.parametrize("close", [False, True])
def test_a_body_that_collides_already_keeps_its_collider_and_its_settings(garment, monkeypatch, close):
    # The simulation sets the contact it needs on the body's collider while it runs (the close
    # contact when asked), and puts the user's own settings back after.
    from kimono_addon.blender.examples import cloth

    body = bpy.data.objects["Body"]
    body.modifiers.new("Collision", "COLLISION")
    body.collision.thickness_outer, body.collision.cloth_friction = 0.02, 11.0
    seen = []
    add_cloth = cloth.add_cloth

    def recording(obj, *args, **kwargs):
        modifier = add_cloth(obj, *args, **kwargs)
        seen.append((body.collision.thickness_outer, body.collision.cloth_friction, modifier.collision_settings.distance_min))
        return modifier

    monkeypatch.setattr(cloth, "add_cloth", recording)
    simulate.run(simulate.settling(garment, garment.kimono.armature, {}, body, ["Spine"], "draft", "rest drape", hold=2,
                                   stop_early=False, close=close))
    contact = cloth.CLOSE_CONTACT if close else dict(cloth.BODY_COLLISION, distance=cloth.QUALITY["draft"].distance)
    expected = (contact["thickness_outer"], contact["cloth_friction"], contact["distance"])
    assert seen == [pytest.approx(expected)]
    assert [m.type for m in body.modifiers] == ["COLLISION"]
    assert (body.collision.thickness_outer, body.collision.cloth_friction) == pytest.approx((0.02, 11.0))


def _outer_region(garment):
    """The right shoulder's region cut down to the sleeve's outer part (its mask). The example's
    sleeves are pieces of their own, which a margin would take whole; so the cut runs across one."""
    name = garment.kimono.joints["ShoulderRight"].region
    outer = scene_data.group_weights(garment, [name])[:, 0] * (scene_data.vertex_positions(garment.data)[:, 0] < -0.4)
    scene_data.set_group_weights(garment, name, outer)
    return outer > 0


def test_the_cloth_on_the_joints_part_leaves_the_rest_of_the_garment_as_skinned(garment):
    from kimono_addon.blender.examples import part
    from kimono_addon.core import mesh_graph

    body = bpy.data.objects["Body"]
    region, margin = _outer_region(garment), 0.1
    keep = part.keep_mask(garment, region, margin)
    assert region.sum() < keep.sum() < len(keep)  # a margin round the region, not the whole garment
    state, data = _scene_state(garment), (len(bpy.data.meshes), len(bpy.data.shape_keys))
    rotation = example_poses.about_axis("Z", [60])[0]
    _, rest = _run(simulate.simulation(garment, "ShoulderRight", rotation, body, ["Spine"], "draft", margin=margin))
    basis = scene_data.key_positions(garment.data.shape_keys.key_blocks[0])
    moved = np.sqrt(((rest - basis) ** 2).sum(1))
    edges = np.array([e.vertices[:] for e in garment.data.edges])
    rim = mesh_graph.rim(edges, keep, part.RIM_RINGS)
    assert moved[~keep].max() < 1e-5 and moved[rim].max() < 1e-4  # skinned; pinned to the skinning
    assert moved[region].max() > 3e-3  # the cuff sags from the turned arm: a corrective, simulated
    assert _scene_state(garment) == state
    assert (len(bpy.data.meshes), len(bpy.data.shape_keys)) == data  # the cut copy is gone


@pytest.mark.parametrize("whole", [False, True])
def test_the_tabs_whole_garment_switch_chooses_the_cloth(garment, monkeypatch, whole):
    from kimono_addon.blender.examples import part

    cuts, cut = [], part.cut
    monkeypatch.setattr(part, "cut", lambda *args: cuts.append(args) or cut(*args))
    outer = _outer_region(garment)
    assert _simulate(angles="30", whole_garment=whole, margin=0.05) == {"FINISHED"}
    assert len(cuts) == (0 if whole else 1)
    if cuts:
        assert cuts[0][1].sum() == part.keep_mask(garment, outer, 0.05).sum()


def _recording_close(monkeypatch):
    """``simulate.settling`` made to note the ``close`` it is asked for, and to hold the pose only
    two frames (the test is about what reaches it, not how the cloth hangs)."""
    seen, settling = [], simulate.settling

    def recording(*args, close=False, **kwargs):
        seen.append(close)
        return (yield from settling(*args, close=close, **dict(kwargs, hold=2)))

    monkeypatch.setattr(simulate, "settling", recording)
    return seen


@pytest.mark.parametrize("close", [False, True])
def test_the_tabs_close_contact_reaches_the_cloth(garment, monkeypatch, close):
    seen = _recording_close(monkeypatch)
    asked = {"close_contact": True} if close else {}  # off unless asked
    assert _simulate(angles="30", **asked) == {"FINISHED"}
    assert seen == [close]


class _Layout:
    """Takes every UILayout call, noting the properties and labels shown."""

    def __init__(self, log):
        self.log = log

    def __getattr__(self, name):
        def call(*args, **kwargs):
            if name in {"prop", "prop_search"}:
                self.log.append(args[1])
            elif name == "label":
                self.log.append(kwargs.get("text", ""))
            return self
        return call


def test_the_tabs_close_contact_is_shown_and_reaches_the_cloth_frame_by_frame(garment, monkeypatch):
    # In the UI the operator runs modal, from a timer, which headless Blender never does: its own
    # code is driven here with stand-ins for the window manager and the operator's properties.
    from types import SimpleNamespace

    from kimono_addon.blender.examples import operators

    seen = _recording_close(monkeypatch)
    op = operators.KIMONO_OT_simulate_examples
    me = SimpleNamespace(joint="ShoulderRight", poses="ANGLES", axis="Z", angles="30", grid_step=30.0, max_swing=120.0,
                         twists="0", frame_start=1, frame_end=48, frame_step=8, body="Body", pins="Spine",
                         quality="draft", from_nearest=False, whole_garment=False, margin=0.2, example="",
                         redo=False, close_contact=True, reports=[])
    me.report = lambda kind, text: me.reports.append(text)
    for method in ("_plan", "_margin", "_finish"):
        setattr(me, method, getattr(op, method).__get__(me))
    wm = SimpleNamespace(event_timer_add=lambda *args, **kwargs: "timer", modal_handler_add=lambda handler: None,
                         event_timer_remove=lambda timer: None)
    context = SimpleNamespace(object=garment, scene=bpy.context.scene, window="window", window_manager=wm,
                              workspace=SimpleNamespace(status_text_set=lambda text: None))
    shown = []
    me.layout = _Layout(shown)
    op.draw(me, context)
    assert shown[shown.index("margin") + 1] == "close_contact"  # under Whole Garment and Margin
    assert any("collision distance 1 mm" in text for text in shown if isinstance(text, str))
    assert op.execute_modal(me, context) == {"RUNNING_MODAL"}
    timer = SimpleNamespace(type="TIMER")
    for _ in range(100):
        done = op.modal(me, context, timer)
        if done != {"RUNNING_MODAL"}:
            break
    assert done == {"FINISHED"} and seen == [True], me.reports
    assert me.reports[-1] == "1 of 1 examples made for ShoulderRight"


@pytest.mark.parametrize("close", [False, True])
def test_cli_simulate_close_contact_reaches_the_cloth(garment, monkeypatch, tmp_path, close):
    from kimono_addon.blender import cli

    scene = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    seen = _recording_close(monkeypatch)
    argv = ["simulate", str(scene), "--joint", "ShoulderLeft", "--angles", "40", "--axis", "Z", "--pin", "Spine",
            "--body", "Body", "--out", str(tmp_path / "examples.blend")]
    assert cli.main(argv + (["--close-contact"] if close else [])) == 0
    assert seen == [close]


def _keys_and_values(garment, frames):
    keys = garment.data.shape_keys.key_blocks
    shapes = {t.name: scene_data.key_positions(keys[t.name]) for t in garment.kimono.targets}
    values = []
    for frame in frames:
        bpy.context.scene.frame_set(frame)
        values.append({t.name: keys[t.name].value for t in garment.kimono.targets})
    return shapes, values


@pytest.mark.parametrize("space", ["posed", "rest"])
def test_export_database_round_trips_through_the_importer(example, tmp_path, space):
    from kimono_addon.blender.examples import export
    from kimono_lab import example_garment

    assert example.import_targets() == {"FINISHED"}
    elbow = example.garment.kimono.joints["ElbowRight"]
    elbow.distance, elbow.twist_weight = "swing_twist", 0.5
    animate_t_to_a(example.rig)
    frames = range(1, 49, 3)
    shapes, values = _keys_and_values(example.garment, frames)
    size = float(np.ptp(scene_data.vertex_positions(example.garment.data), axis=0).max())
    folder = tmp_path / "export"
    bpy.context.view_layer.objects.active = example.garment
    assert bpy.ops.kimono.export_database(directory=str(folder), space=space) == {"FINISHED"}
    with pytest.raises(capture.ExampleFailure, match="is not an empty folder"):
        export.export_database(example.garment, str(folder), space)  # never over a delivery unasked
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    rig, garment = example_garment.build_example_scene()
    bpy.context.view_layer.objects.active = garment
    assert bpy.ops.kimono.import_targets(filepath=str(folder / "manifest.json")) == {"FINISHED"}
    elbow = garment.kimono.joints["ElbowRight"]
    assert (elbow.distance, elbow.twist_weight) == ("swing_twist", 0.5)  # the joint's distance travels too
    animate_t_to_a(rig)
    again, again_values = _keys_and_values(garment, frames)
    assert set(again) == set(shapes)
    assert max(np.abs(again[n] - shapes[n]).max() for n in shapes) <= 1e-5 * size
    assert max(abs(a[n] - b[n]) for a, b in zip(again_values, values) for n in a) <= 1e-6


def test_export_database_points_only_and_rounded(example, tmp_path):
    import gzip

    from kimono_addon.blender.examples import export
    from kimono_lab import example_garment

    example.import_targets()
    shapes, _ = _keys_and_values(example.garment, [1])
    manifest = export.export_database(example.garment, str(tmp_path / "small"), "rest", decimals=4, faces=False)
    first = json.load(open(manifest))["targets"][0]
    text = gzip.open(tmp_path / "small" / first["shape"], "rt").read()
    assert "\nf " not in text and text.startswith("v ")
    assert all(len(word.split(".")[1]) == 4 for word in text.split()[1:4])  # a tenth of a millimetre
    with pytest.raises(capture.ExampleFailure, match="decimals"):
        export.export_database(example.garment, str(tmp_path / "other"), "rest", decimals=0)
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    _, garment = example_garment.build_example_scene()
    bpy.context.view_layer.objects.active = garment
    assert bpy.ops.kimono.import_targets(filepath=manifest) == {"FINISHED"}
    again, _ = _keys_and_values(garment, [1])
    assert max(np.abs(again[n] - shapes[n]).max() for n in shapes) <= 0.5e-4 + 1e-6  # rounding, no more


def test_cli_export_database(garment, tmp_path):
    scene = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    out = tmp_path / "exported"
    done = subprocess.run([sys.executable, CLI, "export-database", str(scene), "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "manifest.json").is_file() and len(list((out / "targets").glob("*.obj.gz"))) == 14
    refused = subprocess.run([sys.executable, CLI, "export-database", str(scene), "--out", str(out)],
                             capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "is not an empty folder" in refused.stderr


def _plays_on_both_backends_and_bakes(garment):
    """The handler drives every example's key, the drivers backend compiles, Bake works."""
    keys = garment.data.shape_keys.key_blocks
    seen = []
    for frame in (1, 24, 48):
        bpy.context.scene.frame_set(frame)
        seen.append([keys[t.name].value for t in garment.kimono.targets])
    assert runtime_status(garment) == [] and seen[0] != seen[-1]
    garment.kimono.backend = "drivers"
    bpy.context.scene.frame_set(30)
    from kimono_addon.blender.drive import native_backend

    assert native_backend.is_compiled(garment), runtime_status(garment)
    garment.kimono.backend = "handler"
    bpy.context.view_layer.objects.active = garment
    assert bpy.ops.kimono.bake(frame_start=1, frame_end=6) == {"FINISHED"}
    assert bpy.ops.kimono.clear_bake() == {"FINISHED"}


def runtime_status(garment):
    from kimono_addon.blender.drive import runtime

    return runtime.status(garment)


def test_examples_can_be_removed_renamed_and_repointed_and_everything_keeps_working(example):
    assert example.import_targets() == {"FINISHED"}
    animate_t_to_a(example.rig)
    garment = example.garment
    names = [t.name for t in garment.kimono.targets]
    right = [n for n in names if n.startswith("ShoulderRight")]
    assert bpy.ops.kimono.remove_example(target=right[0]) == {"FINISHED"}
    assert right[0] not in garment.kimono.targets and right[0] not in garment.data.shape_keys.key_blocks
    _plays_on_both_backends_and_bakes(garment)
    assert bpy.ops.kimono.rename_example(target=right[1], new_name="ShoulderRight_Renamed") == {"FINISHED"}
    assert "ShoulderRight_Renamed" in garment.data.shape_keys.key_blocks and right[1] not in garment.kimono.targets
    with pytest.raises(RuntimeError, match="already"):
        bpy.ops.kimono.rename_example(target="ShoulderRight_Renamed", new_name=right[2])
    _plays_on_both_backends_and_bakes(garment)
    assert bpy.ops.kimono.mirror_targets() == {"FINISHED"}  # mirrors the renamed one too
    assert "ShoulderLeft_Renamed" in garment.kimono.targets
    bpy.context.scene.frame_set(20)
    assert bpy.ops.kimono.set_example_rotation(target="ShoulderRight_Renamed") == {"FINISHED"}
    rotation = capture.current_rotation(garment, garment.kimono.joints["ShoulderRight"], bpy.context.evaluated_depsgraph_get())
    assert np.allclose(tuple(garment.kimono.targets["ShoulderRight_Renamed"].rotation), qn.as_unit(rotation), atol=1e-6)
    _plays_on_both_backends_and_bakes(garment)
    with pytest.raises(RuntimeError, match="no example named"):
        bpy.ops.kimono.remove_example(target="Nope")


def test_resimulate_makes_one_example_again_at_its_own_pose(garment):
    name = [t.name for t in garment.kimono.targets if t.joint == "ShoulderRight"][1]
    rotation = tuple(garment.kimono.targets[name].rotation)
    before = scene_data.key_positions(garment.data.shape_keys.key_blocks[name])
    count = len(garment.kimono.targets)
    assert bpy.ops.kimono.simulate_examples(example=name, body="Body", pins="Spine", quality="draft") == {"FINISHED"}
    assert len(garment.kimono.targets) == count and tuple(garment.kimono.targets[name].rotation) == rotation
    after = scene_data.key_positions(garment.data.shape_keys.key_blocks[name])
    assert garment.kimono.targets[name].source == "simulated:draft" and np.abs(after - before).max() > 1e-4


def test_from_a_garment_without_examples_to_a_driven_garment_all_in_blender(blank):
    from kimono_lab import example_garment

    rig, garment = example_garment.build_example_scene()
    body_v, body_t = box(centre=(0.0, 0.0, 1.0), size=(0.2, 0.15, 0.5))
    mesh = bpy.data.meshes.new("Body")
    mesh.from_pydata(body_v.tolist(), [], body_t.tolist())
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("Body", mesh))
    bpy.context.view_layer.objects.active = garment
    garment.kimono.armature = rig
    with pytest.raises(RuntimeError, match="is not in armature"):
        bpy.ops.kimono.add_joint(name="ShoulderRight", bone="NoBone")
    assert bpy.ops.kimono.add_joint(name="ShoulderRight", bone="RightArm", threshold=0.2) == {"FINISHED"}
    region = scene_data.group_weights(garment, ["ShoulderRight"])[:, 0]
    assert 0 < np.count_nonzero(region) < len(region)  # the right sleeve, from the skin weights
    # With no example yet, Suggest Next Pose measures from rest: the arm's lowest frame first.
    from kimono_addon.blender.examples import suggest

    animate_t_to_a(rig)
    (frame, degrees, _), = suggest.suggestions(garment, "ShoulderRight", range(1, 49), count=1)
    assert frame == 48 and degrees == pytest.approx(60.0, abs=0.5)
    rig.animation_data.action = None
    assert _simulate(angles="20, 50", pins="Spine") == {"FINISHED"}
    garment.kimono.enabled = True
    bone = rig.pose.bones["RightArm"]
    bone.rotation_mode = "QUATERNION"
    bone.rotation_quaternion = example_poses.about_axis("Z", [35])[0]  # between the two examples
    bpy.context.view_layer.update()
    values = [garment.data.shape_keys.key_blocks[t.name].value for t in garment.kimono.targets]
    assert len(values) == 2 and all(0.0 < v < 1.0 for v in values) and sum(values) == pytest.approx(1.0, abs=1e-5)


def test_suggest_next_pose_lists_the_weakest_frames_and_the_tab_offers_to_simulate_them(example):
    from test_panel import draw

    from kimono_addon.blender.examples import suggest
    from kimono_addon.core import coverage

    assert example.import_targets() == {"FINISHED"}
    animate_t_to_a(example.rig, degrees=80.0)  # beyond the examples' range
    garment = example.garment
    assert bpy.ops.kimono.suggest_next_pose(joint="ShoulderRight", count=2, separation=2.0) == {"FINISHED"}
    items = list(bpy.context.window_manager.kimono_ui.suggestions)
    assert len(items) == 2 and items[0].degrees >= items[1].degrees >= 2.0
    frames = range(bpy.context.scene.frame_start, bpy.context.scene.frame_end + 1)
    joint = garment.kimono.joints["ShoulderRight"]
    rotations = suggest.joint_rotations(garment, joint, frames)
    examples = [tuple(t.rotation) for t in garment.kimono.targets if t.joint == "ShoulderRight"]
    distances, _ = coverage.nearest(rotations, examples)
    assert items[0].degrees == pytest.approx(distances.max(), abs=1e-4)
    log = draw(bpy.context)
    simulate_buttons = [kwargs for name, args, kwargs in log
                        if name == "operator" and args[0] == "kimono.simulate_examples" and kwargs.get("text") == "Simulate"]
    assert len(simulate_buttons) == 2


def test_coverage_is_in_evaluate_and_in_the_tab(example):
    from test_panel import _labels, draw

    from kimono_addon.blender import garment as garment_model
    from kimono_addon.blender.pipeline import evaluate

    assert example.import_targets() == {"FINISHED"}
    garment, rig = example.garment, example.rig
    bone = rig.pose.bones[garment.kimono.joints["ShoulderRight"].bone]
    bone.rotation_mode = "QUATERNION"
    bone.rotation_quaternion = example_poses.from_swing_twist(90, 90, 0)  # the arm forward: no example there
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    record = evaluate.frame_record(garment, garment_model.database_of(garment), 1, depsgraph)
    degrees = record["joints"]["ShoulderRight"]["nearest_example_deg"]
    examples = [tuple(t.rotation) for t in garment.kimono.targets if t.joint == "ShoulderRight"]
    rotation = record["joints"]["ShoulderRight"]["rotation_wxyz"]
    assert degrees == pytest.approx(min(float(coverage_angle(rotation, e)) for e in examples), abs=1e-3) and degrees > 15
    labels = _labels(draw(bpy.context))
    assert f"{degrees:.0f}° from the nearest example: outside the database" in labels


def coverage_angle(a, b):
    from kimono_addon.core import coverage

    return coverage.angles_to_examples(a, b)[0, 0]
