"""Fixtures for the JavaScript runtime's tests (tests/web/): databases in the glTF extras schema
and, for rotations drawn at random (and each example's own, scaled off unit length), the
distances and ratios the Python core computes. Deterministic:

    python -m kimono_lab.web_fixtures            # writes tests/web/fixtures.json
"""
import json
import os

import numpy as np

from kimono_addon.core import gltf_schema, ratios
from kimono_addon.core import quaternion as qn
from kimono_addon.core.database import Database, Joint, Target

OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests", "web", "fixtures.json")


def _turn(axis, radians):
    return tuple(float(v) for v in qn.from_axis_angle(np.array(axis, dtype=float), radians))


TARGETS = [
    Target("ShoulderLeft_s0", "ShoulderLeft", (1.0, 0.0, 0.0, 0.0)),
    Target("ShoulderLeft_down", "ShoulderLeft", _turn([0, 0, 1], 1.4)),
    Target("ShoulderLeft_forward", "ShoulderLeft", _turn([1, 0, 0], 1.2)),
    Target("ShoulderLeft_twisted", "ShoulderLeft", tuple(qn.multiply(_turn([0, 0, 1], 1.4), _turn([0, 1, 0], 0.8)))),
    Target("ElbowLeft_45", "ElbowLeft", _turn([0, 0, 1], 0.8)),
    Target("ElbowLeft_90", "ElbowLeft", _turn([0, 0, 1], 1.57)),
    Target("ElbowLeft_90_again", "ElbowLeft", _turn([0, 0, 1], 1.57)),  # a duplicate
]


def cases(count=40, seed=7):
    rng = np.random.default_rng(seed)
    out = []
    for mode in ratios.MODES:
        for fallback in ratios.FALLBACKS:
            for distance in ("rotation", "swing_twist"):
                joints = [Joint("ShoulderLeft", "LeftArm", 0.05, power=0.5, distance=distance, twist_weight=0.2),
                          Joint("ElbowLeft", "LeftForeArm", 0.08, power=2.0, distance=distance, twist_weight=0.2),
                          Joint("HandLeft", "LeftHand", 0.1)]  # drives no target
                database = Database(joints, TARGETS, mode, fallback)
                schema = gltf_schema.database_extras(database, {t.name: i for i, t in enumerate(TARGETS)})
                frames = []
                poses = [{"ShoulderLeft": rng.normal(size=4) * rng.uniform(0.3, 2.0), "ElbowLeft": rng.normal(size=4)}
                         for _ in range(count)]
                poses += [{t.joint: np.array(t.rotation) * 1.7} for t in TARGETS]  # at each example, off unit length
                poses += [{"ShoulderLeft": -np.array(TARGETS[1].rotation)}]  # the other cover
                for pose in poses:
                    rotations = {j.name: [float(v) for v in pose.get(j.name, (1.0, 0.0, 0.0, 0.0))] for j in joints}
                    evaluation = database.evaluate(rotations)
                    frames.append({"rotations": rotations, "distances": evaluation.distances.tolist(),
                                   "ratios": evaluation.ratios.tolist()})
                out.append({"mode": mode, "fallback": fallback, "distance": distance, "schema": schema, "frames": frames})
    return out


def main():
    with open(OUT, "w") as handle:
        json.dump({"note": "written by python -m kimono_lab.web_fixtures; checked by tests/lab/test_web_fixtures.py",
                   "cases": cases()}, handle, indent=None, separators=(",", ":"))
        handle.write("\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
