"""Retarget operators, the Retarget sub-panel, the settings on the kimono armature, and Kinect v2
tables driving the example armature (irregular timestamps, broken tracking held)."""
import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix
from test_panel import RecordingLayout, _labels
from test_retarget_rest import FRAMES, _animate, _build

from kimono_addon.blender import compat
from kimono_addon.blender.retarget import transfer
from kimono_addon.blender.retarget import ui as retarget_ui


@pytest.fixture
def with_source(example):
    assert example.import_targets() == {"FINISHED"}
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES[0], FRAMES[-1]
    example.rig.animation_data_clear()
    source = _build("Mixamo", 1, True, Matrix.Identity(4))
    _animate(source, 1, True)
    example.rig.kimono_retarget.source = source
    bpy.context.view_layer.objects.active = example.garment
    return example, source


def _draw(context):
    log = []
    fake = type("FakePanel", (), {"layout": RecordingLayout(log)})()
    retarget_ui.KIMONO_PT_retarget.draw(fake, context)
    return log


def test_detect_fills_the_bone_map_on_the_armature_and_retarget_bakes(with_source):
    example, source = with_source
    assert bpy.ops.kimono.detect_bone_map() == {"FINISHED"}
    settings = example.rig.kimono_retarget
    pairs = {p.source: p.target for p in settings.bone_map}
    assert pairs["mixamorig:RightArm"] == "RightArm" and pairs["mixamorig:Spine1"] == "Spine"
    assert settings.source_preset == "MIXAMO" and settings.target_preset == "CMU"
    # Edited in the panel: the spine follows nothing.
    index = [p.source for p in settings.bone_map].index("mixamorig:Spine1")
    assert bpy.ops.kimono.bone_map_edit(action="REMOVE", index=index) == {"FINISHED"}
    assert bpy.ops.kimono.retarget(method="BAKE") == {"FINISHED"}
    curves = {c.data_path for c in compat.action_fcurves(example.rig.animation_data)}
    assert 'pose.bones["RightArm"].rotation_quaternion' in curves
    assert 'pose.bones["Spine"].rotation_quaternion' not in curves
    assert bpy.ops.kimono.retarget(method="LIVE") == {"FINISHED"}
    assert settings.live and len(example.rig.pose.bones["RightArm"].constraints) == 1
    assert bpy.ops.kimono.retarget_stop_live() == {"FINISHED"}
    assert not settings.live and not example.rig.pose.bones["RightArm"].constraints


def test_unknown_skeleton_is_reported_with_the_missing_bones(with_source):
    example, source = with_source
    for bone in source.data.bones:
        bone.name = bone.name.replace("mixamorig:", "x_")
    with pytest.raises(RuntimeError, match="unknown skeleton.*LeftArm"):
        bpy.ops.kimono.detect_bone_map()
    log = _draw(bpy.context)
    assert any("unknown skeleton" in text for text in _labels(log))


def test_panel_shows_source_preset_map_and_operators(with_source):
    example, source = with_source
    bpy.ops.kimono.detect_bone_map()
    bpy.context.window_manager.kimono_retarget_ui.show_map = True
    log = _draw(bpy.context)
    assert any(text.startswith("Source: Mixamo") for text in _labels(log))
    ops = [args[0] for name, args, kwargs in log if name == "operator"]
    assert "kimono.retarget" in ops and "kimono.detect_bone_map" in ops
    searches = [args for name, args, kwargs in log if name == "prop_search"]
    assert len(searches) == 2 * len(example.rig.kimono_retarget.bone_map)


