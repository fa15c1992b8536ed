r"""Compiled kernels of the collision model: link frames, capsule distances, the swept check.

The arm's collision geometry is a set of capsules (a segment ``p0``-``p1`` fixed in one link
frame, and a radius ``r``; :mod:`vqtam.robot.plants.arm_geometry`). A capsule's signed distance to
an
obstacle is the distance of its segment to the obstacle minus ``r``:

- floor at height h: :math:`\min(z_0, z_1) - h - r`;
- sphere (c, R): :math:`\mathrm{dist}(c, [p_0 p_1]) - R - r`;
- box: the box's signed distance f along the segment is convex in the segment parameter, so a
  bracketing search finds its minimum; the kernel returns the value at the bracket's middle
  *minus* the Lipschitz bound :math:`|p_1 - p_0| w / 2` of the bracket of width w, so the
  answer is never larger than the true distance (never optimistic), and at most 10 um below;
- another capsule: the segment-segment distance (Ericson, *Real-Time Collision Detection*,
  2005, section 5.1.9) minus both radii.

Everything here runs on plain arrays (numba), called by :mod:`vqtam.robot.safety.arm_collision`.
Each distance has one implementation on scalars (:func:`point_segment`, :func:`box_sdf`,
:func:`segment_box`, :func:`segment_segment`), which the array functions here and the
supervisor's per-tick kernel (:mod:`vqtam.robot.safety.tick_kernel`) both call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "box_sdf",
    "capsule_distance",
    "frames_dh",
    "point_segment",
    "segment_box",
    "segment_distance",
    "segment_segment",
    "sweep_capsules",
    "sweep_packed",
]

_BOX_TOL = 1e-5  # metres: the box search stops when its bound is this tight


@njit(cache=True, nogil=True)
def frames_dh(q, a, d, ca, sa, offset, mdh, base, out):  # pragma: no cover - compiled
    """Frames of a DH chain at q (n,) into ``out`` (n + 1, 4, 4): the base, then link 1..n.

    Standard DH: A_j = Rz(th) Tz(d) Tx(a) Rx(alpha); modified (``mdh``): Rx(alpha) Tx(a)
    Rz(th) Tz(d) (the toolbox's ``fkine_all`` without the tool, checked when built).
    """
    out[0] = base
    n = q.shape[0]
    A = np.empty((4, 4))
    for j in range(n):
        th = q[j] + offset[j]
        ct, st = math.cos(th), math.sin(th)
        c, s = ca[j], sa[j]
        if mdh:
            A[0, 0], A[0, 1], A[0, 2], A[0, 3] = ct, -st, 0.0, a[j]
            A[1, 0], A[1, 1], A[1, 2], A[1, 3] = c * st, c * ct, -s, -s * d[j]
            A[2, 0], A[2, 1], A[2, 2], A[2, 3] = s * st, s * ct, c, c * d[j]
        else:
            A[0, 0], A[0, 1], A[0, 2], A[0, 3] = ct, -st * c, st * s, a[j] * ct
            A[1, 0], A[1, 1], A[1, 2], A[1, 3] = st, ct * c, -ct * s, a[j] * st
            A[2, 0], A[2, 1], A[2, 2], A[2, 3] = 0.0, s, c, d[j]
        A[3, 0], A[3, 1], A[3, 2], A[3, 3] = 0.0, 0.0, 0.0, 1.0
        prev = out[j]
        for i in range(4):
            for k in range(4):
                out[j + 1, i, k] = (
                    prev[i, 0] * A[0, k]
                    + prev[i, 1] * A[1, k]
                    + prev[i, 2] * A[2, k]
                    + prev[i, 3] * A[3, k]
                )


@njit(cache=True, nogil=True)
def _world(frames, cap_frame, p0, p1, w0, w1):  # pragma: no cover - compiled
    """Capsule segment ends in the world: w0, w1 (n_caps, 3) from the link-frame ends."""
    for c in range(cap_frame.shape[0]):
        T = frames[cap_frame[c]]
        for i in range(3):
            w0[c, i] = T[i, 0] * p0[c, 0] + T[i, 1] * p0[c, 1] + T[i, 2] * p0[c, 2] + T[i, 3]
            w1[c, i] = T[i, 0] * p1[c, 0] + T[i, 1] * p1[c, 1] + T[i, 2] * p1[c, 2] + T[i, 3]


@njit(cache=True, nogil=True)
def point_segment(px, py, pz, ax, ay, az, bx, by, bz):  # pragma: no cover - compiled
    """Distance of point p to segment a-b, on scalars (the one implementation)."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = px - ax, py - ay, pz - az
    uu = ux * ux + uy * uy + uz * uz
    t = 0.0 if uu <= 0.0 else (vx * ux + vy * uy + vz * uz) / uu
    t = min(1.0, max(0.0, t))
    dx, dy, dz = vx - t * ux, vy - t * uy, vz - t * uz
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, nogil=True)
def _point_segment(px, py, pz, a, b):  # pragma: no cover - compiled
    return point_segment(px, py, pz, a[0], a[1], a[2], b[0], b[1], b[2])


