"""Triangle meshes of coal collision/visual geometries (pure numpy, in the geometry's own frame).

:func:`geometry_triangles` reads meshes and convex hulls as they are and triangulates the
primitive shapes (boxes, spheres, ellipsoids, cylinders, cones, capsules) as surfaces of
revolution about their z axis, so the viewer can draw (and cut) every one as a mesh.
"""

from __future__ import annotations

import numpy as np

#: points around the axis of a triangulated cylinder, cone or capsule
N_AROUND = 32


def _rings(radius_of, z_of, n_around):
    """Vertices and faces of a surface of revolution about z through ``len(z_of)`` rings."""
    a = 2 * np.pi * np.arange(n_around) / n_around
    V = np.concatenate(
        [
            np.column_stack([r * np.cos(a), r * np.sin(a), np.full(n_around, z)])
            for r, z in zip(radius_of, z_of)
        ]
    )
    F = []
    for i in range(len(z_of) - 1):
        for j in range(n_around):
            a0, a1 = i * n_around + j, i * n_around + (j + 1) % n_around
            F += [(a0, a1, a1 + n_around), (a0, a1 + n_around, a0 + n_around)]
    return V, np.array(F, int)


def _capped(V, F, n_around, z_bottom, z_top):
    """Close a surface of revolution: fans from its first and last rings to apexes on the axis."""
    n = len(V)
    bottom, top = n, n + 1
    fans = [(bottom, (j + 1) % n_around, j) for j in range(n_around)]
    fans += [(top, n - n_around + j, n - n_around + (j + 1) % n_around) for j in range(n_around)]
    return np.vstack([V, [(0.0, 0.0, z_bottom), (0.0, 0.0, z_top)]]), np.vstack(
        [F.reshape(-1, 3), fans]
    )


def _revolved(radius_of, z_of, z_bottom, z_top, n_around=N_AROUND):
    """A closed surface of revolution about z (rings ``(radius_of, z_of)``, apexes at the ends)."""
    V, F = _rings(radius_of, z_of, n_around)
    return _capped(V, F, n_around, z_bottom, z_top)


def _sphere(radius, n=24):
    lat = np.linspace(-np.pi / 2, np.pi / 2, n // 2 + 1)[1:-1]
    return _revolved(radius * np.cos(lat), radius * np.sin(lat), -radius, radius, n)


def _box(half):
    hx, hy, hz = half
    V = np.array([(x, y, z) for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)], float)
    F = np.array(
        [
            (0, 1, 3),
            (0, 3, 2),
            (4, 6, 7),
            (4, 7, 5),
            (0, 4, 5),
            (0, 5, 1),
            (2, 3, 7),
            (2, 7, 6),
            (0, 2, 6),
            (0, 6, 4),
            (1, 5, 7),
            (1, 7, 3),
        ],
        int,
    )
    return V, F


def _capsule(h, r):
    lat = np.linspace(-np.pi / 2, np.pi / 2, 13)[1:-1]
    lo, hi = lat[lat < 0], lat[lat > 0]
    z = np.concatenate([-h + r * np.sin(lo), [-h, h], h + r * np.sin(hi)])
    rad = np.concatenate([r * np.cos(lo), [r, r], r * np.cos(hi)])
    return _revolved(rad, z, -h - r, h + r)


def _indexed(get, count) -> np.ndarray:
    """(count, 3) vertex indices of the triangles ``get(0) .. get(count - 1)``."""
    return np.array([[t[0], t[1], t[2]] for t in (get(k) for k in range(count))], int)


def _convex(geom):
    P = np.asarray(geom.points(), float)
    if hasattr(geom, "polygons") and getattr(geom, "num_polygons", 0):
        return P, _indexed(geom.polygons, geom.num_polygons)
    from scipy.spatial import ConvexHull

    return P, ConvexHull(P).simplices


def geometry_triangles(geom) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices (n, 3) and triangles (m, 3) of a coal geometry, in its own frame (m).

    Meshes (BVH, already scaled by pinocchio) and convex hulls are read as they are; boxes,
    spheres, ellipsoids, cylinders, cones and capsules (axis z) are triangulated. Returns None
    for anything else (planes, octrees, ...).
    """
    import coal

    if isinstance(geom, coal.BVHModelBase):
        if geom.num_tris == 0:
            return None
        return np.asarray(geom.vertices(), float), _indexed(geom.tri_indices, geom.num_tris)
    if isinstance(geom, coal.Box):
        return _box(np.asarray(geom.halfSide, float))
    if isinstance(geom, coal.Sphere):
        return _sphere(geom.radius)
    if isinstance(geom, coal.Ellipsoid):
        V, F = _sphere(1.0)
        return V * np.asarray(geom.radii, float), F
    if isinstance(geom, coal.Cylinder):
        h, r = geom.halfLength, geom.radius
        return _revolved([r, r], [-h, h], -h, h)
    if isinstance(geom, coal.Cone):  # apex at +halfLength
        h, r = geom.halfLength, geom.radius
        return _revolved([r], [-h], -h, h)
    if isinstance(geom, coal.Capsule):
        return _capsule(geom.halfLength, geom.radius)
    if isinstance(geom, coal.ConvexBase):
        return _convex(geom)
    return None
