"""The one table of cases for the blend-ratio math (``tests/ratio_cases.json``): each row is a
database (mode, fallback, distance kind, joints, examples), one input pose and the distances and
ratios the readable reference (``core.quaternion``'s distances, ``core.ratios``'s ratios) gives for it.
The core (``tests/core/test_core_ratio_cases.py``: the reference, ``Database.evaluate`` and
``Database.ratios_small``), the drivers backend and the handler
(``tests/blender/test_ratio_cases_drivers.py``) and the JavaScript runtime
(``tests/web/runtime.test.mjs``) are all checked against it, so a new mode or edge case is one
more row here, regenerated deterministically with

    python -m kimono_lab.ratio_cases            # writes tests/ratio_cases.json

(``tests/lab/test_ratio_cases.py`` checks the committed table is current).

Every rotation, threshold and twist weight of the standard garment is a number single precision
holds exactly, so Blender's float properties and keyframes hold the very numbers of the table.
"""
import json
import math
import os

import numpy as np

from kimono_addon.core import gltf_schema, limits, ratios
from kimono_addon.core import quaternion as qn
from kimono_addon.core.database import DISTANCES, Database, Joint, Target

OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests", "ratio_cases.json")
NOTE = ("written by python -m kimono_lab.ratio_cases (add a case there); checked by tests/lab/test_ratio_cases.py, "
        "tests/core/test_core_ratio_cases.py, tests/blender/test_ratio_cases_drivers.py and tests/web/")
IDENTITY = (1.0, 0.0, 0.0, 0.0)


def _f32(values):
    """The values as single precision holds them (what a Blender float property keeps)."""
    return [float(np.float32(v)) for v in values]


def _turn(axis, radians):
    axis = np.array(axis, dtype=float)
    return _f32(qn.from_axis_angle(axis / np.linalg.norm(axis), radians))


def _joint(name, bone, threshold, power=2.0, twist_weight=0.25):
    return {"name": name, "bone": bone, "threshold": float(threshold), "power": float(power),
            "twist_weight": float(twist_weight)}


def _example(name, joint, rotation):
    return {"name": name, "joint": joint, "rotation": _f32(rotation)}


# The standard garment: two joints with examples (one of them a duplicate) and one without.
JOINTS = [_joint("ShoulderLeft", "LeftArm", 0.0625, power=0.5, twist_weight=0.25),
          _joint("ElbowLeft", "LeftForeArm", 0.078125, power=2.0, twist_weight=0.125),
          _joint("HandLeft", "LeftHand", 0.125, power=2.0, twist_weight=0.5)]  # drives no target
EXAMPLES = [
    _example("ShoulderLeft_s0", "ShoulderLeft", IDENTITY),
    _example("ShoulderLeft_down", "ShoulderLeft", _turn([0, 0, 1], 1.4)),
    _example("ShoulderLeft_forward", "ShoulderLeft", _turn([1, 0, 0], 1.2)),
    _example("ShoulderLeft_twisted", "ShoulderLeft", qn.multiply(_turn([0, 0, 1], 1.4), _turn([0, 1, 0], 0.8))),
    _example("ElbowLeft_45", "ElbowLeft", _turn([0, 0, 1], 0.8)),
    _example("ElbowLeft_90", "ElbowLeft", _turn([0, 0, 1], 1.57)),
    _example("ElbowLeft_90_again", "ElbowLeft", _turn([0, 0, 1], 1.57)),  # a duplicate
]
# Two half-angle-exact examples: from the rest pose, a half turn about Z is D = (pi/2)^2 in every
# implementation (its dot with the rest is exactly 0), so a threshold of that D holds the
# example exactly on it, and the paper's similar set D <= c must take it.
HALF_TURN = _example("Bone_half_turn", "Bone", (0.0, 0.0, 0.0, 1.0))
THIRD_TURN = _example("Bone_two_thirds", "Bone", _turn([0, 0, 1], 2.0 * math.pi / 3.0))


