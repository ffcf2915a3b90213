"""Blend ratios of one joint's examples from their pose differences ``D`` to the input pose.

``paper`` is the published method; ``smooth`` is its continuous variant. Both return one ratio
per example, non-negative, summing to 1 whenever any example is used.
"""
import numpy as np

MODES = ("paper", "smooth")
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


def smooth_ratios(distances, threshold, fallback="nearest"):
    """Normalised Shepard weights ``w_k = ((c - D_k)_+ / (c * D_k))^2``.

    ``w`` falls to 0 at the threshold, so examples enter and leave without a jump, and grows
    without bound as ``D_k -> 0``, so an example has ratio exactly 1 at its own pose (examples
    sitting exactly at the input pose share the ratio equally).
    """
    distances = np.asarray(distances, dtype=float)
    similar = distances <= threshold
    if not np.any(similar):
        return _fallback(distances, fallback)
    ratios = np.zeros_like(distances)
    exact = similar & (distances <= 0.0)
    if np.any(exact):
        ratios[exact] = 1.0 / np.count_nonzero(exact)
        return ratios
    # Scaled by (c * D_min)^2, which the normalisation cancels, so that tiny distances cannot
    # overflow to inf (and inf / inf to NaN): every scaled weight is at most c^2.
    nearest = float(np.min(distances[similar]))
    weights = np.where(similar, (np.maximum(threshold - distances, 0.0) * (nearest / np.where(similar, distances, 1.0))) ** 2, 0.0)
    total = float(np.sum(weights))
    if total <= 0.0:
        # Every similar example sits exactly on the threshold: treat them alike.
        ratios[similar] = 1.0 / np.count_nonzero(similar)
        return ratios
    return weights / total


def blend_ratios(distances, threshold, mode="paper", fallback="nearest"):
    if mode == "paper":
        return paper_ratios(distances, threshold, fallback)
    if mode == "smooth":
        return smooth_ratios(distances, threshold, fallback)
    raise ValueError(f"mode {mode!r} is not one of {MODES}")
