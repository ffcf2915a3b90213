"""scripts/kimono_cli.py as a user runs it: a new process per command, files in, files out."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest
from test_lifecycle import run_blender_python

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.path.join(REPO, "scripts", "kimono_cli.py")


def cli(*args, expect=0):
    done = subprocess.run([sys.executable, CLI, *map(str, args)], capture_output=True, text=True, timeout=600)
    assert done.returncode == expect, done.stdout[-2000:] + done.stderr[-2000:]
    return done


@pytest.fixture(scope="module")
def delivery(tmp_path_factory):
    directory = tmp_path_factory.mktemp("delivery")
    code = f"""
        import json
        from kimono_lab import example_garment
        manifest, blend = example_garment.write_example_delivery({str(directory)!r})
        print("RESULT " + json.dumps([manifest, blend]))
    """
    manifest, blend = run_blender_python(code, directory)
    return directory, manifest, blend


@pytest.fixture(scope="module")
def scene(delivery, tmp_path_factory):
    directory, manifest, blend = delivery
    out = tmp_path_factory.mktemp("scene") / "scene.blend"
    done = cli("build", "--garment", "Garment", "--manifest", manifest, "--armature", blend, "--out", out)
    assert "14 targets" in done.stdout and "frames 1-48" in done.stdout
    return out


def _read_jsonl(path):
    return [json.loads(line) for line in open(path)]


def test_evaluate_writes_the_database_then_one_line_per_frame(scene, tmp_path):
    out = tmp_path / "e.jsonl"
    cli("evaluate", scene, "--frames", "1:12", "--out", out)
    lines = _read_jsonl(out)
    header, frames = lines[0], lines[1:]
    assert header["database"]["mode"] == "paper" and len(header["database"]["targets"]) == 14
    assert set(header["database"]["joints"]["ShoulderRight"]) == {"bone", "threshold", "region", "distance"}
    assert [f["frame"] for f in frames] == list(range(1, 13))
    for record in frames:
        for name, target in record["targets"].items():
            assert record["keys"][name] == pytest.approx(target["ratio"], abs=1e-6)
        for joint in ("ShoulderRight", "ShoulderLeft", "ElbowRight", "ElbowLeft"):
            ratios = [t["ratio"] for t in record["targets"].values() if t["joint"] == joint]
            assert sum(ratios) == pytest.approx(1.0)
        assert len(record["joints"]["ElbowLeft"]["rotation_wxyz"]) == 4
    assert frames[0]["keys"]["ShoulderRight_00"] == pytest.approx(1.0)
    assert frames[-1]["keys"]["ShoulderRight_00"] < 1.0


def test_bake_plays_back_without_the_addon(scene, tmp_path):
    baked = tmp_path / "baked.blend"
    cli("bake", scene, "--frames", "1:48", "--out", baked)
    evaluated = tmp_path / "e.jsonl"
    cli("evaluate", scene, "--frames", "1:48", "--out", evaluated)
    expected = {r["frame"]: r["keys"] for r in _read_jsonl(evaluated)[1:]}
    code = f"""
        import json, bpy
        bpy.ops.wm.open_mainfile(filepath={str(baked)!r})
        assert not hasattr(bpy.types.Object, "kimono")
        garment = bpy.data.objects["Garment"]
        values = {{}}
        for frame in (1, 13, 30, 48):
            bpy.context.scene.frame_set(frame)
            values[frame] = {{k.name: k.value for k in garment.data.shape_keys.key_blocks}}
        print("RESULT " + json.dumps(values))
    """
    played = run_blender_python(code.replace("import json, bpy",
                                             "import json, bpy, sys; "
                                             "sys.path[:] = [p for p in sys.path if 'kimono' not in p]"), tmp_path)
    for frame, values in played.items():
        for name, value in expected[int(frame)].items():
            assert values[name] == pytest.approx(value, abs=1e-6), (frame, name)


def test_render_writes_frames_and_mp4_and_refuses_to_overwrite(scene, tmp_path):
    frames = tmp_path / "frames"
    done = cli("render", scene, "--frames", "1:3", "--engine", "WORKBENCH", "--resolution", "64x48",
               "--out-dir", frames, "--mp4", frames / "clip.mp4")
    assert sorted(os.listdir(frames)) == ["clip.mp4", "frame_0001.png", "frame_0002.png", "frame_0003.png"]
    assert "render frame 3/3" in done.stderr and "ETA" in done.stderr
    assert os.path.getsize(frames / "clip.mp4") > 1000
    again = cli("render", scene, "--frames", "1:3", "--engine", "WORKBENCH", "--resolution", "64x48", "--out-dir", frames,
                expect=2)
    assert "exists: pass --overwrite" in again.stderr


def test_build_from_obj_garment_and_bvh_armature(delivery, tmp_path):
    """The method's original setup: an unskinned OBJ garment, the motion from a BVH clip."""
    directory, manifest, blend = delivery
    bvh, obj = tmp_path / "clip.bvh", tmp_path / "garment.obj"
    code = f"""
        import json, bpy, addon_utils
        bpy.ops.wm.open_mainfile(filepath={blend!r})
        addon_utils.enable("io_anim_bvh", default_set=False)
        rig = bpy.data.objects["Armature"]
        bpy.context.view_layer.objects.active = rig
        rig.select_set(True)
        bpy.ops.export_anim.bvh(filepath={str(bvh)!r}, frame_start=1, frame_end=48, rotate_mode="NATIVE",
                                root_transform_only=True)
        garment = bpy.data.objects["Garment"]
        bpy.ops.object.select_all(action="DESELECT")
        garment.select_set(True)
        bpy.ops.wm.obj_export(filepath={str(obj)!r}, export_selected_objects=True, apply_modifiers=False,
                              export_uv=False, export_normals=False, export_materials=False)
        print("RESULT " + json.dumps(len(garment.data.vertices)))
    """
    run_blender_python(code, tmp_path)
    out = tmp_path / "bvh_scene.blend"
    cli("build", "--garment", obj, "--manifest", manifest, "--armature", bvh, "--out", out)
    evaluated = tmp_path / "e.jsonl"
    cli("evaluate", out, "--frames", "1:48", "--out", evaluated)
    frames = _read_jsonl(evaluated)[1:]
    assert frames[0]["keys"]["ShoulderRight_00"] == pytest.approx(1.0, abs=1e-3)
    # The arms come down from T towards A: by the end the 60-degree shoulder examples lead.
    last = frames[-1]["keys"]
    assert last["ShoulderRight_60"] > 0.4 and last["ShoulderLeft_60"] > 0.4