def schema_of(row):
    """The row's database in the glTF extras schema (``core.gltf_schema``), each example's morph
    target its index: what the JavaScript runtime reads."""
    return {"schema": gltf_schema.SCHEMA, "version": gltf_schema.VERSION, "mode": row["mode"],
            "fallback": row["fallback"], "rotation_order": "wxyz",
            "joints": [{"name": j["name"], "bone": j["bone"], "threshold": j["threshold"], "power": j["power"],
                        "distance": row["distance"], "twist_weight": j["twist_weight"]} for j in row["joints"]],
            "targets": [{"name": e["name"], "joint": e["joint"], "morph": k, "rotation": e["rotation"]}
                        for k, e in enumerate(row["examples"])]}


def database_of(row):
    """The row's ``core.database.Database``."""
    joints = [Joint(j["name"], j["bone"], j["threshold"], "", j["power"], row["distance"], j["twist_weight"])
              for j in row["joints"]]
    return Database(joints, [Target(e["name"], e["joint"], tuple(e["rotation"])) for e in row["examples"]],
                    row["mode"], row["fallback"])


def reference(row):
    """The row's distances and ratios by the readable reference: each example's distance by
    ``quaternion.unit_pose_distance`` or ``unit_swing_twist_distance``, each joint's ratios by
    ``ratios.blend_ratios`` (``fitted_ratios`` with the distance to the rest pose)."""
    examples = row["examples"]
    distances = [0.0] * len(examples)
    result = [0.0] * len(examples)
    for joint in row["joints"]:
        members = [k for k, e in enumerate(examples) if e["joint"] == joint["name"]]
        if not members:
            continue
        q = row["rotations"][joint["name"]]

        def distance(e, q=q, joint=joint):
            # The atan2 forms, exact near 0: swing_twist_distance's acos of a number near 1 is
            # off by up to 1e-8 in the angle there, enough to move a ratio by 1e-8 at an example.
            a, b = qn.as_unit(np.array([q], dtype=float)), qn.as_unit(np.array([e], dtype=float))
            if row["distance"] == "swing_twist":
                return float(qn.unit_swing_twist_distance(a, b, joint["twist_weight"])[0])
            return float(qn.unit_pose_distance(a, b)[0])

        d = np.array([distance(examples[k]["rotation"]) for k in members])
        if row["mode"] == "fitted":
            r = ratios.fitted_ratios(d, distance(IDENTITY), joint["threshold"], joint["power"])
        else:
            r = ratios.blend_ratios(d, joint["threshold"], row["mode"], row["fallback"])
        for k, dk, rk in zip(members, d, r):
            distances[k], result[k] = float(dk), float(rk)
    return distances, result


def _row(name, mode, fallback, distance, joints, examples, rotations):
    row = {"name": name, "mode": mode, "fallback": fallback, "distance": distance, "joints": joints,
           "examples": examples,
           "rotations": {j["name"]: _f32(rotations.get(j["name"], IDENTITY)) for j in joints}}
    row["distances"], row["ratios"] = reference(row)
    return row


def _standard_poses(rng, count):
    """(name, rotations) of the standard garment: the edge cases, then ``count`` at random."""
    by_name = {e["name"]: e for e in EXAMPLES}
    poses = [("at rest", {})]
    poses += [(f"at {e['name']} (exact)", {e["joint"]: e["rotation"]}) for e in EXAMPLES]
    poses += [("between ElbowLeft_45 and ElbowLeft_90", {"ElbowLeft": _turn([0, 0, 1], (0.8 + 1.57) / 2)}),
              ("a quarter of the way from ElbowLeft_45 to ElbowLeft_90",
               {"ElbowLeft": _turn([0, 0, 1], 0.8 + 0.25 * 0.77)}),
              ("near the duplicates ElbowLeft_90 and ElbowLeft_90_again", {"ElbowLeft": _turn([0, 0, 1], 1.5)}),
              ("past every threshold (the fallback)",
               {"ShoulderLeft": _turn([1, 1, 1], 2.5), "ElbowLeft": _turn([1, 0, 0], 2.0)}),
              ("-q of ShoulderLeft_down (the other cover)",
               {"ShoulderLeft": [-v for v in by_name["ShoulderLeft_down"]["rotation"]]}),
              ("-q of ElbowLeft_90 (the other cover)", {"ElbowLeft": [-v for v in by_name["ElbowLeft_90"]["rotation"]]}),
              ("1.75 x ShoulderLeft_forward (off unit length)",
               {"ShoulderLeft": [1.75 * v for v in by_name["ShoulderLeft_forward"]["rotation"]]}),
              ("0.001 x a pose near ElbowLeft_45 (off unit length)",
               {"ElbowLeft": [0.001 * v for v in _turn([0, 0.2, 1], 0.85)]}),
              ("1000 x a pose between the shoulder's examples (off unit length)",
               {"ShoulderLeft": [1000.0 * v for v in _turn([1, 0, 1], 0.7)]})]
    for i in range(count):
        shoulder = rng.normal(size=4) * rng.uniform(0.3, 2.0)
        elbow = rng.normal(size=4)
        poses.append((f"random {i + 1}", {"ShoulderLeft": shoulder, "ElbowLeft": elbow}))
        if i == 0:
            poses.append((f"random {i + 1}, -q (the other cover)", {"ShoulderLeft": -shoulder, "ElbowLeft": -elbow}))
    return poses


