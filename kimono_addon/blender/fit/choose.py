"""Automatic thresholds and powers: per joint, the value that minimises the leave-one-out error
of its examples in key space (``kimono_addon.core.fidelity.auto_thresholds`` and
``auto_powers``); automatic regions, split anew where they overlap by the same leave-one-out
(``fidelity.auto_regions``). Read from and written to the garment."""
import numpy as np

from ...core import fidelity
from .. import garment as garment_model
from .. import scene_data


def key_space(garment, database):
    """Rest-space key offsets ``(K, V, 3)`` in database order and ``{joint: region weights}``."""
    keys = garment.data.shape_keys.key_blocks
    basis = scene_data.key_positions(keys[0])
    deltas = np.stack([scene_data.key_positions(keys[t.name]) - basis for t in database.targets])
    names = [j.region for j in database.joints]
    columns = scene_data.group_weights(garment, names)
    return deltas, {j.name: columns[:, i] for i, j in enumerate(database.joints)}


def choose_thresholds(garment, apply=True):
    """Pick every joint's threshold for ``garment`` (and set them when ``apply``): the
    ``fidelity.auto_thresholds`` result, per joint."""
    return _choose(garment, fidelity.auto_thresholds, "threshold", apply)


def choose_powers(garment, apply=True):
    """Pick every joint's power of mode ``fitted`` (and set them when ``apply``): the
    ``fidelity.auto_powers`` result, per joint. The mode itself is left as it is."""
    return _choose(garment, fidelity.auto_powers, "power", apply)


def choose_regions(garment, apply=True):
    """Split the joints' regions anew where they overlap (and write their vertex groups when
    ``apply``): the ``fidelity.auto_regions`` result, over the joints whose region group exists."""
    database = garment_model.database_with_keys(garment)
    deltas, weights = key_space(garment, database)
    with_groups = [j for j in database.joints if j.region and j.region in garment.vertex_groups]
    groups = [j.region for j in with_groups]
    shared = sorted({g for g in groups if groups.count(g) > 1})
    if shared:
        raise ValueError(f"joints share the region vertex group {', '.join(shared)}: give each joint its own")
    chosen = fidelity.auto_regions(database, deltas, {j.name: weights[j.name] for j in with_groups})
    if apply:
        for joint in with_groups:
            scene_data.set_group_weights(garment, joint.region, chosen["weights"][joint.name])
        garment.update_tag()
    return chosen


def _choose(garment, fit, key, apply):
    database = garment_model.database_with_keys(garment)
    deltas, weights = key_space(garment, database)
    chosen = fit(database, deltas, weights)
    if apply:
        for joint in garment_model.joints_of(garment):
            if joint.name in chosen:
                garment_model.tune_joint(garment, joint.name, key, chosen[joint.name][key])
    return chosen


def describe_regions(chosen):
    if chosen["error_mm"] is None:
        return "kept: no region vertex groups"
    return (f"{chosen['overlapping']} vertices in more than one region split anew "
            f"(leave-one-out {chosen['current_error_mm']:.2f} -> {chosen['error_mm']:.2f} mm)")


def describe(chosen):
    parts = []
    for name, c in chosen.items():
        key = "threshold" if "threshold" in c else "power"
        if c["error_mm"] is None:
            parts.append(f"{name} {c[key]:.4g} (kept: fewer than two examples or no region)")
        else:
            parts.append(f"{name} {c['current']:.4g} -> {c[key]:.4g} "
                         f"(leave-one-out {c['current_error_mm']:.2f} -> {c['error_mm']:.2f} mm)")
    return "; ".join(parts)
