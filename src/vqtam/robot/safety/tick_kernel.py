r"""The supervisor's per-tick collision check in one compiled call on packed arrays.

:func:`sweep_tick` is :func:`~vqtam.robot.safety.capsule_kernels.sweep_packed` (the swept check
of :mod:`vqtam.robot.safety.arm_collision`: the count of configurations, the DH frames, every
capsule against every obstacle, the self-collision pairs) made cheap enough to run twice per
1 kHz control tick:

- **seven arguments** (numba's dispatch costs per argument): the model travels as two flat
  arrays, ``fdat`` (float64) and ``idat`` (int64), laid out by :func:`pack_model`, and one
  ``state`` array holds the last answer and the scratch space (no allocation per call);
- **no array views** in the loops: every distance runs on scalars read from the flat arrays
  (the scalar cores of :mod:`~vqtam.robot.safety.capsule_kernels`, which its array functions
  call too: one implementation, the same floating-point operations in the same order);
- **bounds before distances**: each capsule's bounding ball (its segment's midpoint, half its
  length plus its radius) is computed once per configuration; a sphere or box whose distance
  to the ball is already at least the clearance is skipped (the exact distance can only be
  larger: every point of the segment is within half its length of the midpoint), and so is a
  self-collision pair whose balls are apart by the margin;
- **the last answer kept**: a call with the same q_a, q_b, spacing and mode as the previous
  one (the measured motion of an arm that reached its setpoint exactly, checked after the
  setpoint's own motion) returns the kept answer: the model is fixed once packed, so it is
  the answer a new computation gives.

The verdicts are those of :func:`~vqtam.robot.safety.capsule_kernels.sweep_packed`: the
distances compared with the clearance are computed by the same operations, and a skipped
distance is one whose lower bound is already clear (``tests/test_robot_tick_kernel.py``
compares the two on generated motions, obstacles and arms). No ``np.dot``, ``@`` or
``linalg`` (the numbers do not depend on the BLAS build), no ``fastmath``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .capsule_kernels import box_sdf, point_segment, segment_box, segment_segment

__all__ = ["new_state", "pack_model", "sweep_tick"]

#: ``idat`` header: joints, capsules, obstacles, pairs, modified DH (0/1), most configurations.
_IHEAD = 6
#: ``state``: q_a (n), q_b (n), then valid, spacing, swept, then the answer (n, i, what,
#: index, capsule, distance), then the scratch space.
_HEAD = 3
_ANSWER = 6


def pack_model(model: Any, max_sweep: int) -> tuple[np.ndarray, np.ndarray]:
    """The arrays of a compiled :class:`~vqtam.robot.safety.arm_collision.ArmCollision` packed
    for :func:`sweep_tick`: (fdat float64, idat int64).

    ``fdat``: a, d, cos alpha, sin alpha, offset (5 n), the base (16, row-major), per capsule
    p0, p1, r (7 each), per obstacle its parameters (6 each), the reach (n), the clearance.
    ``idat``: joints, capsules, obstacles, pairs, modified DH (0/1), ``max_sweep``; then per
    capsule its frame, per obstacle its kind, the mask (obstacles x capsules, row-major), the
    self-collision pairs (2 each). The capsule data format itself
    (:class:`~vqtam.robot.plants.arm_geometry.ArmGeometry`) is unchanged.
    """
    a, d, ca, sa, offset, mdh, base = model._dh
    g = model.geometry
    pairs = np.asarray(model.pairs, dtype=np.int64).reshape(-1, 2)
    caps = np.column_stack([g.p0, g.p1, g.radius])
    fdat = np.concatenate(
        [np.ravel([a, d, ca, sa, offset]), np.ravel(base), caps.ravel(),
         np.ravel(model.pars), model.reach, [model.clearance]]
    )  # fmt: skip
    head = [len(a), g.n_capsules, len(model.obstacles), len(pairs), int(bool(mdh)), max_sweep]
    idat = np.concatenate(
        [head, g.frame, model.kinds, np.asarray(model.mask, dtype=np.int64).ravel(), pairs.ravel()]
    )
    return np.ascontiguousarray(fdat, dtype=float), np.ascontiguousarray(idat, dtype=np.int64)


def new_state(n_joints: int, n_capsules: int) -> np.ndarray:
    """The ``state`` array of :func:`sweep_tick` (no answer kept yet)."""
    scratch = 16 * (n_joints + 1) + 16 + n_joints + 10 * n_capsules
    return np.zeros(2 * n_joints + _HEAD + _ANSWER + scratch)


@njit(cache=True, nogil=True)
def _frames(q, fdat, nj, mdh, st, of, oa):  # pragma: no cover - compiled
    """The DH frames of q into st[of:], as ``capsule_kernels.frames_dh`` (the same sums)."""
    for k in range(16):
        st[of + k] = fdat[5 * nj + k]
    for j in range(nj):
        th = q[j] + fdat[4 * nj + j]
        ct, s_t = math.cos(th), math.sin(th)
        c, s = fdat[2 * nj + j], fdat[3 * nj + j]
        a, d = fdat[j], fdat[nj + j]
        if mdh:
            st[oa + 0], st[oa + 1], st[oa + 2], st[oa + 3] = ct, -s_t, 0.0, a
            st[oa + 4], st[oa + 5], st[oa + 6], st[oa + 7] = c * s_t, c * ct, -s, -s * d
            st[oa + 8], st[oa + 9], st[oa + 10], st[oa + 11] = s * s_t, s * ct, c, c * d
        else:
            st[oa + 0], st[oa + 1], st[oa + 2], st[oa + 3] = ct, -s_t * c, s_t * s, a * ct
            st[oa + 4], st[oa + 5], st[oa + 6], st[oa + 7] = s_t, ct * c, -ct * s, a * s_t
            st[oa + 8], st[oa + 9], st[oa + 10], st[oa + 11] = 0.0, s, c, d
        st[oa + 12], st[oa + 13], st[oa + 14], st[oa + 15] = 0.0, 0.0, 0.0, 1.0
        p = of + 16 * j
        o = p + 16
        for i in range(4):
            for k in range(4):
                st[o + 4 * i + k] = (
                    st[p + 4 * i] * st[oa + k]
                    + st[p + 4 * i + 1] * st[oa + 4 + k]
                    + st[p + 4 * i + 2] * st[oa + 8 + k]
                    + st[p + 4 * i + 3] * st[oa + 12 + k]
                )


@njit(cache=True, nogil=True)
def _check(fdat, idat, st, of, ow, clearance, margin):  # pragma: no cover - compiled
    """``capsule_kernels.check_frames`` on the packed arrays, frames at st[of:]."""
    nj, nc, no, npairs = idat[0], idat[1], idat[2], idat[3]
    oc = 5 * nj + 16
    op = oc + 7 * nc
    ik, im, ip = _IHEAD + nc, _IHEAD + nc + no, _IHEAD + nc + no + no * nc
    for c in range(nc):  # the ends in the world, the midpoint and half the length
        t = of + 16 * idat[_IHEAD + c]
        e = oc + 7 * c
        w = ow + 10 * c
        for i in range(3):
            r = t + 4 * i
            st[w + i] = (
                st[r] * fdat[e] + st[r + 1] * fdat[e + 1] + st[r + 2] * fdat[e + 2] + st[r + 3]
            )
            st[w + 3 + i] = (
                st[r] * fdat[e + 3] + st[r + 1] * fdat[e + 4] + st[r + 2] * fdat[e + 5] + st[r + 3]
            )
        ax, ay, az, bx, by, bz = st[w], st[w + 1], st[w + 2], st[w + 3], st[w + 4], st[w + 5]
        st[w + 6], st[w + 7], st[w + 8] = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
        ux, uy, uz = bx - ax, by - ay, bz - az
        st[w + 9] = 0.5 * math.sqrt(ux * ux + uy * uy + uz * uz)
    for o in range(no):
        kind = idat[ik + o]
        b = op + 6 * o
        for c in range(nc):
            if idat[im + o * nc + c] == 0:
                continue
            w = ow + 10 * c
            r = fdat[oc + 7 * c + 6]
            ax, ay, az, bx, by, bz = st[w], st[w + 1], st[w + 2], st[w + 3], st[w + 4], st[w + 5]
            if kind == 0:
                dist = min(az, bz) - fdat[b] - r
            elif kind == 1:
                dx, dy, dz = st[w + 6] - fdat[b], st[w + 7] - fdat[b + 1], st[w + 8] - fdat[b + 2]
                reach = st[w + 9] + fdat[b + 3] + r + clearance
                if reach >= 0.0 and dx * dx + dy * dy + dz * dz >= reach * reach:
                    continue  # the capsule's ball is clear: so is the capsule
                seg = point_segment(fdat[b], fdat[b + 1], fdat[b + 2], ax, ay, az, bx, by, bz)
                dist = seg - fdat[b + 3] - r
            else:
                l0, l1, l2 = fdat[b], fdat[b + 1], fdat[b + 2]
                u0, u1, u2 = fdat[b + 3], fdat[b + 4], fdat[b + 5]
                mid = box_sdf(st[w + 6], st[w + 7], st[w + 8], l0, l1, l2, u0, u1, u2)
                if mid - st[w + 9] - r >= clearance:
                    continue
                dist = segment_box(ax, ay, az, bx, by, bz, l0, l1, l2, u0, u1, u2) - r
            if dist < clearance:
                return 0, o, c, dist
    for k in range(npairs):
        i, j = idat[ip + 2 * k], idat[ip + 2 * k + 1]
        wi, wj = ow + 10 * i, ow + 10 * j
        ri, rj = fdat[oc + 7 * i + 6], fdat[oc + 7 * j + 6]
        dx, dy, dz = st[wi + 6] - st[wj + 6], st[wi + 7] - st[wj + 7], st[wi + 8] - st[wj + 8]
        reach = st[wi + 9] + st[wj + 9] + ri + rj + margin
        if dx * dx + dy * dy + dz * dz >= reach * reach:  # bounding balls apart
            continue
        seg = segment_segment(
            st[wi], st[wi + 1], st[wi + 2], st[wi + 3], st[wi + 4], st[wi + 5],
            st[wj], st[wj + 1], st[wj + 2], st[wj + 3], st[wj + 4], st[wj + 5],
        )  # fmt: skip
        dist = seg - ri - rj
        if dist < margin:
            return 1, k, i, dist
    return -1, -1, -1, 0.0


@njit(cache=True, nogil=True)
def sweep_tick(q_a, q_b, spacing, swept, fdat, idat, state):  # pragma: no cover - compiled
    """The first violation along q_a -> q_b, as ``capsule_kernels.sweep_packed``.

    Parameters
    ----------
    q_a, q_b : ndarray, shape (n_joints,)
        Radians; ``swept`` False: q_b alone (q_a ignored), self-collision pairs at contact.
    spacing : float
        Metres (the swept check's delta, :mod:`vqtam.robot.safety.arm_collision`).
    fdat, idat : ndarray
        :func:`pack_model`.
    state : ndarray
        :func:`new_state`: the answer is written to ``state[2 n + 3 : 2 n + 9]`` as
        (n, i, what, index, capsule, distance); i = -1 when the motion is clear.

    Returns
    -------
    int
        i, the first configuration (1..n) in violation, or -1.
    """
    nj, nc, npairs, mdh, max_n = idat[0], idat[1], idat[3], idat[4], idat[5]
    h = 2 * nj + _HEAD
    same = state[2 * nj] == 1.0 and state[2 * nj + 1] == spacing and state[2 * nj + 2] == swept
    if same:
        for j in range(nj):
            if state[j] != q_a[j] or state[nj + j] != q_b[j]:
                same = False
                break
    if same:
        return int(state[h + 1])
    of = h + _ANSWER
    oa = of + 16 * (nj + 1)
    oq = oa + 16
    ow = oq + nj
    n = 1
    margin = 0.0
    if swept:
        step = spacing
        if npairs > 0:
            step = max(spacing / 2.0, 1e-3)
            margin = step
        bound = 0.0
        for j in range(nj):
            bound += fdat[5 * nj + 16 + 7 * nc + 6 * idat[2] + j] * abs(q_b[j] - q_a[j])
        if math.isfinite(bound):
            n = int(min(max_n, max(1, math.ceil(bound / step))))
    clearance = fdat[fdat.shape[0] - 1]
    first, what, idx, cap, dist = -1, -1, -1, -1, 0.0
    for i in range(1, n + 1):
        if swept:
            s = i / n
            for j in range(nj):
                state[oq + j] = q_a[j] + s * (q_b[j] - q_a[j])
        else:
            for j in range(nj):
                state[oq + j] = q_b[j]
        _frames(state[oq : oq + nj], fdat, nj, mdh, state, of, oa)
        what, idx, cap, dist = _check(fdat, idat, state, of, ow, clearance, margin)
        if what >= 0:
            first = i
            break
    for j in range(nj):
        state[j] = q_a[j]
        state[nj + j] = q_b[j]
    state[2 * nj], state[2 * nj + 1], state[2 * nj + 2] = 1.0, spacing, swept
    state[h], state[h + 1], state[h + 2] = n, first, what
    state[h + 3], state[h + 4], state[h + 5] = idx, cap, dist
    return first
