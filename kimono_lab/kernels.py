"""Two measured alternatives to mode ``fitted``'s ratios: what-ifs, not modes of the add-on.

Pure numpy (no bpy): ``scripts/accuracy.py`` measures both against the cloth simulation, to
answer whether kernel regularisation and per-example scales are worth fitting.

* **RBF**: Gaussian radial basis interpolation per joint, ``phi(D) = exp(-D / width)`` on the
  pose difference, with the rest pose as example 0 whose shape is the base mesh (indicator
  target all zeros). Unlike Shepard weights the ratios may be negative or exceed 1, so a
  held-out example can be extrapolated rather than only averaged; ``regularisation`` (a ridge
  on the kernel matrix) trades exactness at the examples for smoothness.
* **scaled Shepard**: mode ``fitted`` with each example's pose difference multiplied by its own
  scale, so an example can reach farther (scale < 1) or less far (scale > 1) than its neighbours.

Both are fitted per joint by leave-one-out over the garment's own targets in key space
(``fidelity.joint_loo_errors``), as Automatic Powers is: no validation shape is seen.
"""
import numpy as np

from kimono_addon.core import fidelity, ratios
from kimono_addon.core.quaternion import IDENTITY, pose_distance

RBF_REGULARISATIONS = (0.0, 1e-4, 1e-3, 1e-2, 1e-1)
RBF_WIDTH_COUNT = 16
SCALES = (0.5, 0.71, 1.0, 1.41, 2.0)
SCALE_SWEEPS = 3
TIE = 1e-9  # relative: leave-one-out scores this close are the same


def _with_rest(examples):
    """The joint's examples ``(n, 4)`` with the rest pose in front, as example 0."""
    return np.vstack([IDENTITY, np.asarray(examples, dtype=float).reshape(-1, 4)])


def rbf_coefficients(examples, width, regularisation=0.0):
    """``A`` of ``(Phi + lambda I) A = Y``, ``(n + 1, n)``: ``Phi`` the kernel between the rest
    pose and the ``n`` examples, ``Y`` their indicator ratios (the rest row all zeros, since the
    rest shape is no key). Raises ``numpy.linalg.LinAlgError`` when ``Phi`` is singular
    (duplicate examples with no regularisation)."""
    points = _with_rest(examples)
    n = len(points) - 1
    phi = np.exp(-pose_distance(points[:, None, :], points[None, :, :]) / width)
    targets = np.vstack([np.zeros((1, n)), np.eye(n)])
    return np.linalg.solve(phi + regularisation * np.eye(n + 1), targets)


def rbf_ratios(pose, examples, width, regularisation=0.0):
    """One ratio per example at ``pose``: ``phi(D(pose, rest and examples)) @ A``. With no
    regularisation each example is exact at its own pose and the rest pose gives all zeros."""
    points = _with_rest(examples)
    phi = np.exp(-pose_distance(np.asarray(pose, dtype=float), points) / width)
    return phi @ rbf_coefficients(examples, width, regularisation)


def scaled_fitted_ratios(pose, examples, scales, threshold, power):
    """``ratios.fitted_ratios`` with example k's pose difference times ``scales[k]`` (the rest
    pose's unscaled): scales of 1 are mode ``fitted`` exactly."""
    pose = np.asarray(pose, dtype=float)
    distances = pose_distance(pose, np.asarray(examples, dtype=float).reshape(-1, 4)) * np.asarray(scales, dtype=float)
    return ratios.fitted_ratios(distances, pose_distance(pose, IDENTITY), threshold, power)


def _per_joint(database, rotations, joint_ratios, held_out, joints):
    """Ratios over every target (database order) from ``joint_ratios(joint, pose, examples,
    indices)`` per joint in ``joints``; target ``held_out`` is left out (ratio 0), and joints
    not in ``joints`` give 0."""
    result = np.zeros(len(database.targets))
    for joint in database.joints:
        if joint.name not in joints:
            continue
        indices = [i for i, t in enumerate(database.targets) if t.joint == joint.name and i != held_out]
        if indices:
            examples = np.array([database.targets[i].rotation for i in indices], dtype=float)
            result[indices] = joint_ratios(joint, rotations[joint.name], examples, indices)
    return result


def rbf_database_ratios(database, rotations, fits, held_out=None):
    """RBF ratios over every target of ``database`` at ``rotations`` (``{joint: wxyz}``).
    ``fits``: ``{joint: (width, regularisation)}``; joints not in it give 0."""
    def joint_ratios(joint, pose, examples, indices):
        return rbf_ratios(pose, examples, *fits[joint.name])

    return _per_joint(database, rotations, joint_ratios, held_out, fits)