@njit(cache=True, nogil=True)
def box_sdf(x, y, z, l0, l1, l2, u0, u1, u2):  # pragma: no cover - compiled
    """Signed distance of point (x, y, z) to the box [l, u], on scalars."""
    ox = 0.0
    m = -1e300
    for i in range(3):
        v = x if i == 0 else (y if i == 1 else z)
        lo = l0 if i == 0 else (l1 if i == 1 else l2)
        up = u0 if i == 0 else (u1 if i == 1 else u2)
        c = 0.5 * (lo + up)
        h = 0.5 * (up - lo)
        e = abs(v - c) - h
        if e > 0.0:
            ox += e * e
        if e > m:
            m = e
    return math.sqrt(ox) + min(m, 0.0)


@njit(cache=True, nogil=True)
def _box_sdf(x, y, z, par):  # pragma: no cover - compiled
    return box_sdf(x, y, z, par[0], par[1], par[2], par[3], par[4], par[5])


@njit(cache=True, nogil=True)
def segment_box(ax, ay, az, bx, by, bz, l0, l1, l2, u0, u1, u2):  # pragma: no cover - compiled
    """A lower bound (within ``_BOX_TOL``) of the box's signed distance along segment a-b."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    length = math.sqrt(ux * ux + uy * uy + uz * uz)
    lo, hi = 0.0, 1.0
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    while length * (hi - lo) * 0.5 > _BOX_TOL:
        t1 = hi - g * (hi - lo)
        t2 = lo + g * (hi - lo)
        f1 = box_sdf(ax + t1 * ux, ay + t1 * uy, az + t1 * uz, l0, l1, l2, u0, u1, u2)
        f2 = box_sdf(ax + t2 * ux, ay + t2 * uy, az + t2 * uz, l0, l1, l2, u0, u1, u2)
        if f1 <= f2:
            hi = t2
        else:
            lo = t1
    t = 0.5 * (lo + hi)
    f = box_sdf(ax + t * ux, ay + t * uy, az + t * uz, l0, l1, l2, u0, u1, u2)
    return f - length * (hi - lo) * 0.5


@njit(cache=True, nogil=True)
def _segment_box(a, b, par):  # pragma: no cover - compiled
    return segment_box(
        a[0], a[1], a[2], b[0], b[1], b[2], par[0], par[1], par[2], par[3], par[4], par[5]
    )


@njit(cache=True, nogil=True)
def capsule_distance(kind, par, a, b, r):  # pragma: no cover - compiled
    """Signed distance (m) of capsule (a, b, r) to obstacle ``kind`` (0 floor, 1 sphere, 2 box)."""
    if kind == 0:
        return min(a[2], b[2]) - par[0] - r
    if kind == 1:
        return _point_segment(par[0], par[1], par[2], a, b) - par[3] - r
    return _segment_box(a, b, par) - r


@njit(cache=True, nogil=True)
def segment_distance(p1, q1, p2, q2):  # pragma: no cover - compiled
    """Distance between segments p1-q1 and p2-q2 (Ericson 2005, ClosestPtSegmentSegment)."""
    return segment_segment(
        p1[0], p1[1], p1[2], q1[0], q1[1], q1[2], p2[0], p2[1], p2[2], q2[0], q2[1], q2[2]
    )


@njit(cache=True, nogil=True)
def segment_segment(
    p1x, p1y, p1z, q1x, q1y, q1z, p2x, p2y, p2z, q2x, q2y, q2z
):  # pragma: no cover - compiled
    """:func:`segment_distance` on scalars (the one implementation)."""
    d1x, d1y, d1z = q1x - p1x, q1y - p1y, q1z - p1z
    d2x, d2y, d2z = q2x - p2x, q2y - p2y, q2z - p2z
    rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-12
    if a <= eps and e <= eps:
        return math.sqrt(rx * rx + ry * ry + rz * rz)
    if a <= eps:
        s, t = 0.0, min(1.0, max(0.0, f / e))
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            t, s = 0.0, min(1.0, max(0.0, -c / a))
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            den = a * e - b * b
            s = min(1.0, max(0.0, (b * f - c * e) / den)) if den > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, min(1.0, max(0.0, -c / a))
            elif t > 1.0:
                t, s = 1.0, min(1.0, max(0.0, (b - c) / a))
    dx = rx + s * d1x - t * d2x
    dy = ry + s * d1y - t * d2y
    dz = rz + s * d1z - t * d2z
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, nogil=True)
def _half_length(a, b):  # pragma: no cover - compiled
    """Half the segment's length and its midpoint's coordinates."""
    mx, my, mz = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])
    ux, uy, uz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    return 0.5 * math.sqrt(ux * ux + uy * uy + uz * uz), mx, my, mz


@njit(cache=True, nogil=True)
def check_frames(
    frames, cap_frame, p0, p1, radius, kinds, pars, mask, pairs, clearance, self_margin, w0, w1
):  # pragma: no cover - compiled
    """The first violation at one configuration given its frames.

    Returns (what, index, capsule, distance): what 0 = obstacle ``index`` closer than
    ``clearance`` to capsule ``capsule``; 1 = self-collision pair ``index`` closer than
    ``self_margin``; -1 none.
    """
    _world(frames, cap_frame, p0, p1, w0, w1)
    for o in range(kinds.shape[0]):
        for c in range(cap_frame.shape[0]):
            if not mask[o, c]:
                continue
            if kinds[o] == 2:  # a box: skip the search when a cheap lower bound is clear
                h, mx, my, mz = _half_length(w0[c], w1[c])
                if _box_sdf(mx, my, mz, pars[o]) - h - radius[c] >= clearance:
                    continue
            dist = capsule_distance(kinds[o], pars[o], w0[c], w1[c], radius[c])
            if dist < clearance:
                return 0, o, c, dist
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        hi, ix, iy, iz = _half_length(w0[i], w1[i])
        hj, jx, jy, jz = _half_length(w0[j], w1[j])
        dx, dy, dz = ix - jx, iy - jy, iz - jz
        reach = hi + hj + radius[i] + radius[j] + self_margin
        if dx * dx + dy * dy + dz * dz >= reach * reach:  # bounding balls apart
            continue
        dist = segment_distance(w0[i], w1[i], w0[j], w1[j]) - radius[i] - radius[j]
        if dist < self_margin:
            return 1, k, i, dist
    return -1, -1, -1, 0.0


@njit(cache=True, nogil=True)
def sweep_capsules(
    q_a, q_b, n, a, d, ca, sa, offset, mdh, base,
    cap_frame, p0, p1, radius, kinds, pars, mask, pairs, clearance, self_margin,
):  # pragma: no cover - compiled  # fmt: skip
    """The first violation along q(s) = q_a + s (q_b - q_a) at s = i / n, i = 1..n.

    Returns (i, what, index, capsule, distance); i = -1 when the segment is clear.
    """
    nj = q_a.shape[0]
    frames = np.empty((nj + 1, 4, 4))
    q = np.empty(nj)
    nc = cap_frame.shape[0]
    w0 = np.empty((nc, 3))
    w1 = np.empty((nc, 3))
    for i in range(1, n + 1):
        s = i / n
        for j in range(nj):
            q[j] = q_a[j] + s * (q_b[j] - q_a[j])
        frames_dh(q, a, d, ca, sa, offset, mdh, base, frames)
        what, idx, cap, dist = check_frames(
            frames, cap_frame, p0, p1, radius, kinds, pars, mask, pairs, clearance, self_margin,
            w0, w1,
        )  # fmt: skip
        if what >= 0:
            return i, what, idx, cap, dist
    return -1, -1, -1, -1, 0.0


@njit(cache=True, nogil=True)
def sweep_packed(
    q_a, q_b, spacing, reach, max_n, dh, mdh, base, caps, cap_frame, obs, mask, pairs,
    clearance, swept,
):  # pragma: no cover - compiled  # fmt: skip
    """:func:`sweep_capsules` with the count of configurations computed here and the arrays
    packed: the supervisor's first compiled sweep, kept as the reference of
    :func:`~vqtam.robot.safety.tick_kernel.sweep_tick` (its tests and benchmark peer).
    ``dh`` (5, n): a, d, cos alpha, sin alpha, offset; ``caps`` (n_caps, 7): p0, p1, r;
    ``obs`` (n_obs, 7): kind, parameters. ``swept`` False: q_b alone, pairs at contact.

    Returns (n, i, what, index, capsule, distance).
    """
    nj = q_a.shape[0]
    n = 1
    margin = 0.0
    if swept:
        step = spacing
        if pairs.shape[0] > 0:
            step = max(spacing / 2.0, 1e-3)
            margin = step
        bound = 0.0
        for j in range(nj):
            bound += reach[j] * abs(q_b[j] - q_a[j])
        if math.isfinite(bound):
            n = int(min(max_n, max(1, math.ceil(bound / step))))
    else:
        q_a = q_b
    i, what, idx, cap, dist = sweep_capsules(
        q_a, q_b, n, dh[0], dh[1], dh[2], dh[3], dh[4], mdh, base,
        cap_frame, caps[:, 0:3], caps[:, 3:6], caps[:, 6], obs[:, 0].astype(np.int64),
        obs[:, 1:7], mask, pairs, clearance, margin,
    )  # fmt: skip
    return n, i, what, idx, cap, dist
