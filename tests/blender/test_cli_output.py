"""What the command line prints: the add-on's own lines, each command's last one "wrote ...",
Blender's own chatter only with --verbose, and Blender's errors in any case."""
import os
import subprocess
import sys

from test_cli import CLI, cli, delivery, scene  # noqa: F401  (fixtures)

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLIP = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")


def _lines(done):
    return [line for line in (done.stdout + done.stderr).splitlines() if line.strip()]


def test_blender_chatter_only_with_verbose(scene, tmp_path):  # noqa: F811
    quiet = cli("export-gltf", scene, "--bvh", CLIP, "--bvh-scale", "0.056", "--frames", "1:6", "--out", tmp_path / "a.glb")
    loud = cli("export-gltf", scene, "--bvh", CLIP, "--bvh-scale", "0.056", "--frames", "1:6", "--out", tmp_path / "b.glb",
               "--verbose")
    said, everything = _lines(quiet), _lines(loud)
    assert said[-1].startswith(f"wrote {tmp_path / 'a.glb'}")
    chatter = ("Info:", "INFO", "WARNING", "zero length", "Read blend", "Draco", "MeshOptimizer", "parsing bvh")
    assert not [line for line in said if any(word in line for word in chatter)], said
    assert [line for line in everything if any(word in line for word in chatter)]
    assert [line for line in said if line.startswith("wrote")] == [said[-1]]


def test_every_writing_command_ends_with_wrote(scene, tmp_path):  # noqa: F811
    for args, out in ((("bake", scene, "--frames", "1:4"), "baked.blend"),
                      (("evaluate", scene, "--frames", "1:4"), "e.jsonl"),
                      (("farm-prepare", scene, "--frames", "1:4"), "farm.blend"),
                      (("render", scene, "--frames", "1:2", "--engine", "WORKBENCH", "--resolution", "64x48",
                        "--mp4", tmp_path / "r.mp4", "--out-dir"), "frames")):
        option = [] if args[-1] == "--out-dir" else ["--out"]
        done = subprocess.run([sys.executable, CLI, *map(str, args), *option, str(tmp_path / out)], timeout=600,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        lines = [line for line in done.stdout.splitlines() if line.strip()]
        assert done.returncode == 0 and lines[-1].startswith(("wrote 2 frames, " if option == [] else "wrote ")
                                                             + str(tmp_path / out)), lines


def test_a_clips_unit_is_found_and_said_and_leaves_the_rotations_alone(scene, tmp_path):  # noqa: F811
    import json

    found = cli("evaluate", scene, "--bvh", CLIP, "--frames", "1:5", "--out", tmp_path / "found.jsonl")
    assert "read as CMU units" in found.stderr
    given = cli("evaluate", scene, "--bvh", CLIP, "--bvh-scale", "0.01", "--frames", "1:5", "--out", tmp_path / "cm.jsonl")
    assert "read as" not in given.stderr

    def keys(path):
        return [json.loads(line).get("keys") for line in open(path)][1:]
    a, b = keys(tmp_path / "found.jsonl"), keys(tmp_path / "cm.jsonl")
    assert a and all(abs(x[n] - y[n]) < 1e-6 for x, y in zip(a, b) for n in x)


def test_export_gltf_says_it_leaves_the_body_guard_out(tmp_path):
    kimono = os.path.join(REPO, "assets", "kimono")
    guarded = tmp_path / "guarded.blend"
    cli("build", "--garment", "Kimono", "--manifest", os.path.join(kimono, "manifest.json"), "--armature",
        os.path.join(kimono, "base.blend"), "--body-guard", "Body", "--out", guarded)
    done = cli("export-gltf", guarded, "--bvh", CLIP, "--frames", "1:2", "--out", tmp_path / "g.glb")
    warned = [line for line in done.stderr.splitlines() if line.startswith("warning:") and "body guard" in line]
    assert len(warned) == 1 and (tmp_path / "g.glb").is_file()
