"""Ctrl-C: every long command stops within a frame with exit status 130, its input as it was, no
partial output left and whatever it finished kept; a stopped simulate goes on when run again
on its output. Sent as SIGINT to real command-line runs once they are in their frame loops,
and to this process for the mechanism itself (``interrupts``)."""
import hashlib
import os
import signal
import subprocess
import sys
import threading

import bpy
import pytest
from closed_meshes import box
from test_cli import CLI, delivery, scene  # noqa: F401  (fixtures)

from kimono_addon.blender import interrupts
from kimono_addon.core import example_poses
from kimono_addon.core.png_header import read_whole

WAIT = 120  # seconds any one wait may take; a run that ignores Ctrl-C goes on for minutes more
FRAMES = "1:100000"  # minutes of frames: every run below is stopped long before its end


def _digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def _stopped_run(args, started):
    """Run the command line with ``args``; once a line of its stderr satisfies ``started`` (its
    frame loop is under way), send it Ctrl-C. Its exit status and stderr."""
    process = subprocess.Popen([sys.executable, CLI, *map(str, args)], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    lines, seen = [], threading.Event()

    def read():
        for line in process.stderr:
            lines.append(line)
            if started(line):
                seen.set()
        seen.set()  # the end of its output: it will not start now

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        seen.wait(WAIT)
        assert process.poll() is None and any(started(line) for line in lines), "".join(lines)[-3000:]
        process.send_signal(signal.SIGINT)
        process.wait(WAIT)
        reader.join(WAIT)
        return process.returncode, "".join(lines)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def _left_behind(folder):
    """Every file under ``folder``, relative."""
    return sorted(os.path.relpath(os.path.join(top, name), folder) for top, _, names in os.walk(folder) for name in names)


def _assert_stopped(status, stderr):
    assert status == 130, stderr[-3000:]
    assert "stopped" in stderr.splitlines()[-1], stderr[-3000:]
    # Raised where the command stops, never inside Blender's handlers (which print and go on).
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr[-3000:]


LONG_COMMANDS = {
    "evaluate": (["evaluate", "{scene}", "--frames", FRAMES, "--out", "{out}/e.jsonl"], "evaluate frame "),
    "bake": (["bake", "{scene}", "--frames", FRAMES, "--out", "{out}/baked.blend"], "bake Garment "),
    "export-gltf": (["export-gltf", "{scene}", "--frames", FRAMES, "--out", "{out}/k.glb"], "sample Garment "),
    "farm-prepare": (["farm-prepare", "{scene}", "--frames", FRAMES, "--out", "{out}/farm.blend"], "bake Garment "),
}


@pytest.mark.parametrize("command", list(LONG_COMMANDS))
def test_ctrl_c_stops_a_long_command_within_a_frame_leaving_nothing_written(scene, tmp_path, command):  # noqa: F811
    args, started = LONG_COMMANDS[command]
    before = _digest(scene)
    status, stderr = _stopped_run([a.format(scene=scene, out=tmp_path) for a in args], lambda line: line.startswith(started))
    _assert_stopped(status, stderr)
    assert _digest(scene) == before
    assert _left_behind(tmp_path) == []  # neither the output nor a partial file of it


def test_ctrl_c_stops_a_render_keeping_its_whole_frames_and_no_mp4(scene, tmp_path):  # noqa: F811
    frames, mp4 = tmp_path / "frames", tmp_path / "clip.mp4"
    before = _digest(scene)
    # Fewer frames than the others: each is checked writable before the first is rendered.
    status, stderr = _stopped_run(["render", scene, "--engine", "WORKBENCH", "--resolution", "32x24", "--frames", "1:5000",
                                   "--out-dir", frames, "--mp4", mp4], lambda line: line.startswith("render frame "))
    _assert_stopped(status, stderr)
    assert _digest(scene) == before
    kept = _left_behind(tmp_path)
    assert kept and all(name.startswith("frames/frame_") for name in kept), kept  # no MP4, no partial file
    for name in kept:
        read_whole(tmp_path / name)  # each a whole PNG (raises otherwise)


@pytest.fixture
def simulation_scene(example, tmp_path):
    """The example garment with its targets and a body to collide with, saved."""
    assert example.import_targets() == {"FINISHED"}
    body_v, body_t = box(centre=(0.0, 0.0, 1.0), size=(0.2, 0.15, 0.5))  # a torso between the sleeves
    mesh = bpy.data.meshes.new("Body")
    mesh.from_pydata(body_v.tolist(), [], body_t.tolist())
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("Body", mesh))
    path = tmp_path / "input" / "scene.blend"
    path.parent.mkdir()
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


