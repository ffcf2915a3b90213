"""Export glTF: read the .glb back and check the morph targets, the vertices, the morph weights
on every frame against the key values Blender computed, and the database in the extras."""
import json

import bpy
import numpy as np
import pytest
from test_cli import cli, delivery, scene  # noqa: F401 (fixtures)

from kimono_addon.core import glb, gltf_schema


def _weights(document, binary, node_name):
    node = next(i for i, n in enumerate(document["nodes"]) if n.get("name") == node_name)
    for animation in document["animations"]:
        for channel in animation["channels"]:
            if channel["target"].get("node") == node and channel["target"]["path"] == "weights":
                sampler = animation["samplers"][channel["sampler"]]
                return glb.accessor(document, binary, sampler["input"]), glb.accessor(document, binary, sampler["output"])
    raise AssertionError("no morph weight animation on the garment")


def test_export_gltf_round_trip(scene, tmp_path):  # noqa: F811
    out, evaluated = tmp_path / "kimono.glb", tmp_path / "e.jsonl"
    cli("export-gltf", scene, "--frames", "1:48", "--out", out)
    cli("evaluate", scene, "--frames", "1:48", "--out", evaluated)
    lines = [json.loads(line) for line in open(evaluated)]
    names = [t["name"] for t in lines[0]["database"]["targets"]]
    document, binary = glb.read(str(out))
    mesh = next(m for m in document["meshes"] if m.get("extras", {}).get("targetNames"))
    order = mesh["extras"]["targetNames"]
    assert sorted(order) == sorted(names)
    # Vertices: every primitive's targets have its vertex count, and its positions are the garment's.
    bpy.ops.wm.open_mainfile(filepath=str(scene))
    garment = bpy.data.objects["Garment"]
    blender = np.array([v.co[:] for v in garment.data.vertices])
    exported = []
    for primitive in mesh["primitives"]:
        count = document["accessors"][primitive["attributes"]["POSITION"]]["count"]
        assert len(primitive["targets"]) == len(order)
        assert all(document["accessors"][t["POSITION"]]["count"] == count for t in primitive["targets"])
        exported.append(glb.accessor(document, binary, primitive["attributes"]["POSITION"]))
    exported = np.concatenate(exported)
    as_blender = np.stack([exported[:, 0], -exported[:, 2], exported[:, 1]], axis=1)  # glTF is Y up
    unique = np.unique(np.round(as_blender, 5), axis=0)
    assert len(unique) == len(blender)  # split only where normals or seams part, never merged
    assert np.abs(np.sort(np.round(blender, 5), axis=0) - np.sort(unique, axis=0)).max() < 1e-4
    # The weights on every frame are the key values Blender computed.
    times, weights = _weights(document, binary, "Garment")
    assert len(times) == 48
    np.testing.assert_allclose(times, np.arange(1, 49) / bpy.context.scene.render.fps, atol=1e-5)  # frame / fps
    weights = weights.reshape(48, len(order))
    expected = np.array([[line["keys"][name] for name in order] for line in lines[1:]])
    assert np.abs(weights - expected).max() <= 1e-6
    assert np.ptp(expected, axis=0).max() > 0.5  # the motion moves them
    # Blender's own glTF importer reads it back: the garment with the same shape keys.
    import addon_utils

    addon_utils.enable("io_scene_gltf2", default_set=False)
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    bpy.ops.import_scene.gltf(filepath=str(out))
    imported = next(o for o in bpy.data.objects if o.type == "MESH" and o.data.shape_keys
                    and len(o.data.shape_keys.key_blocks) == len(order) + 1)
    assert [b.name for b in imported.data.shape_keys.key_blocks[1:]] == order
    assert imported.find_armature() is not None
    # The database in the extras drives the morphs as Blender does.
    node = next(n for n in document["nodes"] if n.get("name") == "Garment")
    database, morphs = gltf_schema.read_database_extras(node["extras"]["kimono_database"])
    assert [order[m] for m in morphs] == [t.name for t in database.targets]
    for line in lines[1:]:
        rotations = {name: joint["rotation_wxyz"] for name, joint in line["joints"].items()}
        ratios = database.evaluate(rotations).ratios
        np.testing.assert_allclose(ratios, [line["targets"][t.name]["ratio"] for t in database.targets], atol=1e-9)


def test_the_export_leaves_the_scene_as_it_was(example, tmp_path):
    example.import_targets()
    current = bpy.context.scene
    current.frame_start, current.frame_end = 3, 20
    current.frame_set(7)
    garment = example.garment
    bpy.context.view_layer.objects.active = garment
    assert bpy.ops.kimono.export_gltf(filepath=str(tmp_path / "k.glb")) == {"FINISHED"}
    assert (current.frame_start, current.frame_end, current.frame_current) == (3, 20, 7)
    assert garment.kimono.enabled and "kimono_database" not in garment.keys()
    from kimono_addon.blender.drive import baking

    assert not baking.baked_fcurves(garment)  # the sampling's keyframes are gone again


def test_a_name_that_is_not_glb_is_refused(scene, tmp_path):  # noqa: F811
    done = cli("export-gltf", scene, "--frames", "1:2", "--out", tmp_path / "k.gltf", expect=2)
    assert "give a .glb name" in done.stderr


@pytest.mark.parametrize("bad", [{"schema": "other"}, {"schema": "kimono-database", "version": 2}])
def test_extras_of_another_kind_are_refused(bad):
    with pytest.raises(ValueError):
        gltf_schema.read_database_extras(bad)