def rows(count=8, seed=7):
    """Every case, in a fixed order: per mode, fallback and distance kind, the standard garment's
    edge cases and ``count`` random poses, an example exactly at the threshold, and the largest
    threshold, power and twist weight the limits allow."""
    rng = np.random.default_rng(seed)
    out = []
    for mode in ratios.MODES:
        for fallback in ratios.FALLBACKS:
            for distance in DISTANCES:
                group = (mode, fallback, distance)
                for name, rotations in _standard_poses(rng, count):
                    out.append(_row(name, *group, JOINTS, EXAMPLES, rotations))
                    if name.startswith("past every threshold"):  # the name says what the row is
                        assert all(d > JOINTS[0 if k < 4 else 1]["threshold"] for k, d in enumerate(out[-1]["distances"]))
                # The threshold is the half turn's distance from rest, as the reference computes it.
                at = _row("", *group, [_joint("Bone", "Bone", 1.0)], [HALF_TURN, THIRD_TURN], {})["distances"][0]
                out.append(_row("an example exactly at the threshold (at rest, Bone_half_turn at D = threshold)",
                                *group, [_joint("Bone", "Bone", at)], [HALF_TURN, THIRD_TURN], {}))
                assert out[-1]["distances"][0] == out[-1]["joints"][0]["threshold"]
                widest = [_joint("ShoulderLeft", "LeftArm", limits.MAX_THRESHOLD, limits.POWER_RANGE[1],
                                 limits.TWIST_WEIGHT_RANGE[1])]
                shoulder = EXAMPLES[:4]
                for name, rotations in [("at rest", {}), ("at ShoulderLeft_down (exact)",
                                                          {"ShoulderLeft": shoulder[1]["rotation"]}),
                                        ("near ShoulderLeft_forward", {"ShoulderLeft": _turn([1, 0, 0.1], 1.1)}),
                                        ("a pose far from every example", {"ShoulderLeft": _turn([0, 1, 1], 2.9)})]:
                    out.append(_row(f"largest threshold, power and twist weight: {name}", *group, widest, shoulder,
                                    rotations))
    return out


def _dump(rows_):
    """JSON a person can read: one row a block, each joint, example and list on one line."""
    def line(value):
        return json.dumps(value, separators=(", ", ": "))

    blocks = []
    for row in rows_:
        parts = [f'  "name": {line(row["name"])}, "mode": {line(row["mode"])}, "fallback": {line(row["fallback"])}, '
                 f'"distance": {line(row["distance"])}',
                 '  "joints": [\n' + ",\n".join(f"    {line(j)}" for j in row["joints"]) + "]",
                 '  "examples": [\n' + ",\n".join(f"    {line(e)}" for e in row["examples"]) + "]",
                 '  "rotations": {\n' + ",\n".join(f"    {line(k)}: {line(v)}" for k, v in row["rotations"].items()) + "}",
                 f'  "distances": {line(row["distances"])}',
                 f'  "ratios": {line(row["ratios"])}']
        blocks.append(" {\n" + ",\n".join(parts) + "}")
    return '{"note": ' + line(NOTE) + ',\n"rows": [\n' + ",\n".join(blocks) + "]}\n"


def load(path=OUT):
    with open(path) as handle:
        return json.load(handle)["rows"]


def main():
    text = _dump(rows())
    temporary = OUT + ".tmp"
    with open(temporary, "w") as handle:
        handle.write(text)
    os.replace(temporary, OUT)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