ANGLES = [10, 20, 30, 40, 50, 60]


def _examples_in(path):
    """The names of ShoulderLeft's examples at ``ANGLES`` in the .blend at ``path``."""
    bpy.ops.wm.open_mainfile(filepath=str(path))
    targets = bpy.data.objects["Garment"].kimono.targets
    names = [example_poses.example_name("ShoulderLeft", r) for r in example_poses.about_axis("Z", ANGLES)]
    return [n for n in names if n in targets]


def _simulating(line):
    return line.startswith("simulate ShoulderLeft_")


def test_ctrl_c_stops_simulate_keeping_the_examples_made_and_a_rerun_goes_on(simulation_scene, tmp_path):
    out = tmp_path / "out" / "examples.blend"
    before = _digest(simulation_scene)
    common = ["--joint", "ShoulderLeft", "--angles", ",".join(map(str, ANGLES)), "--axis", "Z", "--pin", "Spine",
              "--body", "Body", "--quality", "draft", "--out", out]
    # Stopped once the first example is made (and being saved) and the next under way.
    status, stderr = _stopped_run(["simulate", simulation_scene, *common], lambda line: line.startswith("example "))
    assert status == 130, stderr[-3000:]
    assert "the examples made so far are in" in stderr and "Traceback" not in stderr, stderr[-3000:]
    assert _digest(simulation_scene) == before
    assert _left_behind(out.parent) == ["examples.blend"]  # no partial save
    made = _examples_in(out)
    assert 1 <= len(made) < len(ANGLES), made

    again = subprocess.run([sys.executable, CLI, "simulate", out, *common, "--overwrite"], capture_output=True, text=True,
                           timeout=WAIT)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"{len(made)} of {len(ANGLES)} poses have an example already" in again.stderr
    simulated = {line.split()[1] for line in again.stderr.splitlines() if _simulating(line)}
    assert simulated and not simulated & set(made), (simulated, made)  # the saved ones are not made again
    assert len(_examples_in(out)) == len(ANGLES)


def _sigint_to_self(*_handler_arguments):
    os.kill(os.getpid(), signal.SIGINT)


def test_ctrl_c_in_a_frame_handler_is_raised_after_the_frame_and_the_handler_put_back(blank):
    previous = signal.getsignal(signal.SIGINT)
    handler = _sigint_to_self  # Ctrl-C while Blender runs a frame handler
    bpy.app.handlers.frame_change_post.append(handler)
    try:
        with pytest.raises(interrupts.Interrupted):
            with interrupts.watch():
                blank.frame_set(2)  # the handler's KeyboardInterrupt would be swallowed by Blender here
                assert blank.frame_current == 2  # the frame itself ran to its end
                with interrupts.watch():  # nested: the inner block stops where it checks
                    interrupts.check()
        assert signal.getsignal(signal.SIGINT) is previous
        interrupts.check()  # nothing left pending once raised
    finally:
        bpy.app.handlers.frame_change_post.remove(handler)


def test_a_watch_puts_the_handler_back_on_an_error_and_raises_a_press_left_unchecked():
    previous = signal.getsignal(signal.SIGINT)
    with pytest.raises(ZeroDivisionError):
        with interrupts.watch():
            _sigint_to_self()
            1 / 0
    assert signal.getsignal(signal.SIGINT) is previous
    interrupts.check()  # the error ended the watch: the press is not raised later by another
    with pytest.raises(interrupts.Interrupted):
        with interrupts.watch():
            _sigint_to_self()  # pressed after the last check: raised when the block ends
    assert issubclass(interrupts.Interrupted, KeyboardInterrupt)  # what catches Ctrl-C catches it
