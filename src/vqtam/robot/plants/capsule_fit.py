"""Capsules that contain a set of points or a triangle mesh: the cover of the collision model.

:func:`mesh_capsules` covers a link's triangles (long ones split until no edge is longer than
1/16 of the link) with 1 to 4 capsules: the mesh is cut into slabs along its principal axis,
and each slab's convex hull (``scipy.spatial.ConvexHull``) gets the capsule of least volume of
a few candidates that contains every hull vertex (:func:`fit_capsule`). A capsule is convex, so
it contains the hull and the slab's triangles: **the union of the capsules contains the mesh**
(every radius padded by 1e-6 m of floating-point slack). The number of slabs is the smallest
within 8 % of the least total volume. Used by :mod:`vqtam.robot.plants.arm_geometry` (the
toolbox arms' meshes) and the file arms (:mod:`vqtam.robot.plants.file_geometry`,
:mod:`vqtam.robot.plants.mujoco.file_geoms`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["fit_capsule", "mesh_capsules"]

_SLABS = (1, 2, 3, 4)
_PAD = 1e-6  # metres added to every radius: floating-point slack of the cover


def fit_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The capsule of least volume (of a few candidates) containing ``points`` (m, 3).

    Returns (p0, p1, r): every point is within r of the segment p0-p1 (tested).
    """
    pts = np.asarray(points, dtype=float)
    c = pts.mean(axis=0)
    if len(pts) >= 3:
        _, _, vt = np.linalg.svd(pts - c, full_matrices=False)
        u, e1, e2 = vt[0], vt[1], np.cross(vt[0], vt[1])
    else:
        u, e1, e2 = np.eye(3)
    rel = pts - c
    t, x, y = rel @ u, rel @ e1, rel @ e2
    cx, cy = 0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max())
    rho = np.hypot(x - cx, y - cy)
    base = c + cx * e1 + cy * e2
    best = None
    for scale in (1.0, 1.05, 1.15, 1.3, 1.5):
        r = max(rho.max() * scale, 1e-4)
        h = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
        t0, t1 = float(np.min(t + h)), float(np.max(t - h))
        if t0 > t1:
            t0 = t1 = 0.5 * (t0 + t1)
        vol = np.pi * r * r * (t1 - t0) + 4.0 / 3.0 * np.pi * r**3
        if best is None or vol < best[0]:
            best = (vol, base + t0 * u, base + t1 * u, r + _PAD)
    return best[1], best[2], float(best[3])


def _subdivide(tri: np.ndarray, max_edge: float) -> np.ndarray:
    """Split triangles (m, 3, 3) at edge midpoints until no edge is longer than max_edge."""
    out = []
    todo = tri
    for _ in range(12):
        e = np.linalg.norm(todo - np.roll(todo, 1, axis=1), axis=2).max(axis=1)
        out.append(todo[e <= max_edge])
        big = todo[e > max_edge]
        if not len(big):
            break
        a, b, c = big[:, 0], big[:, 1], big[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        todo = np.concatenate(
            [np.stack(s, axis=1) for s in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
        )
    else:
        out.append(todo)
    return np.concatenate(out)


def _hull_points(points: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull, QhullError

    pts = np.unique(points, axis=0)
    if len(pts) < 5:
        return pts
    try:
        return pts[ConvexHull(pts).vertices]
    except QhullError:  # flat or degenerate: all the points
        return pts


def mesh_capsules(tri: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules (p0, p1, r) whose union contains the triangles ``tri`` (m, 3, 3)."""
    verts = tri.reshape(-1, 3)
    span = np.ptp(verts, axis=0).max()
    tri = _subdivide(tri, max(span / 16.0, 1e-3))
    c = verts.mean(axis=0)
    _, _, vt = np.linalg.svd(verts - c, full_matrices=False)
    t = (tri.mean(axis=1) - c) @ vt[0]
    options = []
    for k in _SLABS:
        edges = np.linspace(t.min(), t.max(), k + 1)
        slab = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, k - 1)
        caps = [
            fit_capsule(_hull_points(tri[slab == s].reshape(-1, 3)))
            for s in range(k)
            if np.any(slab == s)
        ]
        vol = sum(np.pi * r * r * np.linalg.norm(b - a) + 4 / 3 * np.pi * r**3 for a, b, r in caps)
        options.append((vol, caps))
    least = min(v for v, _ in options)
    return next(caps for v, caps in options if v <= 1.08 * least)