def test_settings_live_on_the_armature_and_are_saved(with_source, tmp_path):
    example, source = with_source
    bpy.ops.kimono.detect_bone_map()
    path = str(tmp_path / "saved.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    settings = bpy.data.objects["Armature"].kimono_retarget
    assert settings.source.name == "Mixamo" and len(settings.bone_map) >= 4


def _kinect_csv(path, frames=40, hz=30.0):
    """The person facing the sensor, right arm (Kinect +x) dropping from T to 60 degrees down,
    irregular timestamps, a NaN sample and a not-tracked one."""
    rng = np.random.default_rng(4)
    times = np.cumsum(rng.uniform(0.6, 1.4, frames) / hz)
    times -= times[0]
    joints = ["SpineBase", "SpineMid", "SpineShoulder", "ShoulderRight", "ElbowRight", "WristRight",
              "ShoulderLeft", "ElbowLeft", "WristLeft"]
    header = ["time"] + [f"{j}.{a}" for j in joints for a in "xyz"] + ["ElbowRight.state"]
    lines = [",".join(header)]
    angles = []
    for i, t in enumerate(times):
        angle = math.radians(60.0) * min(1.0, t / times[-1])
        angles.append(angle)
        p = {"SpineBase": (0, 0.9, 2.0), "SpineMid": (0, 1.15, 2.0), "SpineShoulder": (0, 1.4, 2.0),
             "ShoulderRight": (0.18, 1.4, 2.0), "ShoulderLeft": (-0.18, 1.4, 2.0)}
        d = (math.cos(angle), -math.sin(angle), 0.0)
        p["ElbowRight"] = tuple(a + 0.3 * b for a, b in zip(p["ShoulderRight"], d))
        p["WristRight"] = tuple(a + 0.27 * b for a, b in zip(p["ElbowRight"], d))
        p["ElbowLeft"] = (-0.48, 1.4, 2.0)
        p["WristLeft"] = (-0.75, 1.4, 2.0)
        row = [f"{t:.5f}"] + [f"{v:.6f}" for j in joints for v in p[j]] + ["2"]
        if i == 10:
            row[1 + 3 * joints.index("ElbowRight")] = "nan"
        if i == 20:
            row[-1] = "0"
            row[1 + 3 * joints.index("ElbowRight")] = "99"
        lines.append(",".join(row))
    path.write_text("\n".join(lines) + "\n")
    return times


def test_kinect_table_drives_the_armature_with_broken_tracking_held(example, tmp_path, capsys):
    from kimono_addon.blender.pipeline import motion

    assert example.import_targets() == {"FINISHED"}
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    times = _kinect_csv(tmp_path / "kinect.csv")
    motion.retarget_kinect(str(tmp_path / "kinect.csv"), [example.garment], "1:1")
    assert "broken tracking held at the last good sample:" in capsys.readouterr().err  # and which rows
    expected_frames = int(math.floor(times[-1] * 24 + 1e-9)) + 1
    assert (scene.frame_start, scene.frame_end) == (1, expected_frames)
    lowest = 0.0
    for frame in range(1, expected_frames + 1):
        scene.frame_set(frame)
        direction = transfer.world_pose(example.rig, ["RightArm", "LeftArm"])
        right = direction["RightArm"][:, 1]
        assert np.all(np.isfinite(right))
        assert right[0] < 0  # the person's right arm is Blender's -X: not mirrored
        assert abs(right[1]) < 1e-4
        lowest = min(lowest, right[2])
        np.testing.assert_allclose(direction["LeftArm"][:, 1], [1.0, 0.0, 0.0], atol=1e-4)
        assert all(math.isfinite(v) for v in example.key_values().values())
    assert lowest == pytest.approx(-math.sin(math.radians(60.0)), abs=0.02)
    assert example.key_values()["ShoulderRight_00"] < 0.5


def test_cli_source_armature_from_another_blend_and_clear_errors(with_source, tmp_path):
    import json
    import subprocess
    import sys

    from test_cli import CLI

    example, source = with_source
    scene_path, source_path = str(tmp_path / "scene.blend"), str(tmp_path / "source.blend")
    bpy.data.libraries.write(source_path, {source})
    bpy.data.objects.remove(source)
    bpy.ops.wm.save_as_mainfile(filepath=scene_path)
    out = tmp_path / "e.jsonl"

    def run(*args):
        return subprocess.run([sys.executable, CLI, "evaluate", scene_path, *args], capture_output=True, text=True, timeout=300)

    done = run("--source-armature", f"{source_path}:Mixamo", "--frames", "1:24", "--out", str(out))
    assert done.returncode == 0, done.stderr[-2000:]
    frames = [json.loads(line) for line in list(open(out))[1:]]
    assert frames[0]["keys"]["ShoulderRight_00"] == pytest.approx(1.0, abs=1e-3)
    assert frames[-1]["keys"]["ShoulderRight_00"] < 0.5
    for args, message in [(["--source-armature", "Nobody"], "no armature object of that name"),
                          (["--kinect", str(tmp_path / "none.csv")], "no such Kinect table"),
                          (["--bvh", "x.bvh", "--kinect", "y.csv"], "give only one of")]:
        done = run(*args)
        assert done.returncode == 2 and message in done.stderr, done.stderr[-500:]


def test_retargeting_again_replaces_the_last_retarget_action(with_source):
    example, source = with_source
    scene = bpy.context.scene
    for _ in range(3):
        transfer.bake_retarget(scene, source, example.rig, FRAMES[0], FRAMES[-1])
    names = [a.name for a in bpy.data.actions if a.name.startswith(example.rig.name + "_retarget")]
    assert names == [example.rig.name + "_retarget"]
    assert example.rig.animation_data.action.name == names[0]


def test_kinect_orientations_add_the_arms_twist_relative_to_the_rest_frame(example, tmp_path):
    from kimono_addon.blender.pipeline import motion
    from kimono_addon.core import quaternion as qn
    from kimono_addon.core import retarget as rt

    assert example.import_targets() == {"FINISHED"}
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    times = np.linspace(0.0, 1.0, 31)
    base = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # y along Kinect +x
    header = (["time"] + [f"{j}.{a}" for j in ("ShoulderRight", "ElbowRight") for a in "xyz"]
              + [f"ElbowRight.q{a}" for a in "wxyz"])
    lines = [",".join(header)]
    for t in times:
        drop, twist = math.radians(50.0) * t, math.radians(40.0) * t
        d = np.array([math.cos(drop), -math.sin(drop), 0.0])
        m = qn.to_matrix(qn.from_axis_angle([0, 0, 1], -drop)) @ qn.to_matrix(qn.from_axis_angle([1, 0, 0], twist)) @ base
        elbow = np.array([0.18, 1.4, 2.0]) + 0.3 * d
        lines.append(",".join(f"{v:.7f}" for v in [t, 0.18, 1.4, 2.0, *elbow, *qn.from_matrix(m)]))
    (tmp_path / "k.csv").write_text("\n".join(lines) + "\n")
    motion.retarget_kinect(str(tmp_path / "k.csv"), [example.garment], "1:1", 0)
    rest = transfer.world_rest(example.rig)["RightArm"]
    for frame in (1, 12, 25):
        scene.frame_set(frame)
        posed = transfer.world_pose(example.rig, ["RightArm"])["RightArm"]
        t = (frame - 1) / 24
        drop = math.radians(50.0) * t
        expected_direction = [-math.cos(drop), 0.0, -math.sin(drop)]
        np.testing.assert_allclose(posed[:, 1], expected_direction, atol=1e-4)
        untwisted = rt.swing_onto(rest, posed[:, 1])
        twist = math.degrees(math.acos(np.clip(posed[:, 0] @ untwisted[:, 0], -1, 1)))
        assert twist == pytest.approx(40.0 * t, abs=0.2)


def test_export_and_import_bone_map_round_trip_and_bad_files_change_nothing(with_source, tmp_path):
    example, source = with_source
    settings = example.rig.kimono_retarget
    assert bpy.ops.kimono.detect_bone_map() == {"FINISHED"}
    before = {p.source: p.target for p in settings.bone_map}
    path = tmp_path / "map.json"
    assert bpy.ops.kimono.export_bone_map(filepath=str(path)) == {"FINISHED"}
    settings.bone_map.clear()
    assert bpy.ops.kimono.import_bone_map(filepath=str(path)) == {"FINISHED"}
    assert {p.source: p.target for p in settings.bone_map} == before
    assert settings.source_preset == "MIXAMO"
    bad = {"absent.json": None, "twice.json": '{"bones": {"mixamorig:LeftArm": "LeftArm", "mixamorig:Spine": "LeftArm"}}',
           "one_arm.json": '{"bones": {"mixamorig:LeftArm": "LeftArm", "mixamorig:LeftForeArm": "LeftForeArm"}}',
           "no_bone.json": '{"bones": {"NoSuch": "LeftArm"}}'}
    for name, text in bad.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        with pytest.raises(RuntimeError):
            bpy.ops.kimono.import_bone_map(filepath=str(tmp_path / name))
        assert {p.source: p.target for p in settings.bone_map} == before, name


def test_the_panel_retargets_an_imported_fbx_clip(example, tmp_path):
    """An FBX clip imported with File > Import > FBX (here one Blender's exporter wrote from a
    BVH armature) is a Source like any armature: the kimono's arms point where the clip's do."""
    import addon_utils

    for module in ("io_anim_bvh", "io_scene_fbx"):
        addon_utils.enable(module, default_set=False)
    assert example.import_targets() == {"FINISHED"}
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES[0], FRAMES[-1]
    example.rig.animation_data_clear()
    clip = _build("Clip", 1, True, Matrix.Identity(4))
    _animate(clip, 1, True)
    path = str(tmp_path / "clip.fbx")
    for o in bpy.context.scene.objects:
        o.select_set(o == clip)
    bpy.ops.export_scene.fbx(filepath=path, use_selection=True, object_types={"ARMATURE"}, bake_anim=True,
                             add_leaf_bones=False, bake_anim_use_nla_strips=False, bake_anim_use_all_actions=False)
    before = set(bpy.data.objects)
    bpy.ops.import_scene.fbx(filepath=path, automatic_bone_orientation=True)
    imported = next(o for o in bpy.data.objects if o not in before and o.type == "ARMATURE")
    example.rig.kimono_retarget.source = imported
    bpy.context.view_layer.objects.active = example.garment
    assert bpy.ops.kimono.detect_bone_map() == {"FINISHED"}
    assert bpy.ops.kimono.retarget(method="BAKE") == {"FINISHED"}
    start = int(imported.animation_data.action.frame_range[0])
    for frame in (start + 4, start + 20):
        scene.frame_set(frame)
        source = transfer.world_pose(imported, ["mixamorig:LeftArm"])["mixamorig:LeftArm"]
        target = transfer.world_pose(example.rig, ["LeftArm"])["LeftArm"]
        np.testing.assert_allclose(target[:, 1], source[:, 1], atol=1e-4)
