"""How close the blended garment comes to ground-truth shapes, and thresholds chosen from it.

Pure numpy (no bpy): the automatic-fit operators (``kimono.auto_thresholds``, ``auto_powers``,
``auto_regions``) feed it arrays read from Blender; the lab's measurements (``kimono_lab``)
build on it.

Shapes are ``(V, 3)`` arrays in metres. Errors are per-vertex Euclidean distances; statistics
are reported in millimetres.
"""
from dataclasses import replace

import numpy as np

from .database import Database


def vertex_errors(predicted, truth):
    """Per-vertex distance between two ``(V, 3)`` shapes."""
    predicted = np.asarray(predicted, dtype=float)
    truth = np.asarray(truth, dtype=float)
    if predicted.shape != truth.shape or predicted.ndim != 2 or predicted.shape[1] != 3:
        raise ValueError(f"shapes differ or are not (V, 3): {predicted.shape} and {truth.shape}")
    return np.sqrt(np.sum((predicted - truth) ** 2, axis=1))


def error_stats(errors, mask=None, unit=1000.0):
    """Mean, 95th percentile and max of ``errors`` (metres) over ``mask``, times ``unit`` (mm)."""
    errors = np.asarray(errors, dtype=float)
    if mask is not None:
        errors = errors[np.asarray(mask, dtype=bool)]
    if errors.size == 0:
        return {"mean": float("nan"), "p95": float("nan"), "max": float("nan"), "count": 0}
    return {"mean": float(np.mean(errors) * unit), "p95": float(np.percentile(errors, 95) * unit),
            "max": float(np.max(errors) * unit), "count": int(errors.size)}


def blend(base, columns, ratios):
    """``base + sum_k ratios[k] * columns[k]``: a shape from per-target contributions.

    The garment's keys are relative and its skinning linear (linear-blend skinning after the
    keys), so at a fixed pose the evaluated garment is exactly this, with ``base`` the garment at
    the pose with every key at 0 and ``columns[k]`` the change key k at 1 makes there.
    """
    columns = np.asarray(columns, dtype=float)
    return np.asarray(base, dtype=float) + np.tensordot(np.asarray(ratios, dtype=float), columns, axes=1)


def with_thresholds(database, thresholds):
    """A copy of ``database`` with some joints' thresholds replaced (``{joint: threshold}``)."""
    joints = [replace(j, threshold=float(thresholds.get(j.name, j.threshold))) for j in database.joints]
    return Database(joints, database.targets, database.mode, database.fallback)


def ratios_without(database, held_out, rotations):
    """Ratios over every target (database order) from the database without target ``held_out``,
    whose ratio is 0: the leave-one-out prediction at ``rotations``."""
    keep = [i for i in range(len(database.targets)) if i != held_out]
    reduced = Database(database.joints, [database.targets[i] for i in keep], database.mode, database.fallback)
    result = np.zeros(len(database.targets))
    if keep:
        result[keep] = reduced.evaluate(rotations).ratios
    return result


def joint_loo_errors(database, joint, deltas, weights, without=None):
    """Leave-one-out in key space for one joint's examples.

    For each target k of ``joint``, at its own rotation, the database without k predicts the
    region's offset ``sum_m beta_m w d_m``; the truth is ``w d_k`` (``deltas``: ``(K, V, 3)``
    rest-space key offsets in database order; ``weights``: ``(V,)`` the joint's region). Returns
    ``{target name: mean vertex error over the region (metres)}``; a joint with one example has
    nothing to leave out and gives ``{}``. ``without(k, rotations)`` gives the ratios (database
    order) with target k held out, so ways of blending that are not a ``Database`` mode are
    scored the same way (default: ``ratios_without`` of ``database``).
    """
    if without is None:
        def without(k, rotations):
            return ratios_without(database, k, rotations)
    weights = np.asarray(weights, dtype=float)
    region = weights > 0
    indices = [i for i, t in enumerate(database.targets) if t.joint == joint]
    if len(indices) < 2 or not np.any(region):
        return {}
    indices = np.array(indices)
    # Only the joint's own targets' offsets (row a: target indices[a]); no other ever enters.
    scaled = (np.asarray(deltas)[indices[:, None], np.flatnonzero(region)[None, :]].astype(float, copy=False)
              * weights[region][None, :, None])
    rest = {j.name: (1.0, 0.0, 0.0, 0.0) for j in database.joints}
    result = {}
    for a, k in enumerate(indices.tolist()):
        rotations = dict(rest, **{joint: database.targets[k].rotation})
        beta = without(k, rotations)
        others = np.arange(len(indices)) != a
        predicted = np.tensordot(beta[indices[others]], scaled[others], axes=1)
        result[database.targets[k].name] = float(np.mean(vertex_errors(predicted, scaled[a])))
    return result


