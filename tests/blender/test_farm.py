"""Farm rendering: check-farm reports what a worker without the add-on would lose, farm-prepare
makes a file it renders the same (and refuses settings past the limits), assemble checks every
frame before it joins them, and the Open Job Description template runs whole with ``openjd run``:
every frame there, each the same as a single-process render of the prepared file; no value of
its parameters is ever run as code."""
import json
import os
import struct
import subprocess
import sys
import zlib

import bpy
import numpy as np
import pytest
from test_cli import REPO, cli, delivery, scene  # noqa: F401 (fixtures)
from test_lifecycle import run_blender_python

from kimono_addon.blender.pipeline import farm as farm_step
from kimono_addon.blender.pipeline.errors import PipelineError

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


def test_farm_prepare_refuses_settings_past_the_limits_in_one_line(scene, tmp_path):  # noqa: F811
    out = tmp_path / "prepared.blend"
    done = cli("farm-prepare", scene, "--resolution", "100000x100000", "--frames=-10:-5", "--samples", "-5",
               "--engine", "WORKBENCH", "--out", out, expect=2)
    line = done.stderr.strip().splitlines()[-1]
    for words in ("--resolution 100000x100000: each side must be 4 to 16,384 pixels", "--samples -5: must be 1 to 65,536",
                  "--frames -10:-5: frame numbers must be 0 to 1,048,574"):
        assert words in line, done.stderr
    assert not out.exists() and "baked" not in done.stderr  # refused before the bake


@pytest.mark.parametrize("resolution, samples, frames, words", [
    ((16384, 16384), 65536, "1000000:1048574", None),
    ((4, 4), 1, (0, 0, 1), None),
    ((16385, 720), 16, "1:48", "--resolution 16385x720"),
    ((1280, 3), 16, "1:48", "--resolution 1280x3"),
    ((1280, 720), 0, "1:48", "--samples 0"),
    ((1280, 720), 65537, "1:48", "--samples 65537"),
    ((1280, 720), 16, "1:1048575", "--frames 1:1048575"),
    ((1280, 720), 16, (-1, 5, 1), "--frames -1:5"),
    ((1280, 720), 16, "9:3", "the end is before the start"),
])
def test_farm_prepare_settings_are_checked_against_the_limits(resolution, samples, frames, words):
    if words is None:
        farm_step.check_settings(resolution, samples, frames)
        return
    with pytest.raises(PipelineError, match=words.replace("(", r"\(")):
        farm_step.check_settings(resolution, samples, frames)


def _png(path, width=32, height=24, shade=0.5, claimed=None):
    """A PNG frame (8-bit RGB) of one shade with a gradient; its header may claim another size."""
    rows = np.empty((height, 1 + width * 3), dtype=np.uint8)
    rows[:, 0] = 0  # each row's filter: none
    rows[:, 1:] = np.clip(shade * 255 + np.arange(width * 3) % 7, 0, 255).astype(np.uint8)
    cw, ch = claimed or (width, height)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", cw, ch, 8, 2, 0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(rows.tobytes())) + chunk(b"IEND", b""))
    return path


def _frames(folder, count=4, **kwargs):
    folder.mkdir(exist_ok=True)
    return [_png(folder / f"frame_{n:04d}.png", shade=n / (count + 1), **kwargs) for n in range(1, count + 1)]


def _corrupt(path):
    """Image data that does not inflate, in a chunk whose checksum matches: Blender's sequencer
    crashes on it."""
    data = path.read_bytes()
    garbage = b"\x78\x9c" + b"not deflate" * 9
    body = b"IDAT" + garbage
    path.write_bytes(data[:33] + struct.pack(">I", len(garbage)) + body + struct.pack(">I", zlib.crc32(body))
                     + data[-12:])


def _stray(name, **kwargs):
    return lambda folder: _png(folder / name, **kwargs)


ASSEMBLE_REFUSALS = {
    "not a PNG": (lambda f: (f / "frame_0003.png").write_bytes(b"GIF89a" + bytes(100)),
                  "frames that are not whole PNGs: frame_0003.png (not a PNG"),
    "a small PNG claiming 30000x30000": (lambda f: _png(f / "frame_0002.png", 1, 1, claimed=(30000, 30000)),
                                         "frames larger than 16,384 pixels a side: frame_0002.png is 30000x30000"),
    "cut short": (lambda f: (f / "frame_0004.png").write_bytes((f / "frame_0004.png").read_bytes()[:-20]),
                  "frame_0004.png (a PNG cut short"),
    "damaged data": (lambda f: _corrupt(f / "frame_0002.png"),
                     "frame_0002.png (a damaged PNG (its image data does not inflate))"),
    "sizes differ": (lambda f: _png(f / "frame_0002.png", 30, 24),
                     "not all one size: most are 32x24, but frame_0002.png is 30x24"),
    "odd sides for the MP4": (lambda f: [_png(p, 31, 23) for p in sorted(f.iterdir())],
                              "the frames are 31x23: an H.264 MP4 needs even sides"),
    "a gap": (lambda f: (f / "frame_0003.png").unlink(), "frames missing: 3 (between frame_0002.png and frame_0004.png)"),
    "a lone frame far past the rest": (_stray("frame_0999.png"),
                                       "frames missing: 5-998 (between frame_0004.png and frame_0999.png)"),
    "two names for one frame": (_stray("frame_2.png"), "two files for one frame: frame_0002.png and frame_2.png"),
    "padded unlike the rest": (lambda f: (f / "frame_0004.png").rename(f / "frame_04.png"),
                               "frames numbered unlike the rest, padded to other widths: frame_04.png"),
    "stray files": (lambda f: [_stray(n)(f) for n in ("frame_0001.jpg", "frame_2a.png", "frame_.png")],
                    "not frames named frame_NNNN.png, beside the frames: frame_.png, frame_0001.jpg, frame_2a.png; move"),
    "--mp4 and --sheet one path": (lambda f: {"sheet": str(f.parent / "out" / "render.mp4")},
                                   "--mp4 and --sheet name one file"),
    "--mp4 and --sheet one path, spelt apart": (lambda f: {"sheet": str(f.parent / "out" / "." / "render.mp4")},
                                                "--mp4 and --sheet name one file"),
    "an output is a frame": (lambda f: {"sheet": str(f / "frame_0002.png"), "overwrite": True}, "is one of the frames"),
}


