"""Generalised winding numbers: how many times a closed triangle mesh wraps around a point.

A posed body is closed but not clean: a bent elbow folds its skin into itself, a hand pushed
into the belly overlaps the torso. There, "the side of the nearest surface" is wrong either
way (a triangle's normal or the pseudonormal of the nearest edge); the winding number is not:
about 0 outside, 1 inside, 2 where two body parts overlap (Jacobson et al., "Robust
Inside-Outside Segmentation using Generalized Winding Numbers", 2013).

Exact and ``O(points x triangles)``: the reference for the ray-crossing count the analysis
scripts use on the full body (``scripts/fidelity_motion.py``), and for tests.
"""
import numpy as np


def winding_numbers(points, vertices, triangles, chunk=64):
    """The winding number of the mesh ``vertices (V, 3)``, ``triangles (T, 3)`` at each point
    ``(N, 3)``: the triangles' solid angles seen from the point, over 4 pi."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    vertices = np.asarray(vertices, dtype=float)
    corners = [vertices[np.asarray(triangles)[:, i]] for i in range(3)]
    out = np.empty(len(points))
    for start in range(0, len(points), chunk):
        p = points[start:start + chunk, None, :]
        a, b, c = (corner[None] - p for corner in corners)
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        # Van Oosterom and Strackee's solid angle of a triangle, halved: atan2 of these.
        det = np.einsum("pij,pij->pi", a, np.cross(b, c))
        dot = lambda x, y: np.einsum("pij,pij->pi", x, y)  # noqa: E731
        den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb
        out[start:start + chunk] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return out
