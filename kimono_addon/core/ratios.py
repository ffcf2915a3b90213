"""Blend ratios of one joint's examples from their pose differences ``D`` to the input pose.

``paper`` is the published method; ``smooth`` is its continuous variant; ``fitted`` is the
shape-aware one (``smooth`` with the rest pose as an example and a fitted power). All return one
ratio per example, non-negative, summing to 1 whenever any example is used (``smooth`` with
fallback ``rest`` and ``fitted`` sum to less where the rest shape takes a share).
"""
import numpy as np

MODES = ("paper", "smooth", "fitted")
FALLBACKS = ("nearest", "rest")


def _fallback(distances, fallback):
    """No example within the threshold: the nearest gets 1 (``nearest``), or all stay 0 (``rest``)."""
    ratios = np.zeros_like(distances)
    if fallback == "nearest" and distances.size:
        ratios[np.argmin(distances)] = 1.0
    elif fallback not in FALLBACKS:
        raise ValueError(f"fallback {fallback!r} is not one of {FALLBACKS}")
    return ratios


def paper_ratios(distances, threshold, fallback="nearest"):
    """The published ratios: over the similar set ``D_k <= c``,

    ``beta_k = (S - D_k) / sum_m (S - D_m)`` with ``S = sum_m D_m``; 1 if only one is similar;
    ``1/n`` each when ``S = 0`` (duplicates at the input pose); 0 outside the similar set.
    """
    distances = np.asarray(distances, dtype=float)
    similar = distances <= threshold
    n = int(np.count_nonzero(similar))
    if n == 0:
        return _fallback(distances, fallback)
    ratios = np.zeros_like(distances)
    if n == 1:
        ratios[similar] = 1.0
        return ratios
    total = float(np.sum(distances[similar]))
    if total <= 0.0:
        ratios[similar] = 1.0 / n
        return ratios
    ratios[similar] = (total - distances[similar]) / ((n - 1) * total)
    return ratios


def reach(nearest, threshold):
    """How far ``smooth`` looks: the threshold, or twice the nearest example's difference when
    that is farther. Some example is always within reach, so no fallback is ever needed."""
    return max(threshold, 2.0 * nearest)


def rest_fade(nearest, threshold):
    """``smooth`` with fallback ``rest``: the share the examples keep, 1 while the nearest is
    within the threshold, falling linearly to 0 at twice it (the rest shape takes the rest)."""
    return min(max(2.0 - nearest / threshold, 0.0), 1.0)


def smooth_ratios(distances, threshold, fallback="nearest"):
    """Normalised Shepard weights ``w_k = ((C - D_k)_+ / (C * D_k))^2`` over the examples
    within ``C = reach(D_min, c)``.

    ``w`` falls to 0 at ``C``, so examples enter and leave without a jump, and grows without
    bound as ``D_k -> 0``, so an example has ratio exactly 1 at its own pose (examples sitting
    exactly at the input pose share the ratio equally). ``C`` follows the nearest example once
    it is farther than half the threshold, so beyond the examples the nearest ones cross-fade
    instead of switching: the ratios are continuous in the pose everywhere. Within half the
    threshold of an example this is the plain Shepard blend over the similar set ``D <= c``.
    Fallback ``rest`` scales the ratios by ``rest_fade``.
    """
    distances = np.asarray(distances, dtype=float)
    if fallback not in FALLBACKS:
        raise ValueError(f"fallback {fallback!r} is not one of {FALLBACKS}")
    if not distances.size:
        return np.zeros_like(distances)
    ratios = _shepard(distances, threshold, 2.0)
    if fallback == "rest":
        ratios = ratios * rest_fade(float(np.min(distances)), threshold)
    return ratios


def fitted_ratios(distances, rest_distance, threshold, power=2.0):
    """``smooth`` with the joint's rest pose as one more example, whose shape is the garment
    without keys, and Shepard weights of power ``power``:
    ``w_k = ((C - D_k)_+ / (C * D_k))^power`` over the examples and the rest pose within
    ``C = reach(min D, c)``, normalised over both; the rest pose's share goes to no key. So the
    rest pose is exact (all ratios 0), each example is exact at its own pose, and the ratios are
    continuous in the pose everywhere. ``rest_distance``: the pose difference to the rest pose.
    The power (2 is ``smooth``'s) is what ``make accuracy`` (``kimono_lab.accuracy``) fits to shape error."""
    every = np.append(np.asarray(distances, dtype=float), float(rest_distance))
    return _shepard(every, threshold, power)[:-1]


def _shepard(distances, threshold, power):
    """Normalised weights ``((C - D)_+ / (C * D))^power`` over the entries within
    ``C = reach(D_min, c)``; entries at ``D = 0`` share everything equally."""
    ratios = np.zeros_like(distances)
    nearest = float(np.min(distances))
    limit = reach(nearest, threshold)
    similar = distances <= limit
    exact = similar & (distances <= 0.0)
    if np.any(exact):
        ratios[exact] = 1.0 / np.count_nonzero(exact)
        return ratios
    # Scaled by (D_min / (C - D_min))^power, which the normalisation cancels, so that neither tiny
    # distances nor a large reach and power can overflow to inf (and inf / inf to NaN): the
    # nearest entry's scaled weight is exactly 1 and every other one is at most 1.
    scale = nearest / (limit - nearest)
    weights = np.where(similar, (np.maximum(limit - distances, 0.0) * (scale / np.where(similar, distances, 1.0))) ** power,
                       0.0)
    total = float(np.sum(weights))
    if total > 0.0:
        return weights / total
    ratios[similar] = 1.0 / np.count_nonzero(similar)  # underflow only: the nearest has (C - D_min)^power > 0
    return ratios


def blend_ratios(distances, threshold, mode="paper", fallback="nearest"):
    if mode == "paper":
        return paper_ratios(distances, threshold, fallback)
    if mode == "smooth":
        return smooth_ratios(distances, threshold, fallback)
    if mode == "fitted":
        raise ValueError("mode 'fitted' needs the rest pose's difference too: use fitted_ratios")
    raise ValueError(f"mode {mode!r} is not one of {MODES}")
