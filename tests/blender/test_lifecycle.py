"""Registration, saving and reopening, and the extension package, each in a fresh Blender process."""
import json
import os
import subprocess
import sys
import textwrap

import bpy

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_blender_python(code, tmp_path, env_extra=None):
    """Run ``code`` in a new Python with the bpy wheel and a private Blender user folder; return its JSON."""
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"), PYTHONPATH=REPO)
    env.update(env_extra or {})
    script = tmp_path / f"script_{abs(hash(code))}.py"
    # os._exit: the bpy 4.2 wheel crashes in Python's shutdown once add-on classes were registered.
    script.write_text(textwrap.dedent(code) + "\nimport os, sys\nsys.stdout.flush()\nos._exit(0)\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
    assert lines, done.stdout[-3000:]
    return json.loads(lines[-1][len("RESULT "):])


def _our_handlers():
    return [f for name in dir(bpy.app.handlers) if not name.startswith("_")
            for f in (getattr(bpy.app.handlers, name) if isinstance(getattr(bpy.app.handlers, name), list) else [])
            if getattr(f, "__module__", "").endswith(("blender.drive.python_backend", "blender.drive.native_backend"))]


def test_unregister_leaves_no_handler_or_property(addon):
    assert len(_our_handlers()) == 8  # both backends'
    addon.unregister()
    try:
        assert _our_handlers() == []
        assert not hasattr(bpy.types.Object, "kimono")
        assert not hasattr(bpy.types, "KIMONO_PT_garment")
    finally:
        addon.register()
    assert len(_our_handlers()) == 8


def test_handlers_do_not_stack_when_registered_again():
    from kimono_addon.blender.drive import app_handlers

    app_handlers.register_extra()
    assert len(_our_handlers()) == 8


def test_saved_file_plays_the_same_in_a_fresh_process(tmp_path, example_files):
    blend = tmp_path / "scene.blend"
    build = f"""
        import json, bpy, kimono_addon
        from kimono_lab import example_garment as ex
        from kimono_lab.example_garment import world_rotation_to_local
        kimono_addon.register()
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        rig, garment = ex.build_example_scene()
        bpy.context.view_layer.objects.active = garment
        bpy.ops.kimono.import_targets(filepath={example_files!r})
        garment.kimono.mode = "smooth"
        garment.kimono.joints["ShoulderRight"].threshold = 0.04
        rig.animation_data_create()
        pb = rig.pose.bones["RightArm"]
        for frame, deg in ((1, 0), (30, -65)):
            pb.rotation_quaternion = world_rotation_to_local(rig, "RightArm", (0, 1, 0), deg)
            pb.keyframe_insert("rotation_quaternion", frame=frame)
        values = {{}}
        for frame in (4, 17, 29):
            bpy.context.scene.frame_set(frame)
            values[frame] = {{k.name: k.value for k in garment.data.shape_keys.key_blocks}}
        bpy.context.scene.frame_set(1)
        bpy.ops.wm.save_as_mainfile(filepath={str(blend)!r})
        print("RESULT " + json.dumps(values))
    """
    # The manifest's folder is gone by the time the file is reopened: nothing external is needed.
    reopen = f"""
        import json, bpy, kimono_addon
        kimono_addon.register()
        bpy.ops.wm.open_mainfile(filepath={str(blend)!r})
        garment = bpy.data.objects["Garment"]
        values = {{}}
        for frame in (4, 17, 29):
            bpy.context.scene.frame_set(frame)
            values[frame] = {{k.name: k.value for k in garment.data.shape_keys.key_blocks}}
        print("RESULT " + json.dumps(values))
    """
    import shutil

    delivery = tmp_path / "delivery"
    shutil.copytree(os.path.dirname(example_files), delivery)
    build = build.replace(repr(example_files), repr(str(delivery / "manifest.json")))
    before = run_blender_python(build, tmp_path)
    shutil.rmtree(delivery)
    after = run_blender_python(reopen, tmp_path)
    assert after == before
    assert any(0.0 < v < 1.0 for v in before["17"].values())


def test_extension_builds_validates_and_installs(tmp_path, example_files):
    done = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "build_extension.py"),
                           "--output-dir", str(tmp_path / "dist")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    zip_path = done.stdout.strip().splitlines()[-1]
    assert os.path.isfile(zip_path)
    install = f"""
        import json, bpy, addon_utils, sys
        sys.path[:] = [p for p in sys.path if "kimono" not in p]  # only the installed copy may load
        commands = {{}}  # the command lines the extension registers, for `blender -c NAME`
        register_cli_command = bpy.utils.register_cli_command
        def recording(name, execute):
            commands[name] = execute
            return register_cli_command(name, execute)
        bpy.utils.register_cli_command = recording
        bpy.ops.extensions.package_install_files(filepath={zip_path!r}, repo="user_default", enable_on_install=True)
        module = "bl_ext.user_default.kimono_shape_keys"
        enabled = module in bpy.context.preferences.addons
        handlers = [f.__module__ for f in bpy.app.handlers.frame_change_post]
        from kimono_lab import example_garment as ex
        bpy.ops.wm.read_homefile(use_empty=True)
        rig, garment = ex.build_example_scene()
        bpy.context.view_layer.objects.active = garment
        imported = bpy.ops.kimono.import_targets(filepath={example_files!r})
        blend, jsonl = {str(tmp_path / "installed.blend")!r}, {str(tmp_path / "installed.jsonl")!r}
        bpy.ops.wm.save_as_mainfile(filepath=blend)
        # What `blender -c kimono evaluate ...` runs, from the installed copy alone.
        evaluated = commands["kimono"](["evaluate", blend, "--frames", "1:3", "--out", jsonl])
        refused = commands["kimono"](["evaluate", blend + ".missing"])
        lines = len(open(jsonl).read().splitlines())
        cli_module = commands["kimono"].__module__
        addon_utils.disable(module)
        left = [f.__module__ for f in bpy.app.handlers.frame_change_post if "kimono" in f.__module__]
        print("RESULT " + json.dumps({{"enabled": enabled, "handlers": handlers, "imported": list(imported), "left": left,
                                       "cli": [evaluated, refused, lines, cli_module]}}))
    """
    result = run_blender_python(install, tmp_path)
    assert result["enabled"]
    assert "bl_ext.user_default.kimono_shape_keys.blender.drive.python_backend" in result["handlers"]
    assert result["imported"] == ["FINISHED"]
    assert result["left"] == []
    assert result["cli"] == [0, 2, 1 + 3, "bl_ext.user_default.kimono_shape_keys.blender.cli"]
