"""Every row of the one table of ratio cases (tests/ratio_cases.json, written by
``python -m kimono_lab.ratio_cases``): the readable reference (``quaternion``'s distances,
``ratios``), ``Database.evaluate`` (numpy) and ``Database.ratios_small`` (plain Python) give
its distances and ratios."""
import json
import os

import numpy as np
import pytest

from kimono_addon.core import quaternion as qn
from kimono_addon.core import ratios
from kimono_addon.core.database import Database, Joint, Target

TABLE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "ratio_cases.json")
with open(TABLE) as _handle:
    ROWS = json.load(_handle)["rows"]
TOLERANCE = 1e-12


def _id(row):
    return f"{row['mode']}/{row['fallback']}/{row['distance']}: {row['name']}"


def _database(row):
    joints = [Joint(j["name"], j["bone"], j["threshold"], "", j["power"], row["distance"], j["twist_weight"])
              for j in row["joints"]]
    targets = [Target(e["name"], e["joint"], tuple(e["rotation"])) for e in row["examples"]]
    return Database(joints, targets, row["mode"], row["fallback"])


def _distance(row, joint, a, b):
    # The atan2 forms (exact near 0, as the table's), not swing_twist_distance's acos.
    a, b = qn.as_unit(np.array([a], dtype=float)), qn.as_unit(np.array([b], dtype=float))
    if row["distance"] == "swing_twist":
        return qn.unit_swing_twist_distance(a, b, joint["twist_weight"])[0]
    return qn.unit_pose_distance(a, b)[0]


def test_the_table_has_every_mode_fallback_and_distance():
    groups = {(r["mode"], r["fallback"], r["distance"]) for r in ROWS}
    assert groups == {(m, f, d) for m in ratios.MODES for f in ratios.FALLBACKS for d in ("rotation", "swing_twist")}
    assert len({_id(r) for r in ROWS}) == len(ROWS), "two rows of one name"


@pytest.mark.parametrize("row", ROWS, ids=_id)
def test_reference_gives_the_table(row):
    examples = row["examples"]
    for joint in row["joints"]:
        members = [k for k, e in enumerate(examples) if e["joint"] == joint["name"]]
        if not members:
            continue
        q = row["rotations"][joint["name"]]
        d = np.array([_distance(row, joint, q, examples[k]["rotation"]) for k in members])
        if row["mode"] == "fitted":
            r = ratios.fitted_ratios(d, _distance(row, joint, q, (1.0, 0.0, 0.0, 0.0)), joint["threshold"], joint["power"])
        else:
            r = ratios.blend_ratios(d, joint["threshold"], row["mode"], row["fallback"])
        np.testing.assert_allclose(d, [row["distances"][k] for k in members], rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(r, [row["ratios"][k] for k in members], rtol=0, atol=TOLERANCE)


@pytest.mark.parametrize("row", ROWS, ids=_id)
def test_database_gives_the_table(row):
    database = _database(row)
    evaluation = database.evaluate(row["rotations"])
    np.testing.assert_allclose(evaluation.distances, row["distances"], rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(evaluation.ratios, row["ratios"], rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(database.ratios_small(row["rotations"]), row["ratios"], rtol=0, atol=TOLERANCE)