def scaled_database_ratios(database, rotations, scales, power, held_out=None, joints=None):
    """Scaled Shepard ratios over every target of ``database``, each joint at its threshold and
    ``power``; ``scales``: one per target, in database order. Only ``joints`` (default all)."""
    scales = np.asarray(scales, dtype=float)

    def joint_ratios(joint, pose, examples, indices):
        return scaled_fitted_ratios(pose, examples, scales[indices], joint.threshold, power)

    return _per_joint(database, rotations, joint_ratios, held_out,
                      {j.name for j in database.joints} if joints is None else set(joints))


def _loo_error(database, joint, deltas, weights, without):
    """Mean leave-one-out error (metres) of ``joint`` with ratios from ``without``; inf where the
    ratios cannot be had (a singular kernel) or are not finite."""
    try:
        errors = fidelity.joint_loo_errors(database, joint, deltas, weights, without)
    except np.linalg.LinAlgError:
        return float("inf")
    mean = float(np.mean(list(errors.values())))
    return mean if np.isfinite(mean) else float("inf")


def _scored(region_weights, database, joint):
    """``joint``'s region weights when leave-one-out can score it (two examples, a region), else None."""
    weights = region_weights.get(joint.name)
    count = sum(t.joint == joint.name for t in database.targets)
    if weights is None or count < 2 or not np.any(np.asarray(weights) > 0):
        return None
    return weights


def rbf_widths(database, joint, count=RBF_WIDTH_COUNT):
    """Widths worth trying for ``joint``: log-spaced from half its closest distinct examples'
    pose difference (each kernel nearly alone) to 16 times its farthest (nearly flat, close to
    polynomial interpolation); the joint's threshold alone when it has no two distinct examples."""
    off = fidelity.example_differences(database, joint)
    off = off[off > 0]
    if not off.size:
        return np.array([next(j.threshold for j in database.joints if j.name == joint)], dtype=float)
    return np.geomspace(float(np.min(off)) * 0.5, float(np.max(off)) * 16.0, count)


def fit_rbf(database, deltas, region_weights, regularisations=RBF_REGULARISATIONS):
    """Per joint, the width (``rbf_widths``) and regularisation with the least mean
    leave-one-out error of its examples; ties go to the smaller width, then the smaller
    regularisation. Returns ``{joint: {"width", "regularisation", "error_mm"}}``; a joint
    leave-one-out cannot score gets its threshold as width, no regularisation, ``error_mm`` None."""
    result = {}
    for joint in database.joints:
        weights = _scored(region_weights, database, joint)
        if weights is None:
            result[joint.name] = {"width": float(joint.threshold), "regularisation": 0.0, "error_mm": None}
            continue
        scores = []
        for width in rbf_widths(database, joint.name):
            for regularisation in sorted(regularisations):
                fits = {joint.name: (float(width), float(regularisation))}
                error = _loo_error(database, joint.name, deltas, weights,
                                   lambda k, rotations, fits=fits: rbf_database_ratios(database, rotations, fits, k))
                scores.append((error, float(width), float(regularisation)))
        best = min(e for e, _, _ in scores)
        width, regularisation = min((w, r) for e, w, r in scores if e <= best * (1 + TIE))
        result[joint.name] = {"width": width, "regularisation": regularisation, "error_mm": best * 1000.0}
    return result


def fit_scales(database, deltas, region_weights, power, candidates=SCALES, sweeps=SCALE_SWEEPS):
    """Per-example scales of the scaled Shepard ratios at ``power``, by coordinate descent on
    each joint's mean leave-one-out error: from all 1, ``sweeps`` times over the examples, each
    takes the candidate with the least error, kept only if it lowers the error. Returns
    ``(scales, joints)``: one scale per target in database order, and ``{joint: {"error_mm",
    "start_error_mm"}}`` (both None where leave-one-out cannot score the joint)."""
    scales = np.ones(len(database.targets))
    joints = {}
    for joint in database.joints:
        weights = _scored(region_weights, database, joint)
        if weights is None:
            joints[joint.name] = {"error_mm": None, "start_error_mm": None}
            continue

        def score(trial, name=joint.name, weights=weights):
            return _loo_error(database, name, deltas, weights,
                              lambda k, rotations: scaled_database_ratios(database, rotations, trial, power, k, (name,)))

        start = current = score(scales)
        indices = [i for i, t in enumerate(database.targets) if t.joint == joint.name]
        for _ in range(sweeps):
            for k in indices:
                for value in candidates:
                    if value == scales[k]:
                        continue
                    trial = scales.copy()
                    trial[k] = value
                    error = score(trial)
                    if error < current * (1 - TIE):
                        scales, current = trial, error
        joints[joint.name] = {"error_mm": current * 1000.0, "start_error_mm": start * 1000.0}
    return scales, joints