def example_differences(database, joint):
    """The pose differences between every two of ``joint``'s examples (each pair twice; empty
    below two examples): the spacing a joint's candidate thresholds or kernel widths follow."""
    from . import quaternion

    q = quaternion.as_unit(np.array([t.rotation for t in database.targets if t.joint == joint], dtype=float).reshape(-1, 4))
    if len(q) < 2:
        return np.zeros(0)
    settings = next(j for j in database.joints if j.name == joint)
    a, b = np.repeat(q, len(q), axis=0), np.tile(q, (len(q), 1))  # every ordered pair, as rows
    if settings.distance == "swing_twist":  # the joint's own measure
        d = quaternion.unit_swing_twist_distance(a, b, settings.twist_weight)
    else:
        d = quaternion.unit_pose_distance(a, b)
    return d.reshape(len(q), len(q))[~np.eye(len(q), dtype=bool)]


def candidate_thresholds(database, joint, count=48):
    """Thresholds worth trying for ``joint``: from half its closest examples' pose difference to
    twice its farthest, log-spaced, with the joint's current threshold among them."""
    current = next(j.threshold for j in database.joints if j.name == joint)
    off = example_differences(database, joint)
    if not off.size:
        return np.array([current])
    low, high = max(float(np.min(off)) * 0.5, 1e-9), max(float(np.max(off)) * 2.0, 1e-8)
    return np.unique(np.append(np.geomspace(low, high, count), current))


def auto_thresholds(database, deltas, region_weights, candidates=None):
    """Per joint, the threshold minimising the mean leave-one-out error of its examples.

    ``region_weights``: ``{joint: (V,) weights}``. ``candidates``: ``{joint: thresholds}``
    (default ``candidate_thresholds``). Returns ``{joint: {"threshold", "error_mm", "current",
    "current_error_mm"}}``; joints with fewer than two examples or no region keep their threshold
    (``error_mm`` is then None). Ties go to the smallest threshold.
    """
    def tried(joint):
        given = candidates.get(joint.name) if candidates else None
        return candidate_thresholds(database, joint.name) if given is None else given

    return _best_per_joint(database, deltas, region_weights, "threshold", tried,
                           lambda joint, value: with_thresholds(database, {joint: value}))


# Mode fitted's powers tried: 1/D^p with p from a quarter (nearly flat) to four (nearest-like).
POWERS = (0.25, 0.5, 1.0, 2.0, 4.0)
POWER_TIE = 1e-3  # relative: leave-one-out scores this close are the same for choosing a power


def auto_powers(database, deltas, region_weights, candidates=POWERS):
    """Per joint, mode ``fitted``'s power minimising the mean leave-one-out error of its
    examples: each is held out in turn and predicted from the others and the rest pose. The
    held-out examples are the garment's own targets, so this runs in Blender on any garment.
    Same return as ``auto_thresholds`` with ``"power"``. Powers within ``POWER_TIE`` of the best
    score tie, and a tie keeps the current power: with evenly spaced examples each held-out one
    sits midway between two others, where every power gives both a half, and the scores differ
    only by rounding."""
    fitted = Database(database.joints, database.targets, "fitted", database.fallback)

    def with_joint_power(joint, value):
        joints = [replace(j, power=float(value)) if j.name == joint else j for j in fitted.joints]
        return Database(joints, fitted.targets, "fitted", fitted.fallback)

    return _best_per_joint(fitted, deltas, region_weights, "power", lambda joint: candidates, with_joint_power,
                           tie=POWER_TIE, keep_current=True)


