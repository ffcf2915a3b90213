"""The command line as a careless user meets it: a command deletes or replaces only what it wrote
itself, and every bad input is one line on stderr and exit status 2, checked before any work."""
import json
import os
import stat

import pytest
from test_cli import cli, delivery, scene  # noqa: F401  (fixtures)


def _one_line_refusal(done):
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2, done.stderr[-2000:]
    assert len(lines) == 1 and ": error: " in lines[0] and "Traceback" not in done.stderr, done.stderr[-2000:]
    return lines[0]


def test_export_database_over_a_folder_replaces_only_its_own_files(scene, tmp_path):  # noqa: F811
    folder = tmp_path / "work"
    folder.mkdir()
    (folder / "scene.blend").write_bytes(scene.read_bytes())  # the input, in the folder it exports to
    (folder / "notes.txt").write_text("mine\n")
    (folder / "targets").mkdir()
    (folder / "targets" / "sketch.png").write_bytes(b"not the delivery's")
    refused = cli("export-database", folder / "scene.blend", "--out", folder, expect=2)
    assert "is not an empty folder" in _one_line_refusal(refused)

    cli("export-database", folder / "scene.blend", "--out", folder, "--overwrite")
    manifest = json.loads((folder / "manifest.json").read_text())
    shapes = {t["shape"] for t in manifest["targets"]}
    assert len(shapes) == 14 and all((folder / s).is_file() for s in shapes)
    assert (folder / "notes.txt").read_text() == "mine\n"
    assert (folder / "targets" / "sketch.png").read_bytes() == b"not the delivery's"
    assert (folder / "scene.blend").read_bytes() == scene.read_bytes()
    assert stat.S_IMODE(os.stat(folder).st_mode) & 0o055, "the folder keeps a mode others can read"

    # Again, from a manifest that named one more file: the old delivery's file goes, nothing else.
    manifest["targets"].append(dict(manifest["targets"][0], name="Old", shape="targets/Old.obj.gz"))
    (folder / "manifest.json").write_text(json.dumps(manifest))
    (folder / "targets" / "Old.obj.gz").write_bytes(b"old delivery")
    cli("export-database", folder / "scene.blend", "--out", folder, "--overwrite")
    assert not (folder / "targets" / "Old.obj.gz").exists()
    assert (folder / "notes.txt").exists() and (folder / "targets" / "sketch.png").exists()
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")], "no staging folder left"


def test_export_database_refuses_links_long_names_and_missing_parents(scene, tmp_path):  # noqa: F811
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real, target_is_directory=True)
    line = _one_line_refusal(cli("export-database", scene, "--out", tmp_path / "link", expect=2))
    assert "symbolic link" in line
    (real / "targets").symlink_to(tmp_path, target_is_directory=True)
    line = _one_line_refusal(cli("export-database", scene, "--out", real, "--overwrite", expect=2))
    assert "symbolic link" in line
    line = _one_line_refusal(cli("export-database", scene, "--out", tmp_path / ("n" * 250), expect=2))
    assert "bytes long" in line
    line = _one_line_refusal(cli("export-database", scene, "--out", tmp_path / "no" / "such" / "out", expect=2))
    assert "make it first" in line
    assert sorted(os.listdir(tmp_path)) == ["link", "real"] and os.listdir(real) == ["targets"]


def test_unreadable_blend_is_one_line_and_exit_2(tmp_path):
    empty = tmp_path / "empty.blend"
    empty.write_bytes(b"")
    truncated = tmp_path / "truncated.blend"
    truncated.write_bytes(b"BLENDER-v402RENDH" + b"\0" * 64)
    for path in (empty, truncated):
        for command in ("check-farm", "evaluate"):
            line = _one_line_refusal(cli(command, path, expect=2))
            assert "cannot be opened as a .blend" in line and "Location" not in line


def test_outputs_with_names_too_long_are_refused_before_any_work(scene, tmp_path):  # noqa: F811
    long_name = tmp_path / ("g" * 240 + ".glb")
    line = _one_line_refusal(cli("export-gltf", scene, "--out", long_name, expect=2))
    assert "bytes long" in line
    line = _one_line_refusal(cli("evaluate", scene, "--out", tmp_path / ("e" * 300), expect=2))
    assert "bytes long" in line
    assert os.listdir(tmp_path) == []


def test_simulate_never_writes_over_its_input_unasked(scene, tmp_path):  # noqa: F811
    before = scene.read_bytes()
    line = _one_line_refusal(cli("simulate", scene, "--joint", "ShoulderRight", "--angles", "30", "--body", "Body",
                                 "--out", scene, expect=2))
    assert "is the input scene: pass --overwrite" in line
    assert scene.read_bytes() == before


@pytest.mark.parametrize("text, words", [
    ("[" * 200_000 + "]" * 200_000, "nested"),
    ('{"bones": {"LeftArm": "\\ud800"}}', "not valid text"),
])
def test_a_hostile_bone_map_is_one_line(scene, tmp_path, text, words):  # noqa: F811
    bone_map = tmp_path / "map.json"
    bone_map.write_text(text)
    clip = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                        "assets", "mocap", "cmu_01_01.bvh")
    line = _one_line_refusal(cli("evaluate", scene, "--bvh", clip, "--bone-map", bone_map, "--frames", "1:2", expect=2))
    assert words in line


def test_bake_of_a_still_armature_says_how_to_give_a_motion(tmp_path):
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    still = tmp_path / "still.blend"
    cli("build", "--garment", "Kimono", "--manifest", os.path.join(repo, "assets", "kimono", "manifest.json"),
        "--armature", os.path.join(repo, "assets", "kimono", "base.blend"), "--out", still)
    line = _one_line_refusal(cli("bake", still, "--out", tmp_path / "baked.blend", expect=2))
    assert "--bvh" in line and "no animation" in line
    assert not (tmp_path / "baked.blend").exists()
    clip = os.path.join(repo, "assets", "mocap", "cmu_01_01.bvh")
    cli("bake", still, "--bvh", clip, "--frames", "1:3", "--out", tmp_path / "baked.blend")
    assert (tmp_path / "baked.blend").is_file()


def test_render_to_an_mp4_at_odd_sides_is_refused_before_rendering(scene, tmp_path):  # noqa: F811
    line = _one_line_refusal(cli("render", scene, "--out-dir", tmp_path / "frames", "--mp4", tmp_path / "a.mp4",
                                 "--resolution", "641x480", "--engine", "WORKBENCH", expect=2))
    assert "even sides" in line and not (tmp_path / "frames").exists()