@pytest.mark.parametrize("case", ASSEMBLE_REFUSALS)
def test_assemble_refuses_frames_it_cannot_join_whole_before_writing_anything(tmp_path, case):
    change, words = ASSEMBLE_REFUSALS[case]
    folder = tmp_path / "frames"
    _frames(folder)
    arguments = {"mp4": str(tmp_path / "out" / "render.mp4"), "sheet": str(tmp_path / "out" / "sheet.png")}
    extra = change(folder)
    arguments.update(extra if isinstance(extra, dict) else {})
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    with pytest.raises(PipelineError) as refused:
        farm_step.assemble(str(folder), **arguments)
    assert words in str(refused.value) and "\n" not in str(refused.value), str(refused.value)
    assert not os.listdir(tmp_path / "out") if (tmp_path / "out").exists() else True  # nothing, not even a partial file
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before  # the frames untouched


def test_assemble_names_at_most_a_few_files_in_its_line(tmp_path):
    folder = tmp_path / "frames"
    _frames(folder, count=3)
    for n in range(10, 60, 2):
        _png(folder / f"frame_{n:04d}.png")
    with pytest.raises(PipelineError, match=r"frames missing: 4-9 \(between frame_0003.png and frame_0010.png\), 11 "
                                            r"\(between frame_0010.png and frame_0012.png\), 13 .* and 22 more$"):
        farm_step.assemble(str(folder), sheet=str(tmp_path / "sheet.png"))


def test_assemble_writes_both_outputs_whole_or_leaves_the_old_ones(tmp_path):
    folder = tmp_path / "frames"
    _frames(folder, count=6, width=64, height=48)
    mp4, sheet = tmp_path / "out" / "render.mp4", tmp_path / "out" / "sheet.png"
    done = cli("assemble", folder, "--mp4", mp4, "--sheet", sheet)
    assert f"wrote {mp4}" in done.stdout and f"wrote {sheet}" in done.stdout
    assert mp4.read_bytes()[4:8] == b"ftyp"  # an MP4 (ISO media) file
    sheet_image = bpy.data.images.load(str(sheet), check_existing=False)
    assert tuple(sheet_image.size) == (4 * 320, 2 * 240)  # six tiles of 320x240, four to a row
    bpy.data.images.remove(sheet_image)
    assert sorted(os.listdir(mp4.parent)) == ["render.mp4", "sheet.png"]  # no partial file left
    # A frame that passes for a PNG to a glance but does not inflate: refused in one line before
    # anything is replaced (Blender's sequencer would crash on it).
    written = mp4.read_bytes(), sheet.read_bytes()
    _corrupt(folder / "frame_0005.png")
    done = cli("assemble", folder, "--mp4", mp4, "--sheet", sheet, "--overwrite", expect=2)
    assert done.stderr.strip().count("\n") == 0 and "frame_0005.png (a damaged PNG" in done.stderr, done.stderr
    assert (mp4.read_bytes(), sheet.read_bytes()) == written
    assert sorted(os.listdir(mp4.parent)) == ["render.mp4", "sheet.png"]


# Quotes, $( ), backticks, newlines, ; && ||, a glob and OpenJD's own {{ }}: in a shell line any of
# them would run the canary's touch. CANARY is filled in with a path per test.
HOSTILE = ("x'$(touch CANARY)'\"$(touch CANARY)\"`touch CANARY`;touch CANARY && touch CANARY\n"
           "|| $(touch${IFS}CANARY) * {{Param.SceneFile}} -P evil.py")
# The same for a command parameter, whose words are split at white space: no word has a space.
HOSTILE_WORDS = ("x'$(touch${IFS}CANARY)' \"$(touch${IFS}CANARY)\" `touch${IFS}CANARY` ;touch${IFS}CANARY\n"
                 "&&touch${IFS}CANARY * ~ {{Param.OutputDir}}")
