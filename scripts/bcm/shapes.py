"""Convex particle shapes, as vertex lists centred on the origin."""
import math

import numpy as np

from . import checks

GOLDEN = (1 + math.sqrt(5)) / 2


def icosahedron(diameter):
    """Regular icosahedron whose circumscribed sphere has the given diameter (12 vertices)."""
    diameter = checks.positive("diameter", diameter)
    base = []
    for a in (-1, 1):
        for b in (-GOLDEN, GOLDEN):
            base += [(0, a, b), (a, b, 0), (b, 0, a)]
    v = np.array(base, dtype=float)
    return v * (0.5 * diameter / np.linalg.norm(v[0]))


def sphere(diameter, subdivisions=3):
    """Convex polyhedron inscribed in the sphere of the given diameter: an icosahedron whose faces are
    split `subdivisions` times (3 gives 642 vertices), vertices pushed onto the sphere."""
    diameter = checks.positive("diameter", diameter)
    subdivisions = checks.integer("subdivisions", subdivisions, 0, 6)
    v = icosahedron(2.0)
    v /= np.linalg.norm(v, axis=1)[:, None]
    verts = [tuple(p) for p in v]
    # faces of the icosahedron: triples of mutually adjacent vertices (edge length is the minimum distance)
    d = np.linalg.norm(v[:, None, :] - v[None, :, :], axis=2)
    edge = d[d > 0].min()
    adj = np.abs(d - edge) < 1e-9
    faces = [(i, j, k) for i in range(12) for j in range(i + 1, 12) for k in range(j + 1, 12) if adj[i, j] and adj[j, k] and adj[i, k]]
    for _ in range(subdivisions):
        new_faces = []
        cache = {}

        def midpoint(i, j):
            key = (min(i, j), max(i, j))
            if key not in cache:
                m = (np.array(verts[i]) + np.array(verts[j])) / 2
                m /= np.linalg.norm(m)
                cache[key] = len(verts)
                verts.append(tuple(m))
            return cache[key]

        for i, j, k in faces:
            a, b, c = midpoint(i, j), midpoint(j, k), midpoint(k, i)
            new_faces += [(i, a, c), (a, j, b), (c, b, k), (a, b, c)]
        faces = new_faces
    return np.array(verts) * (diameter / 2)


def circumscribed_diameter(points):
    """Twice the largest distance from the vertex centroid to a vertex."""
    p = np.asarray(points, dtype=float)
    return 2 * np.linalg.norm(p - p.mean(axis=0), axis=1).max()


NAMED = {"icosahedron": icosahedron, "sphere": sphere}


def hull_points(shape, diameter):
    """Vertices (centred on their centroid) of a named shape or of a user's point list.

    A named shape is scaled to `diameter`; a point list is used as given when `diameter` is None and
    scaled to that circumscribed diameter otherwise."""
    if isinstance(shape, str):
        if shape not in NAMED:
            raise ValueError("shape = %r is invalid: must be one of %s, or a list of points" % (shape, ", ".join(sorted(NAMED))))
        return NAMED[shape](1e-3 if diameter is None else diameter)
    pts = np.array(checks.points("shape", shape, min_count=4))
    from ._native import native
    try:  # the same convexity and flatness checks as for user cells
        native.shared_faces([pts.tolist()], 1e-9 * float(np.ptp(pts, axis=0).max() or 1.0))
    except ValueError as exc:
        raise ValueError("shape: the points must be the vertices of a convex body: %s" % str(exc).replace("cell 0", "the hull")) from None
    pts -= pts.mean(axis=0)
    if diameter is not None:
        diameter = checks.positive("diameter", diameter)
        size = circumscribed_diameter(pts)
        if size == 0:
            raise ValueError("shape: all points coincide")
        pts *= diameter / size
    return pts


def landing_direction(points, feature):
    """Unit vector from the centre of the convex hull of `points` towards one of its vertices
    ('vertex'), edge midpoints ('edge') or face centroids ('face'): turning it to -z makes the particle
    land on that feature. The first such feature in a fixed order, so the result is reproducible."""
    p = np.asarray(points, dtype=float)
    c = p.mean(axis=0)
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    edge = d[d > 0].min()
    adj = np.abs(d - edge) < 1e-6 * edge
    n = len(p)
    if feature == "vertex":
        target = p[0]
    elif feature == "edge":
        j = next(j for j in range(1, n) if adj[0, j])
        target = (p[0] + p[j]) / 2
    elif feature == "face":
        j = next(j for j in range(1, n) if adj[0, j])
        k = next(k for k in range(j + 1, n) if adj[0, k] and adj[j, k])
        target = (p[0] + p[j] + p[k]) / 3
    else:
        raise ValueError("feature = %r is invalid: must be 'vertex', 'edge' or 'face'" % (feature,))
    v = target - c
    return v / np.linalg.norm(v)
