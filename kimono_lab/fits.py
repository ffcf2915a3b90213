"""What-ifs and statistics the measurements use, beside the add-on's own fits
(``kimono_addon.core.fidelity``): pooled error statistics, the garment with its nearest example
only, with rest-pose examples, with one Shepard power for every joint, and powers fitted to
ground-truth shapes. Pure numpy."""
from dataclasses import replace

import numpy as np

from kimono_addon.core.database import Database, Target
from kimono_addon.core.fidelity import blend, error_stats, vertex_errors, with_thresholds

# A threshold no pose difference is below (but 0): with it every joint falls back to its nearest
# example, the "nearest target only" way of shaping the garment.
NEAREST_ONLY = 1e-12


def pooled_stats(error_list, mask=None, unit=1000.0):
    """``error_stats`` over several poses' errors pooled together (every vertex of every pose)."""
    if not error_list:
        return error_stats(np.zeros(0))
    if mask is not None:
        error_list = [np.asarray(e)[np.asarray(mask, dtype=bool)] for e in error_list]
    return error_stats(np.concatenate([np.asarray(e, dtype=float) for e in error_list]), unit=unit)


def nearest_only(database):
    """``database`` with every joint falling back to its nearest example: one target per joint."""
    return with_thresholds(database, {j.name: NEAREST_ONLY for j in database.joints})


def with_swing_twist(database, weight):
    """``database`` with every joint's distance ``swing_twist`` at twist weight ``weight``."""
    joints = [replace(j, distance="swing_twist", twist_weight=float(weight)) for j in database.joints]
    return Database(joints, database.targets, database.mode, database.fallback)


def with_rest_examples(database):
    """``database`` plus, per joint with examples, a rest-pose example (identity rotation), the
    0th example the garment's own base shape is: targets ``K..`` are these, with no shape. Use
    ``ratios[:K]`` of its evaluation; the rest examples' share goes to the base shape."""
    used = [j.name for j in database.joints if any(t.joint == j.name for t in database.targets)]
    extra = [Target(f"__rest_{name}", name, (1.0, 0.0, 0.0, 0.0)) for name in used]
    return Database(database.joints, tuple(database.targets) + tuple(extra), database.mode, database.fallback)


def with_power(database, power):
    """``database`` in mode ``fitted`` with every joint's Shepard power set to ``power``."""
    joints = [replace(j, power=float(power)) for j in database.joints]
    return Database(joints, database.targets, "fitted", database.fallback)


def combine_powers(ratios_by_power, joint_of, powers):
    """One ratio vector from per-power ones: each target's ratio at its joint's power.
    (Mode ``fitted``'s ratios of a joint depend on that joint's power alone.)"""
    joint_of = np.asarray(joint_of)
    result = np.zeros(len(joint_of))
    for joint, power in powers.items():
        mask = joint_of == joint
        result[mask] = np.asarray(ratios_by_power[power])[mask]
    return result


def fit_powers(cases, joint_of, candidates, mask=None, sweeps=2):
    """Per joint the power of mode ``fitted`` with the least mean vertex error over ``cases``.

    ``cases``: (base, columns, truth, ratios_by_power) per pose, ``ratios_by_power[p]`` the
    ratios with every joint at power ``p``; ``mask``: the vertices scored (all when None).
    Coordinate descent from the best single power, joint by joint, ``sweeps`` times; a tie keeps
    the power already chosen. Returns ``{joint: power}``."""
    joints = list(dict.fromkeys(joint_of))

    def score(powers):
        errors = []
        for base, columns, truth, by_power in cases:
            e = vertex_errors(blend(base, columns, combine_powers(by_power, joint_of, powers)), truth)
            errors.append(np.mean(e if mask is None else e[mask]))
        return float(np.mean(errors))

    best = min(candidates, key=lambda p: score({j: p for j in joints}))
    powers = {j: best for j in joints}
    for _ in range(sweeps):
        for joint in joints:
            current = score(powers)
            for p in candidates:
                trial = score(dict(powers, **{joint: p}))
                if trial < current:
                    powers, current = dict(powers, **{joint: p}), trial
    return powers
