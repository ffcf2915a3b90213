"""Fixtures for tests against the real bpy wheel: a fresh empty scene per test, the add-on
registered once, and the built-in example garment with its posed target OBJs."""
import os
import shutil
import sys

import bpy
import numpy as np
import pytest

import kimono_addon

_exit_status = 0


def pytest_sessionfinish(session, exitstatus):
    global _exit_status
    _exit_status = int(exitstatus)


def pytest_unconfigure(config):
    # After pytest's summary: leave without Python's shutdown, which the bpy 4.2 wheel crashes in
    # (and the 4.5 wheel can hang in) once add-on classes were registered.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_exit_status)


@pytest.fixture(scope="session", autouse=True)
def addon():
    kimono_addon.register()
    yield kimono_addon
    kimono_addon.unregister()


@pytest.fixture
def blank():
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    return bpy.context.scene


@pytest.fixture(scope="session")
def example_files(tmp_path_factory):
    """The example's target OBJs and manifest, written once per session."""
    from kimono_lab import example_garment

    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    rig, garment = example_garment.build_example_scene()
    directory = str(tmp_path_factory.mktemp("example"))
    return example_garment.write_example_targets(garment, rig, directory)


@pytest.fixture
def example(blank, example_files, tmp_path):
    """A fresh example scene (armature + skinned garment, no targets yet) and a private copy of
    its manifest directory that a test may damage."""
    from kimono_lab import example_garment

    rig, garment = example_garment.build_example_scene()
    directory = tmp_path / "delivery"
    shutil.copytree(os.path.dirname(example_files), directory)
    bpy.context.view_layer.objects.active = garment
    garment.select_set(True)
    return Example(rig, garment, str(directory / "manifest.json"))


class Example:
    def __init__(self, rig, garment, manifest):
        self.rig, self.garment, self.manifest = rig, garment, manifest

    def import_targets(self, path=None, **kwargs):
        bpy.context.view_layer.objects.active = self.garment
        return bpy.ops.kimono.import_targets(filepath=path or self.manifest, **kwargs)

    def key_values(self):
        return {k.name: k.value for k in self.garment.data.shape_keys.key_blocks}


SPHERE_RADIUS = 0.12


@pytest.fixture
def dressed(example):
    """The example garment with its targets and a body: a sphere on the garment (so that some of
    the garment is inside it), skinned to the spine by an Armature modifier (so that it moves)."""
    from mathutils import Vector

    assert example.import_targets() == {"FINISHED"}
    rig, garment = example.rig, example.garment
    co = np.array([v.co[:] for v in garment.data.vertices])
    centre = garment.matrix_world @ Vector(co[np.argmin(np.linalg.norm(co - co.mean(axis=0), axis=1))])
    bpy.ops.mesh.primitive_uv_sphere_add(radius=SPHERE_RADIUS, location=centre, segments=48, ring_count=24)
    body = bpy.context.active_object
    body.name = "Body"
    group = body.vertex_groups.new(name="Spine")
    group.add(list(range(len(body.data.vertices))), 1.0, "REPLACE")
    body.modifiers.new("Armature", "ARMATURE").object = rig
    bpy.context.view_layer.objects.active = garment
    return garment, body