def _best_per_joint(database, deltas, region_weights, key, tried, variant, tie=1e-9, keep_current=False):
    """Per joint, the value of ``tried(joint)`` whose ``variant(joint name, value)`` database
    has the least mean leave-one-out error. Scores within ``tie`` (relative) of the best tie;
    a tie goes to the current value when ``keep_current`` and it is among them, else to the
    smallest value."""
    result = {}
    for joint in database.joints:
        current_value = getattr(joint, key)
        weights = region_weights.get(joint.name)
        current = joint_loo_errors(database, joint.name, deltas, weights) if weights is not None else {}
        if not current:
            result[joint.name] = {key: current_value, "error_mm": None, "current": current_value,
                                  "current_error_mm": None}
            continue
        scores = []
        for value in np.sort(np.asarray(tried(joint), dtype=float)):
            errors = joint_loo_errors(variant(joint.name, float(value)), joint.name, deltas, weights)
            scores.append((float(np.mean(list(errors.values()))), float(value)))
        current_error = float(np.mean(list(current.values())))
        best_error = min(e for e, _ in scores)
        tied = [(v, e) for e, v in scores if e <= best_error * (1 + tie)]
        if keep_current and current_error <= best_error * (1 + tie):
            best, best_error = current_value, current_error
        else:
            best, best_error = min(tied)
        result[joint.name] = {key: best, "error_mm": best_error * 1000.0, "current": current_value,
                              "current_error_mm": current_error * 1000.0}
    return result


def auto_regions(database, deltas, region_weights, keep_totals=True):
    """The regions split anew where they overlap: at each vertex in more than one region, the
    split of its weight between those joints that best predicts held-out examples.

    Each target in turn is left out and predicted at its own pose (its joint turned, the others
    at rest) from the others by every joint's keys, masked by the regions, over the whole
    garment; its own offset is the truth (key space: ``deltas`` ``(K, V, 3)`` rest-space key
    offsets in database order). ``region_weights``: ``{joint: (V,) weights}``; a joint left out
    has no region and its keys apply unmasked, as Blender applies a key without a vertex group.
    Where regions nest (an elbow's inside its shoulder's), splitting each vertex by the sum
    halves both joints' corrections; a shoulder turned alone moves the whole sleeve, and the
    held-out examples say how much of each joint's correction a vertex needs
    (``regions.best_split``). Each vertex keeps its total. Returns ``{"weights": {joint: (V,)},
    "error_mm", "current_error_mm", "overlapping"}``: the mean leave-one-out vertex error over
    the regions' vertices with the new regions and the current ones (None without regions),
    and how many vertices are in more than one region. Without ``keep_totals`` each joint's
    weight there is free in [0, 1] (``regions.best_split``'s what-if: regions that count a vertex
    more than once).
    """
    from .regions import best_split

    fitted = [j.name for j in database.joints if j.name in region_weights]
    deltas = np.asarray(deltas, dtype=float)
    weights = (np.stack([np.asarray(region_weights[name], dtype=float) for name in fitted], axis=1) if fitted
               else np.zeros((deltas.shape[1], 0)))
    count = weights.shape[0]
    gram, cross = np.zeros((count, len(fitted), len(fitted))), np.zeros((count, len(fitted)))
    for truth, predicted in _held_out_cases(database, deltas, fitted):
        gram += np.einsum("jvx,kvx->vjk", predicted, predicted)
        cross += np.einsum("jvx,vx->vj", predicted, truth)
    split = best_split(weights, gram, cross, keep_totals=keep_totals)
    # A second pass for the errors: the cases, (K, J, V, 3) together, need not be held at once.
    inside = weights.sum(axis=1) > 0
    after = before = None
    if np.any(inside) and database.targets:
        errors = np.array([[np.mean(vertex_errors(np.einsum("vj,jvx->vx", w, predicted)[inside], truth[inside]))
                            for w in (split, weights)] for truth, predicted in _held_out_cases(database, deltas, fitted)])
        after, before = (float(e) * 1000.0 for e in errors.mean(axis=0))

    return {"weights": {name: split[:, i] for i, name in enumerate(fitted)},
            "error_mm": after, "current_error_mm": before,
            "overlapping": int(np.count_nonzero((weights > 0).sum(axis=1) > 1))}


def _held_out_cases(database, deltas, fitted):
    """Per target: the truth (its offset, less what joints without a region add unmasked) and
    each fitted joint's prediction ``(J, V, 3)`` from the other targets, at the target's pose."""
    rest = {j.name: (1.0, 0.0, 0.0, 0.0) for j in database.joints}
    column = {name: i for i, name in enumerate(fitted)}
    for k, target in enumerate(database.targets):
        beta = ratios_without(database, k, dict(rest, **{target.joint: target.rotation}))
        predicted = np.zeros((len(fitted),) + deltas.shape[1:])
        truth = deltas[k].copy()
        for i, other in enumerate(database.targets):
            if beta[i] == 0.0:
                continue
            if other.joint in column:
                predicted[column[other.joint]] += beta[i] * deltas[i]
            else:
                truth -= beta[i] * deltas[i]
        yield truth, predicted