RECORDER = """import json, sys
with open(sys.argv[1], "a") as log:
    log.write(json.dumps(sys.argv[2:]) + "\\n")
"""


def _recorded_run(tmp_path, parameters):
    """``openjd run`` of the whole job with every program a recorder of its arguments (PROGRAM in
    a value), the parameters from a JSON file (so that newlines pass): the run, the arguments
    each program got and the canary, which a value that ran as code would have made."""
    openjd = _openjd()
    canary = tmp_path / "canary"
    recorder, log = tmp_path / "recorder.py", tmp_path / "argv.jsonl"
    recorder.write_text(RECORDER)
    values = {"KimonoCommand": "PROGRAM kimono", "BlenderCommand": "PROGRAM blender", "SceneFile": str(tmp_path / "s.blend"),
              "OutputDir": str(tmp_path / "out"), "FrameStart": 1, "FrameEnd": 3, "ChunkSize": 2, "Engine": "EEVEE",
              "Resolution": "96x72", "Samples": 7, "MotionKind": "bvh", "MotionFile": str(tmp_path / "walk.bvh"),
              "BvhScale": 0.5, **parameters}
    program = f"{sys.executable} {recorder} {log}"
    values = {k: v.replace("CANARY", str(canary)).replace("PROGRAM", program) if isinstance(v, str) else v
              for k, v in values.items()}
    (tmp_path / "parameters.json").write_text(json.dumps(values))
    done = subprocess.run([openjd, "run", TEMPLATE, "--step", "Assemble", "--run-dependencies",
                           "-p", f"file://{tmp_path / 'parameters.json'}"], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path)
    calls = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    return done, values, calls, canary


@pytest.mark.whole_pipeline
def test_no_parameter_of_the_job_template_runs_as_code(tmp_path):
    # Every free-text parameter hostile at once: each value reaches the programs verbatim, as one
    # argument (the paths inside --option=value), and the canary's touch never runs.
    hostile = HOSTILE.replace("CANARY", str(tmp_path / "canary"))
    done, values, calls, canary = _recorded_run(tmp_path, {
        "SceneFile": f"{tmp_path}/scene {HOSTILE}.blend", "MotionFile": f"-{HOSTILE}", "BoneMap": HOSTILE,
        "OutputDir": f"{tmp_path}/out {HOSTILE}",
        "KimonoCommand": f"PROGRAM kimono {HOSTILE_WORDS}", "BlenderCommand": f"PROGRAM blender {HOSTILE_WORDS}"})
    assert done.returncode == 0 and "Session ended successfully" in done.stdout, done.stdout[-3000:] + done.stderr[-2000:]
    assert not canary.exists()
    words = HOSTILE_WORDS.replace("CANARY", str(canary)).split()
    assert len(words) == 8 and words[-1] == "{{Param.OutputDir}}"
    out = f"{tmp_path}/out {hostile}"
    assert calls == [
        ["kimono", *words, "farm-prepare", f"{tmp_path}/scene {hostile}.blend", f"--bvh=-{hostile}", "--bvh-scale=0.5",
         f"--bone-map={hostile}", "--frames=1:3", "--engine=EEVEE", "--resolution=96x72", "--samples=7",
         f"--out={out}/prepared.blend", "--overwrite"],
        ["kimono", *words, "check-farm", f"{out}/prepared.blend"],
        ["blender", *words, "-b", f"{out}/prepared.blend", "-o", f"{out}/frames/frame_####", "-F", "PNG", "-x", "1",
         "-s", "1", "-e", "2", "-a"],
        ["blender", *words, "-b", f"{out}/prepared.blend", "-o", f"{out}/frames/frame_####", "-F", "PNG", "-x", "1",
         "-s", "3", "-e", "3", "-a"],
        ["kimono", *words, "assemble", f"{out}/frames", f"--mp4={out}/render.mp4", f"--sheet={out}/contact_sheet.png",
         "--overwrite"],
    ]


@pytest.mark.parametrize("name, value", [
    ("Resolution", HOSTILE), ("Resolution", "96x72;touch CANARY"), ("Resolution", "96x72\ntouch"), ("Resolution", "97x72"),
    ("Resolution", "100000x72"), ("FrameStart", "1;touch CANARY"), ("FrameStart", -5), ("FrameEnd", "$(touch CANARY)"),
    ("FrameEnd", 0), ("ChunkSize", "`touch CANARY`"), ("ChunkSize", 0), ("Samples", "8 && touch CANARY"), ("Samples", 0),
    ("Samples", 65537), ("BvhScale", "nan"), ("BvhScale", "1e400"), ("BvhScale", "0.5;touch CANARY"),
    ("MotionKind", HOSTILE), ("Engine", "CYCLES;touch CANARY"), ("MotionFile", ""), ("KimonoCommand", " \n "),
])
@pytest.mark.whole_pipeline
def test_a_checked_parameter_with_a_bad_value_is_refused_before_anything_runs(tmp_path, name, value):
    done, _, calls, canary = _recorded_run(tmp_path, {name: value})
    assert done.returncode != 0, done.stdout[-2000:]
    assert not canary.exists() and calls == []  # no program ran, the canary's touch least of all
