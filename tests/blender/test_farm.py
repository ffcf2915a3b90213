"""Farm rendering: check-farm reports what a worker without the add-on would lose, farm-prepare
makes a file it renders the same, and the Open Job Description template runs whole with
``openjd run``: every frame there, each the same as a single-process render of the prepared file."""
import os
import subprocess
import sys

import bpy
import numpy as np
import pytest
from test_cli import REPO, cli, delivery, scene  # noqa: F401 (fixtures)
from test_lifecycle import run_blender_python

TEMPLATE = os.path.join(REPO, "farm", "openjd", "kimono-render.yaml")
OPENJD = os.path.join(REPO, ".venv", "farm", "bin", "openjd")
BLENDER = f"{sys.executable} -m kimono_lab.blender_shim"  # plain Blender's command line, no add-on
KIMONO = f"{sys.executable} {os.path.join(REPO, 'scripts', 'kimono_cli.py')}"


def _openjd():
    if not os.path.isfile(OPENJD):
        if os.environ.get("CI"):
            pytest.fail(f"{OPENJD} is missing: make test builds it from requirements-farm.txt")
        pytest.skip("openjd-cli is not installed here (make test installs it)")
    return OPENJD


def test_check_farm_reports_what_a_worker_would_lose(scene, tmp_path):  # noqa: F811
    done = cli("check-farm", scene, expect=1)
    assert "handler: garment 'Garment' is driven by the add-on's Python frame handler" in done.stdout
    risky = tmp_path / "risky.blend"
    run_blender_python(f"""
        import json, bpy
        from kimono_addon.blender.pipeline import scene as s
        s.ensure_registered()
        bpy.ops.wm.open_mainfile(filepath={str(scene)!r})
        garment = bpy.data.objects["Garment"]
        fcurve = garment.driver_add("location", 0)
        fcurve.driver.expression = "__import__('os').getpid() * 0"
        image = bpy.data.images.new("Decal", 4, 4)
        image.source, image.filepath = "FILE", "/no/such/folder/decal.png"
        image.use_fake_user = True
        text = bpy.data.texts.new("startup.py")
        text.use_module = True
        bpy.ops.wm.save_as_mainfile(filepath={str(risky)!r})
        print("RESULT " + json.dumps(True))
    """, tmp_path)
    done = cli("check-farm", risky, expect=1)
    for words in ("python driver: Garment location", "script: text 'startup.py'",
                  "absolute path: image 'Decal' is named by an absolute path", "missing file: image 'Decal'"):
        assert words in done.stdout, done.stdout


def test_farm_prepare_makes_a_farm_safe_file_or_none(scene, tmp_path):  # noqa: F811
    prepared = tmp_path / "prepared.blend"
    cli("farm-prepare", scene, "--frames", "1:6", "--engine", "WORKBENCH", "--resolution", "96x72", "--out", prepared)
    done = cli("check-farm", prepared)
    assert "farm-safe: a worker without the add-on renders this file as it is" in done.stdout
    drivers = tmp_path / "drivers.blend"
    cli("farm-prepare", scene, "--frames", "1:6", "--drive", "drivers", "--engine", "WORKBENCH", "--out", drivers)
    cli("check-farm", drivers)
    # A file that would still render differently is not written.
    risky = tmp_path / "risky.blend"
    run_blender_python(f"""
        import json, bpy
        from kimono_addon.blender.pipeline import scene as s
        s.ensure_registered()
        bpy.ops.wm.open_mainfile(filepath={str(scene)!r})
        bpy.data.objects["Garment"].driver_add("location", 0).driver.expression = "__import__('math').pi * 0"
        bpy.ops.wm.save_as_mainfile(filepath={str(risky)!r})
        print("RESULT " + json.dumps(True))
    """, tmp_path)
    out = tmp_path / "not_written.blend"
    done = cli("farm-prepare", risky, "--frames", "1:2", "--out", out, expect=2)
    assert "would still render differently" in done.stderr and "needs Python" in done.stderr
    assert not out.exists()


def _pixels(path):
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        pixels = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels


@pytest.mark.whole_pipeline
def test_the_job_template_checks_and_runs_whole_locally(scene, tmp_path):  # noqa: F811
    openjd = _openjd()
    checked = subprocess.run([openjd, "check", TEMPLATE], capture_output=True, text=True, timeout=120)
    assert checked.returncode == 0 and "passes validation" in checked.stdout, checked.stdout + checked.stderr
    out = tmp_path / "job"
    done = subprocess.run([openjd, "run", TEMPLATE, "--step", "Assemble", "--run-dependencies",
                           "-p", f"SceneFile={scene}", "-p", f"OutputDir={out}", "-p", "FrameStart=1", "-p", "FrameEnd=6",
                           "-p", "ChunkSize=4", "-p", "Engine=WORKBENCH", "-p", "Resolution=96x72",
                           "-p", f"KimonoCommand={KIMONO}", "-p", f"BlenderCommand={BLENDER}"],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0 and "Session ended successfully" in done.stdout, done.stdout[-3000:] + done.stderr[-2000:]
    frames = [out / "frames" / f"frame_{f:04d}.png" for f in range(1, 7)]
    assert all(f.is_file() for f in frames), sorted(os.listdir(out / "frames"))
    assert (out / "render.mp4").stat().st_size > 0 and (out / "contact_sheet.png").is_file()
    # The same frames from one process on the prepared file.
    single = tmp_path / "single"
    rendered = subprocess.run(BLENDER.split() + ["-b", str(out / "prepared.blend"), "-o", str(single / "frame_####"),
                                                 "-F", "PNG", "-x", "1", "-s", "1", "-e", "6", "-a"],
                              capture_output=True, text=True, timeout=600, env=dict(os.environ, PYTHONPATH=REPO))
    assert rendered.returncode == 0, rendered.stderr[-2000:]
    for frame in frames:
        assert np.abs(_pixels(frame) - _pixels(single / frame.name)).max() <= 1.0 / 255.0, frame.name
    # And the frames change: the garment moves.
    assert np.abs(_pixels(frames[0]) - _pixels(frames[-1])).max() > 0.05
