"""The sample body holds up at every pose the assets use: the bound of ``kimono_lab.assets.check``
(no vertex of an arm deeper than 2 mm inside the rest of the body; no body edge within 20 cm of a
shoulder stretched past 1.5x, 99.9% of them at most 1.4x, against the T rest), at the examples
of manifest.json and of the reach database's plan, and at the validation poses of
validation.json and validation_real.json. Cloth simulated against a body that does not hold a
pose is torn by the body, not shaped by the pose.

Run with the bpy venv:  python -m pytest -q tests/assets/test_body_bound.py
"""
import json
import math
import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
from mathutils import Quaternion, Vector  # noqa: E402

from kimono_addon.blender import posing, scene_data  # noqa: E402
from kimono_lab.assets import body as bodylib  # noqa: E402
from kimono_lab.assets import check, inside, poses  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ASSETS = os.path.join(ROOT, "assets", "kimono")


@pytest.fixture(scope="module")
def scene():
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ASSETS, "base.blend"))
    yield bpy.data.objects["Body"], bpy.data.objects["Armature"]
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)


@pytest.fixture(scope="module")
def bound(scene):
    return check.BodyBound(*scene)


def _listed(name):
    with open(os.path.join(ASSETS, name)) as fh:
        document = json.load(fh)
    return [(p["name"], {b: d["quaternion"] for b, d in p["pose"].items()})
            for p in document.get("targets", document.get("poses", []))]


def _turned_down(arm, degrees):
    """The left upper arm swung ``degrees`` down from the T about the body's front-back axis."""
    return {"LeftArm": tuple(poses._local(arm, "LeftArm", Quaternion((0.0, 1.0, 0.0), math.radians(degrees))))}


def _evaluated(body):
    bpy.context.view_layer.update()
    return scene_data.vertex_positions(body.evaluated_get(bpy.context.evaluated_depsgraph_get()).data)


def test_the_body_is_smoothed_right_after_its_skinning(scene):
    body, arm = scene
    assert [m.type for m in body.modifiers] == ["ARMATURE", "CORRECTIVE_SMOOTH"]
    smooth = body.modifiers[bodylib.SMOOTH]
    for name, value in bodylib.SMOOTH_SETTINGS.items():
        assert getattr(smooth, name) == pytest.approx(value), name
    assert smooth.vertex_group == bodylib.SMOOTH and smooth.show_viewport and smooth.show_render
    weights = scene_data.group_weights(body, [bodylib.SMOOTH])[:, 0]
    expected = bodylib.smooth_weights(scene_data.vertex_positions(body.data), arm)
    np.testing.assert_allclose(weights, expected, atol=1e-6)
    assert 0.1 < np.mean(weights > 0) < 0.5  # the shoulders and elbows, not the whole body


def test_the_smoothed_body_at_rest_is_its_t_rest(scene):
    body, arm = scene
    with posing.rest_pose(arm):
        at_rest = _evaluated(body)
    assert np.abs(at_rest - scene_data.vertex_positions(body.data)).max() < check.REST_TOLERANCE


def test_the_body_holds_every_pose_the_assets_use(scene, bound):
    body, arm = scene
    every = (_listed("manifest.json") + _listed("validation.json") + _listed("validation_real.json")
             + [(t["name"], t["pose"]) for t in poses.reach_database(arm)])
    assert len(every) > 18 + 9 + 12 + 50
    broken = check.poses_the_body_breaks(body, arm, every, bound=bound)
    assert not broken, "\n".join(f"{name}: {why}" for name, why in broken)


def test_the_lowest_examples_are_as_low_as_the_body_holds_the_arm(scene, bound):
    # Real capture's arms hang near straight down: the examples there must be as near as the body
    # allows, and hanging straight down within 15 degrees of one of them.
    _, arm = scene
    shoulder = [t for t in poses.reach_database(arm) if t["joint"] == "ShoulderLeft"]
    downs = [math.degrees(math.acos(max(-1.0, min(1.0, -poses.arm_direction(arm, t["rotation"]).z)))) for t in shoulder]
    assert min(downs) == pytest.approx(poses.LOW_RING, abs=0.01) and poses.LOW_RING < 15.0
    lowest = sorted(downs)[:len(poses.LOW_EXAMPLES)]
    assert lowest == pytest.approx(sorted(down for down, _ in poses.LOW_EXAMPLES), abs=0.01)
    # Each lowest example is as low as the body holds the arm there: 5 degrees lower it does not.
    rest = (arm.data.bones["LeftArm"].matrix_local.to_3x3() @ Vector((0.0, 1.0, 0.0))).normalized()
    for down, azimuth in poses.LOW_EXAMPLES:
        s, a = math.radians(down - 5.0), math.radians(azimuth)
        lower = Vector((math.sin(s) * math.cos(a), -math.sin(s) * math.sin(a), -math.cos(s)))
        pose = {"LeftArm": tuple(poses._local(arm, "LeftArm", rest.rotation_difference(lower)))}
        assert check.bound_breaks(bound.measure(pose)), (down, azimuth)


