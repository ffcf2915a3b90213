"""Small closed triangle meshes for the inside/outside tests (core and Blender)."""
import numpy as np


def box(centre=(0.0, 0.0, 0.0), size=(1.0, 1.0, 1.0)):
    """A closed box, outward-facing triangles."""
    h = np.asarray(size) / 2
    v = np.array([[x, y, z] for x in (-h[0], h[0]) for y in (-h[1], h[1]) for z in (-h[2], h[2])]) + centre
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return v, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])


def joined(*meshes):
    """One mesh of several closed parts, which may overlap like a hand pushed into a belly."""
    vertices, triangles, offset = [], [], 0
    for v, t in meshes:
        vertices.append(v)
        triangles.append(t + offset)
        offset += len(v)
    return np.vstack(vertices), np.vstack(triangles)


def wedge(tip=(0.1, 0.0, 0.0), length=0.1, thickness=0.01, width=0.1):
    """A closed triangular prism whose rim at ``tip`` is a 6 degree edge, like a fingertip."""
    h, w = thickness / 2, width / 2
    v = np.array([[-length, -w, -h], [-length, -w, h], [0.0, -w, 0.0],
                  [-length, w, -h], [-length, w, h], [0.0, w, 0.0]]) + tip
    tris = [(0, 2, 1), (3, 4, 5), (0, 1, 4), (0, 4, 3), (1, 2, 5), (1, 5, 4), (0, 3, 5), (0, 5, 2)]
    return v, np.array(tris)
