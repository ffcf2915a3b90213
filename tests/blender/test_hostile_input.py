"""Hostile deliveries at import: one clear error, the scene exactly as it was."""
import json
import os

import bpy
import numpy as np
import pytest
from helpers import scene_fingerprint

from kimono_lab.example_garment import write_obj


def _edit_manifest(example, change):
    with open(example.manifest) as handle:
        data = json.load(handle)
    change(data, os.path.dirname(example.manifest))
    with open(example.manifest, "w") as handle:
        json.dump(data, handle)


def _far_shape(data, folder):
    first = data["targets"][0]
    path = os.path.join(folder, "far.obj")
    positions = np.zeros((len(bpy.data.objects["Garment"].data.vertices), 3))
    positions[0, 0] = 1e300
    write_obj(path, positions)
    first["shape"] = "far.obj"


@pytest.mark.parametrize("change, words", [
    (_far_shape, "m from the garment's origin"),
    (lambda data, folder: data["targets"][0].update(name="n" * 64), "at most 63 bytes"),
    (lambda data, folder: data.update(obj_scale=1e308), "'obj_scale' must be a positive number from"),
    (lambda data, folder: data["targets"][0]["rotation"].update(quaternion=[10**400, 0, 0, 0]), "absurdly large"),
])
def test_values_that_cannot_be_held_are_refused_at_import(example, change, words):
    _edit_manifest(example, change)
    before = scene_fingerprint(example.garment)
    with pytest.raises(RuntimeError, match=words):
        example.import_targets()
    assert scene_fingerprint(example.garment) == before
