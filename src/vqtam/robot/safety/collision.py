r"""Collision checks of the supervisor: the arm's skeleton against obstacles, swept along a motion.

The arm is its skeleton, the polyline through the link-frame origins from the shoulder to the
tool point (:func:`vqtam.robot.plants.kinematics.arm_points`), sampled at ``samples_per_link``
points
per link; it collides when a sample comes closer than the clearance (the link radius) to an
obstacle, i.e. each link is a chain of balls of that radius (a sampled capsule).

A check at the configurations alone misses an obstacle the arm passes *between* them (issue 9:
a 2 cm sphere between two via points was passed at 0.9 mm). :meth:`ArmSkeleton.sweep` therefore
checks the straight joint-space segment q(s) = q_a + s (q_b - q_a), s in (0, 1], at configurations
close enough that no skeleton point moves more than ``spacing`` metres from one to the next. A
point at distance r from the axis of a revolute joint moves r |dq| when that joint turns by dq,
and r is at most the length L_j of the polyline beyond joint j's frame origin (the links are
rigid), so

.. math:: \max_p \| p(s') - p(s) \| \le |s' - s| \sum_j L_j |\Delta q_j| ,

and ``n = ceil(sum_j L_j |dq_j| / spacing)`` equal steps keep every point within ``spacing`` of a
checked position. With ``spacing`` equal to the clearance c, a point that comes within c / 2 of
an obstacle anywhere along the segment is seen within c at a checked configuration: touching
is always caught.

For standard-DH arms (the toolbox's PUMA 560 and the other ``DHRobot`` models) the forward
kinematics of all the sampled configurations and the distances to the floor, spheres and boxes
run in one compiled call (numba), checked against the toolbox's ``fkine_all`` when the skeleton
is built; other robots and obstacle types go through the toolbox and
:meth:`~vqtam.robot.plants.obstacles.Obstacle.signed_distance` per configuration (the same answers,
slower).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from ..plants.obstacles import Box, Floor, Obstacle, Sphere
from .capsule_kernels import _box_sdf

__all__ = ["ArmSkeleton", "Hit"]

_MAX_SWEEP = 10_000  # configurations per segment at most (a 10 m sweep at 1 mm spacing)
_KINDS = {Floor: 0, Sphere: 1, Box: 2}


@njit(cache=True, nogil=True)
def _dh_origins(q, a, d, ca, sa, offset, base, tool, out):  # pragma: no cover - compiled
    """Frame origins of a standard-DH chain at q (n,), into ``out`` (n + 2, 3): rows 0..n the
    base and link frames (the toolbox's ``fkine_all``), row n + 1 the tool point (``fkine``,
    with the model's tool transform)."""
    t = base.copy()
    out[0, :] = t[:3, 3]
    n = q.shape[0]
    for j in range(n):
        th = q[j] + offset[j]
        ct, st = math.cos(th), math.sin(th)
        # A_j = Rz(th) Tz(d) Tx(a) Rx(alpha)
        a00, a01, a02, a03 = ct, -st * ca[j], st * sa[j], a[j] * ct
        a10, a11, a12, a13 = st, ct * ca[j], -ct * sa[j], a[j] * st
        a20, a21, a22, a23 = 0.0, sa[j], ca[j], d[j]
        r = np.empty((4, 4))
        for i in range(3):
            r[i, 0] = t[i, 0] * a00 + t[i, 1] * a10 + t[i, 2] * a20
            r[i, 1] = t[i, 0] * a01 + t[i, 1] * a11 + t[i, 2] * a21
            r[i, 2] = t[i, 0] * a02 + t[i, 1] * a12 + t[i, 2] * a22
            r[i, 3] = t[i, 0] * a03 + t[i, 1] * a13 + t[i, 2] * a23 + t[i, 3]
        r[3, 0], r[3, 1], r[3, 2], r[3, 3] = 0.0, 0.0, 0.0, 1.0
        t = r
        out[j + 1, :] = t[:3, 3]
    for i in range(3):  # the tool point: the tool transform's offset from the last frame
        out[n + 1, i] = (
            t[i, 3] + t[i, 0] * tool[0, 3] + t[i, 1] * tool[1, 3] + t[i, 2] * tool[2, 3]
        )


@njit(cache=True, nogil=True)
def _signed(kind, par, x, y, z):  # pragma: no cover - compiled
    if kind == 0:
        return z - par[0]
    if kind == 1:
        dx, dy, dz = x - par[0], y - par[1], z - par[2]
        return math.sqrt(dx * dx + dy * dy + dz * dz) - par[3]
    return _box_sdf(x, y, z, par)  # box: par = lower (3), upper (3); the capsules' own


@njit(cache=True, nogil=True)
def _sweep_dh(
    q_a, q_b, n, a, d, ca, sa, offset, base, tool, weights, kinds, pars, clearance
):  # pragma: no cover - compiled
    """First (config step, obstacle, point) closer than ``clearance``; -1s if none."""
    nj = q_a.shape[0]
    origins = np.empty((nj + 2, 3))
    q = np.empty(nj)
    npts = weights.shape[0]
    pts = np.empty((npts, 3))
    for i in range(1, n + 1):
        s = i / n
        for j in range(nj):
            q[j] = q_a[j] + s * (q_b[j] - q_a[j])
        _dh_origins(q, a, d, ca, sa, offset, base, tool, origins)
        for p in range(npts):
            for c in range(3):
                acc = 0.0
                for o in range(nj + 2):
                    acc += weights[p, o] * origins[o, c]
                pts[p, c] = acc
        for o in range(kinds.shape[0]):
            best = 1e300
            kbest = -1
            for p in range(npts):
                dist = _signed(kinds[o], pars[o], pts[p, 0], pts[p, 1], pts[p, 2]) - clearance
                if dist < best:
                    best = dist
                    kbest = p
            if best < 0.0:
                return i, o, kbest
    return -1, -1, -1


class Hit:
    """Where a collision was found: configuration ``q`` (n_joints,), point, label, obstacle."""

    __slots__ = ("distance", "label", "obstacle", "point", "q", "s")

    def __init__(self, q, s, point, label, obstacle, distance) -> None:
        self.q, self.s, self.point, self.label = q, s, point, label
        self.obstacle, self.distance = obstacle, distance


class ArmSkeleton:
    """The arm's skeleton for collision checks, built once per run.

    Parameters
    ----------
    robot : toolbox robot
        Its ``fkine_all`` defines the skeleton; a ``DHRobot`` gets the compiled path.
    samples_per_link : int
        Points per link, as :func:`~vqtam.robot.plants.kinematics.arm_points`.
    obstacles : sequence of Obstacle
    clearance : float
        Metres (the link radius).

    Attributes
    ----------
    labels : list of str
        ``"link j"`` per skeleton point, ``"tool"`` for the last.
    reach : ndarray, shape (n_joints,)
        L_j, metres: the skeleton's length beyond joint j's frame origin (the Lipschitz
        constant of the sweep bound in the module docstring).
    compiled : bool
        Whether checks run through the compiled DH kernel.
    """

    def __init__(
        self,
        robot: Any,
        samples_per_link: int,
        obstacles: Sequence[Obstacle],
        clearance: float,
    ) -> None:
        from ..plants.kinematics import arm_points, frame_origins

        self.robot = robot
        self.samples_per_link = int(samples_per_link)
        self.obstacles = tuple(obstacles)
        self.clearance = float(clearance)
        q0 = np.asarray(robot.qz if hasattr(robot, "qz") else np.zeros(robot.n), dtype=float)
        rng = np.random.default_rng(0)
        q_test = q0 + rng.uniform(-1.0, 1.0, q0.shape)
        from ..plants.kinematics import ee_positions

        origins = np.vstack([frame_origins(q_test, robot), ee_positions(q_test, robot)])
        pts, self.labels = arm_points(q_test, robot, self.samples_per_link)
        self.weights = self._weights(origins)
        seg = np.linalg.norm(np.diff(origins, axis=0), axis=1)  # seg[j]: origin j -> j + 1
        # a point beyond origin j - 1 (on joint j's axis) is at most this far from it
        self.reach = np.array([seg[j:].sum() for j in range(len(q_test))])
        self.compiled = False
        self._dh = self._dh_params(robot)
        if self._dh is not None and all(type(o) in _KINDS for o in self.obstacles):
            self.kinds = np.array([_KINDS[type(o)] for o in self.obstacles], dtype=np.int64)
            self.pars = np.zeros((len(self.obstacles), 6))
            for k, o in enumerate(self.obstacles):
                p = self._params(o)
                self.pars[k, : len(p)] = p
            out = np.empty_like(origins)
            _dh_origins(q_test, *self._dh, out)
            mine = self.weights @ origins
            self.compiled = bool(
                mine.shape == pts.shape
                and np.allclose(out, origins, rtol=0, atol=1e-9)
                and np.allclose(mine, pts, rtol=0, atol=1e-9)
            )

    # ------------------------------------------------------------------ set-up
    def _weights(self, origins: np.ndarray) -> np.ndarray:
        """Skeleton points as fixed combinations of the frame origins and the tool point
        (``origins`` (n + 2, 3)), as :func:`~vqtam.robot.plants.kinematics.arm_points` samples
        them:
        the link polyline, then a segment to the tool point when a tool offset moves it off
        the last frame (a model's hand)."""
        n = len(origins) - 2
        rows = []
        e = np.eye(n + 2)
        prev = 1
        rows.append(e[1])
        s = np.linspace(0.0, 1.0, self.samples_per_link + 1)[1:]
        for j in range(2, n + 2):
            if np.linalg.norm(origins[j] - origins[prev]) < 1e-9:
                continue
            for v in s:
                rows.append(e[prev] + v * (e[j] - e[prev]))
            prev = j
        return np.ascontiguousarray(rows)

    @staticmethod
    def _dh_params(robot: Any) -> tuple | None:
        try:
            links = robot.links
            if not all(getattr(lk, "isrevolute", False) for lk in links):
                return None
            if getattr(robot, "mdh", 0):
                return None
            a = np.array([lk.a for lk in links], dtype=float)
            d = np.array([lk.d for lk in links], dtype=float)
            alpha = np.array([lk.alpha for lk in links], dtype=float)
            offset = np.array([lk.offset for lk in links], dtype=float)
            base = np.ascontiguousarray(robot.base.A, dtype=float)
            tool = np.ascontiguousarray(robot.tool.A, dtype=float)
        except (AttributeError, TypeError, ValueError):
            return None
        return a, d, np.cos(alpha), np.sin(alpha), offset, base, tool

    @staticmethod
    def _params(o: Obstacle) -> list[float]:
        if isinstance(o, Floor):
            return [o.z]
        if isinstance(o, Sphere):
            return [*o.center, o.radius]
        return [*o.lower, *o.upper]

    # ------------------------------------------------------------------ checks
    def n_sweep(self, q_a: np.ndarray, q_b: np.ndarray, spacing: float) -> int:
        """Configurations checked along q_a -> q_b (at least 1: q_b itself)."""
        bound = float(np.dot(self.reach, np.abs(q_b - q_a)))
        if not np.isfinite(bound):
            return 1
        return int(min(_MAX_SWEEP, max(1, math.ceil(bound / spacing))))

    def sweep(self, q_a, q_b, spacing: float | None) -> Hit | None:
        """The first collision along q_a -> q_b (s in (0, 1]), or None.

        ``q_a`` None or ``spacing`` None: only ``q_b`` is checked.
        """
        q_b = np.asarray(q_b, dtype=float)
        if q_a is None or spacing is None:
            q_a, n = q_b, 1
        else:
            q_a = np.asarray(q_a, dtype=float)
            n = self.n_sweep(q_a, q_b, spacing)
        if self.compiled:
            i, o, p = _sweep_dh(
                q_a, q_b, n, *self._dh, self.weights, self.kinds, self.pars, self.clearance
            )
            if i < 0:
                return None
            s = i / n
            q = q_a + s * (q_b - q_a)
            origins = np.empty((len(q) + 2, 3))
            _dh_origins(q, *self._dh, origins)
            pts = self.weights @ origins
            obs = self.obstacles[o]
            d = float(obs.signed_distance(pts[p : p + 1])[0])
            return Hit(q, s, pts[p], self.labels[p], obs, d)
        return self._sweep_python(q_a, q_b, n)

    def _sweep_python(self, q_a: np.ndarray, q_b: np.ndarray, n: int) -> Hit | None:
        from ..plants.kinematics import arm_points

        for i in range(1, n + 1):
            s = i / n
            q = q_a + s * (q_b - q_a)
            pts, labels = arm_points(q, self.robot, self.samples_per_link)
            for obs in self.obstacles:
                d = obs.signed_distance(pts) - self.clearance
                k = int(np.argmin(d))
                if d[k] < 0.0:
                    return Hit(q, s, pts[k], labels[k], obs, float(d[k] + self.clearance))
        return None