@pytest.mark.parametrize("args, message", [
    (["build", "--garment", "Garment", "--manifest", "missing.json", "--armature", "{blend}", "--out", "{tmp}/x.blend"],
     "manifest file not found"),
    (["build", "--garment", "Garment", "--manifest", "{manifest}", "--armature", "nothing.bvh", "--out", "{tmp}/x.blend"],
     "no such BVH file"),
    (["build", "--garment", "NoSuchObject", "--manifest", "{manifest}", "--armature", "{blend}", "--out", "{tmp}/x.blend"],
     "not an OBJ file nor a mesh object"),
    (["evaluate", "{tmp}/absent.blend"], "no such .blend file"),
    (["evaluate", "{blend}"], "no garment with kimono targets"),
    (["render", "{blend}", "--out-dir", "{tmp}/r", "--resolution", "big"], "resolution must look like 640x480"),
])
def test_bad_input_gives_a_clear_message_and_nonzero_exit(delivery, tmp_path, args, message):
    directory, manifest, blend = delivery
    args = [a.format(blend=blend, manifest=manifest, tmp=tmp_path) for a in args]
    done = cli(*args, expect=2)
    assert message in done.stderr
    assert not os.path.exists(tmp_path / "x.blend")


def test_build_refuses_to_overwrite(delivery, tmp_path):
    directory, manifest, blend = delivery
    out = tmp_path / "mine.blend"
    out.write_bytes(b"user's file")
    done = cli("build", "--garment", "Garment", "--manifest", manifest, "--armature", blend, "--out", out, expect=2)
    assert "exists: pass --overwrite" in done.stderr and out.read_bytes() == b"user's file"