def test_the_bound_sees_an_arm_in_the_body_and_an_overstretched_shoulder(scene, bound):
    body, arm = scene
    hanging = bound.measure(_turned_down(arm, 90.0))
    assert hanging["Left"]["depth"] > 0.02 and hanging["Left"]["inside"] > 100  # 37 mm in the torso
    assert hanging["Right"]["depth"] == 0.0
    assert any("left arm is" in line and "mm inside the body" in line for line in check.bound_breaks(hanging))
    smooth = body.modifiers[bodylib.SMOOTH]
    smooth.show_viewport = False
    try:  # the plain skinning stretches the shoulder's top at 60 degrees down (1.77x)
        plain = bound.measure(_turned_down(arm, 60.0))
    finally:
        smooth.show_viewport = True
    assert plain["Left"]["stretch"] > check.MAX_SHOULDER_STRETCH and plain["Left"]["depth"] <= check.MAX_ARM_DEPTH
    assert any("stretches" in line for line in check.bound_breaks(plain))
    smoothed = bound.measure(_turned_down(arm, 60.0))
    assert not check.bound_breaks(smoothed) and smoothed["Left"]["stretch"] < plain["Left"]["stretch"] - 0.2


def test_the_build_refuses_a_pose_the_body_does_not_hold(scene, capsys):
    from kimono_lab import build_assets

    _, arm = scene
    build_assets.refuse_broken([("Lowered", _turned_down(arm, 45.0))])  # held: nothing said
    assert capsys.readouterr().err == ""
    with pytest.raises(SystemExit) as stopped:
        build_assets.refuse_broken([("Lowered", _turned_down(arm, 45.0)), ("Hanging", _turned_down(arm, 90.0))])
    assert stopped.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "pose Hanging" in lines[0] and "mm inside the body" in lines[0]


def test_the_winding_numbers_are_exact_where_the_posed_body_overlaps_itself(scene):
    # The arm hanging down overlaps the torso: points there are inside two parts at once.
    from kimono_lab import winding

    body, arm = scene
    with posing.rest_pose(arm) as bones:
        bones["LeftArm"].rotation_quaternion = _turned_down(arm, 90.0)["LeftArm"]
        posed = _evaluated(body)
    mesh = body.data
    mesh.calc_loop_triangles()
    triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int64)
    mesh.loop_triangles.foreach_get("vertices", triangles)
    triangles = triangles.reshape(-1, 3)
    shoulder = np.array(arm.data.bones["LeftArm"].head_local)
    rng = np.random.default_rng(7)
    points = shoulder + rng.uniform((-0.08, -0.12, -0.45), (0.12, 0.12, 0.05), (150, 3))
    exact = winding.winding_numbers(points, posed, triangles)
    assert np.abs(exact - np.round(exact)).max() < 1e-6  # closed: whole numbers
    assert set(np.round(exact).astype(int)) >= {0, 1, 2}  # outside, inside, inside both arm and torso
    for direction in (None, (0.0, 0.0, 1.0), (0.3, -0.9, 0.1)):
        np.testing.assert_array_equal(inside.winding_numbers(points, posed, triangles, direction), np.round(exact))


def test_spread_frames_pass_over_the_poses_the_body_does_not_hold():
    angles = np.radians(np.arange(0.0, 180.0, 10.0))
    rotations = {"LeftArm": np.stack([np.cos(angles / 2), np.zeros_like(angles), np.sin(angles / 2),
                                      np.zeros_like(angles)], axis=1)}
    free = poses.spread_frames(rotations, 4)
    asked = []

    def holds(frame):
        asked.append(frame)
        return frame not in free[:2]

    held = poses.spread_frames(rotations, 4, holds)
    assert len(held) == 4 and not set(held) & set(free[:2])
    assert len(asked) == len(set(asked)) == 6  # each frame asked once, only those about to be picked
    assert poses.spread_frames(rotations, 4, lambda frame: False) == []


def test_the_reach_rules_follow_the_measurement():
    # Spot checks of what the bound measured (kimono_lab.assets.poses): hanging straight down, or
    # a little in towards the body, the arm is in the torso; out to the side, or well forward, clear.
    def direction(down_degrees, azimuth):
        s, a = math.radians(down_degrees), math.radians(azimuth)
        return Vector((math.sin(s) * math.cos(a), -math.sin(s) * math.sin(a), -math.cos(s)))

    assert not poses.arm_reaches(direction(0.0, 0.0))
    assert poses.arm_reaches(direction(10.0, 0.0)) and poses.arm_reaches(direction(10.0, 75.0))
    assert not poses.arm_reaches(direction(10.0, 180.0)) and not poses.arm_reaches(direction(10.0, 270.0))
    assert poses.arm_reaches(direction(90.0, 90.0))  # straight forward
    assert not poses.arm_reaches(direction(90.0, 135.0))  # across the chest
    assert not poses.elbow_reaches(150.0, 80.0) and poses.elbow_reaches(150.0, 120.0)
