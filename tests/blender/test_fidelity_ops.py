"""The automatic-threshold operator and the CLI's build --auto-thresholds."""
import json
import os
import subprocess
import sys

import bpy
import pytest

from kimono_addon.blender import fidelity_ops, runtime
from kimono_addon.core import fidelity

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
KIMONO = os.path.join(REPO, "assets", "kimono")
CLI = os.path.join(REPO, "scripts", "kimono_cli.py")


def test_operator_sets_the_thresholds_core_chooses(example):
    example.import_targets()
    garment = example.garment
    database = runtime.database_of(garment)
    deltas, weights = fidelity_ops.key_space(garment, database)
    expected = fidelity.auto_thresholds(database, deltas, weights)
    assert bpy.ops.kimono.auto_thresholds() == {"FINISHED"}
    for joint in garment.kimono.joints:
        assert joint.threshold == pytest.approx(expected[joint.name]["threshold"], rel=1e-6)
    scored = [c for c in expected.values() if c["error_mm"] is not None]
    assert scored and all(c["error_mm"] <= c["current_error_mm"] + 1e-9 for c in scored)
    assert runtime.database_of(garment).joints[0].threshold == garment.kimono.joints[0].threshold


def test_operator_refuses_a_garment_whose_keys_are_gone(example):
    example.import_targets()
    garment = example.garment
    garment.shape_key_remove(garment.data.shape_keys.key_blocks[1])
    before = [j.threshold for j in garment.kimono.joints]
    with pytest.raises(RuntimeError, match="shape keys missing"):
        bpy.ops.kimono.auto_thresholds()
    assert [j.threshold for j in garment.kimono.joints] == before


def test_cli_build_with_auto_thresholds(tmp_path):
    out = tmp_path / "kimono.blend"
    done = subprocess.run([sys.executable, CLI, "build", "--garment", "Kimono", "--manifest",
                           os.path.join(KIMONO, "manifest.json"), "--armature", os.path.join(KIMONO, "base.blend"),
                           "--out", str(out), "--auto-thresholds"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    line = next(l for l in done.stdout.splitlines() if l.startswith("automatic thresholds:"))
    assert "ShoulderLeft 0.024 -> " in line and "ElbowRight 0.056 -> " in line
    evaluated = subprocess.run([sys.executable, CLI, "evaluate", str(out), "--frames", "1:1"],
                               capture_output=True, text=True, timeout=120)
    assert evaluated.returncode == 0, evaluated.stderr
    first = next(l for l in evaluated.stdout.splitlines() if l.startswith("{"))
    joints = json.loads(first)["database"]["joints"]
    manifest = json.load(open(os.path.join(KIMONO, "manifest.json")))["joints"]
    assert all(joints[name]["threshold"] != pytest.approx(manifest[name]["threshold"]) for name in manifest)