def test_arguments_after_a_double_dash_as_inside_blender(scene, tmp_path):
    """``blender --background SCENE.blend --python kimono_cli.py -- evaluate ...``: Blender has the
    file open already and our arguments follow '--'."""
    import bpy

    from kimono_addon.blender import cli

    bpy.ops.wm.open_mainfile(filepath=str(scene))
    out = tmp_path / "inside.jsonl"
    argv = ["blender", "--background", str(scene), "--python", CLI, "--", "evaluate", "--frames", "2:4", "--out", str(out)]
    assert cli.main(cli.own_arguments(argv)) == 0
    lines = _read_jsonl(out)
    assert [line["frame"] for line in lines[1:]] == [2, 3, 4]


def test_engine_names_follow_the_blender_version(blank):
    import bpy

    from kimono_addon.blender.pipeline import render

    scene = bpy.context.scene
    eevee = render.set_engine(scene, "EEVEE")
    assert eevee == ("BLENDER_EEVEE" if bpy.app.version >= (5, 0, 0) else "BLENDER_EEVEE_NEXT")
    assert render.set_engine(scene, "WORKBENCH") == scene.render.engine == "BLENDER_WORKBENCH"
    assert render.set_engine(scene, "CYCLES") == "CYCLES"


def test_render_with_eevee_headless(scene, tmp_path):
    cli("render", scene, "--frames", "5:5", "--engine", "EEVEE", "--resolution", "32x24", "--samples", "1",
        "--out-dir", tmp_path)
    assert os.path.getsize(tmp_path / "frame_0005.png") > 100


def test_the_world_colour_is_what_renders_in_every_blender(blank, tmp_path):
    import bpy
    import numpy as np

    from kimono_addon.blender.pipeline import render

    scene = blank
    scene.world = bpy.data.worlds.new("Old")  # 5.0 gives it a grey Background node of its own
    render.set_world_color(scene, (0.4, 0.02, 0.02))
    thing = bpy.data.objects.new("Thing", bpy.data.meshes.new("Thing"))
    scene.collection.objects.link(thing)
    render.ensure_camera_and_light(scene, [thing])  # as render does: the scene's own world stays
    assert tuple(scene.world.color) == pytest.approx((0.4, 0.02, 0.02))
    render.set_engine(scene, "CYCLES")
    scene.cycles.samples = 1
    scene.render.resolution_x, scene.render.resolution_y = 8, 6
    scene.render.filepath = str(tmp_path / "world.png")
    bpy.ops.render.render(write_still=True)
    red, green, blue = np.array(bpy.data.images.load(scene.render.filepath).pixels[:]).reshape(-1, 4)[:, :3].mean(axis=0)
    assert red > 2 * green and red > 2 * blue


def test_outputs_are_checked_before_any_work(scene, tmp_path):
    existing = tmp_path / "kept.jsonl"
    existing.write_text("mine\n")
    done = cli("evaluate", scene, "--frames", "1:2", "--out", existing, expect=2)
    assert "exists: pass --overwrite" in done.stderr and existing.read_text() == "mine\n"
    (tmp_path / "a_file").write_text("x")
    done = cli("evaluate", scene, "--out", tmp_path / "a_file" / "e.jsonl", expect=2)
    assert "its folder cannot be made" in done.stderr
    mp4 = tmp_path / "clip.mp4"
    mp4.write_bytes(b"old")
    frames = tmp_path / "frames"
    done = cli("render", scene, "--frames", "1:2", "--engine", "WORKBENCH", "--resolution", "16x12", "--out-dir", frames,
               "--mp4", mp4, expect=2)
    assert "exists: pass --overwrite" in done.stderr and not frames.exists() and mp4.read_bytes() == b"old"
    done = cli("evaluate", scene, "--frames", "1:1000000", expect=2)
    assert "at most 100,000 in one run" in done.stderr
    done = cli("evaluate", scene, "--frames", "99999999999999999999:1", expect=2)
    assert "--frames" in done.stderr and "Traceback" not in done.stderr


def test_ctrl_c_stops_a_render_keeping_whole_frames_only(scene, tmp_path):
    frames = tmp_path / "frames"
    process = subprocess.Popen([sys.executable, CLI, "render", str(scene), "--engine", "CYCLES", "--samples", "64",
                                "--resolution", "160x120", "--frames", "1:48", "--out-dir", str(frames)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not (frames / "frame_0001.png").exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 130, stderr[-2000:]
    written = sorted(p.name for p in frames.iterdir())
    assert written and not [n for n in written if n.startswith(".")], written  # no partial file left behind
    assert len(written) < 48
    for name in written:
        assert (frames / name).read_bytes()[-8:-4] == b"IEND"  # every kept frame is a whole PNG


CMU_01_01 = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")


def _damaged_clip(tmp_path, name, change):
    text = open(CMU_01_01).read()
    head, _, motion = text.partition("MOTION\n")
    frames_line, time_line, *rows = motion.splitlines()
    rows = rows[:60]  # a short clip keeps the test quick
    path = tmp_path / name
    path.write_bytes(change(head, f"Frames: {len(rows)}", time_line, rows))
    return path


def _with_nan(head, frames, time_line, rows):
    for index in (10, 11, 30):
        values = rows[index].split()
        values[len(values) // 2] = "nan"
        values[3] = "1e300"
        rows[index] = " ".join(values)
    return (head + "MOTION\n" + "\n".join([frames, time_line] + rows) + "\n").encode()


@pytest.mark.skipif(not os.path.isfile(CMU_01_01), reason="the CMU 01_01 clip is not in this checkout")
def test_a_clip_with_broken_frames_is_held_and_a_broken_clip_is_one_error(scene, tmp_path):
    held = _damaged_clip(tmp_path, "nan.bvh", _with_nan)
    out = tmp_path / "held.jsonl"
    done = cli("evaluate", scene, "--bvh", held, "--bvh-scale", "0.056", "--frames", "1:40", "--out", out)
    assert "held at the last good value, in frames 11-12, 31" in done.stderr
    rotations = [q for line in _read_jsonl(out)[1:] for j in line["joints"].values() for q in (j["rotation_wxyz"] or [])]
    assert rotations and all(math.isfinite(v) for v in rotations)
    broken = {
        "truncated.bvh": lambda head, frames, time_line, rows: (head + "MOTION\n" + "\n".join(
            [frames, time_line] + rows[:-1] + [rows[-1].rsplit(" ", 3)[0]]) + "\n").encode(),
        "empty.bvh": lambda *parts: b"",
        "binary.bvh": lambda *parts: bytes(range(256)) * 4,
        "no_frames.bvh": lambda head, frames, time_line, rows: (head + "MOTION\nFrames: 0\n" + time_line + "\n").encode(),
    }
    words = {"truncated.bvh": "truncated, or a value missing", "empty.bvh": "not a BVH file", "binary.bvh": "binary",
             "no_frames.bvh": "no frames"}
    for name, change in broken.items():
        done = cli("evaluate", scene, "--bvh", _damaged_clip(tmp_path, name, change), "--frames", "1:4", expect=2)
        assert words[name] in done.stderr and "Traceback" not in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1, done.stderr
