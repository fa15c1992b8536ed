r"""The supervisor's collision check on the arm's real geometry, swept along every motion.

The arm is its :class:`~vqtam.robot.plants.arm_geometry.ArmGeometry`: capsules that contain the
link meshes (the PUMA 560's pedestal, links and gripper; the Panda's links and hand). A
configuration collides when a capsule comes closer than ``clearance`` to an obstacle
(:mod:`vqtam.robot.plants.obstacles`; floors are not checked against the fixed base, which stands
on
them), or when two capsules of non-adjacent links touch (self-collision).

The swept check
---------------
A motion between two configurations, whatever the plant, is taken as the straight joint-space
segment :math:`q(s) = q_a + s\,\Delta q`, :math:`s \in [0, 1]` (the plants' quintics and the
dense loop's ticks follow it; the kinematic plant jumps and its implied motion is that
segment). It is checked at :math:`s = i / n`, :math:`i = 1..n` (q_a itself was checked when
it was reached), with

.. math:: n = \left\lceil \frac{\sum_j R_j |\Delta q_j|}{\delta} \right\rceil ,

where :math:`\delta` is the spacing (default: the clearance) and R_j the reach of joint j
(:meth:`~vqtam.robot.plants.arm_geometry.ArmGeometry.reach`: no capsule point beyond joint j is
farther than R_j from its axis).

*Claim*: no point of the arm's geometry moves more than :math:`\delta / 2` between any s on
the segment and the nearest checked configuration (or q_a). *Proof*: a point p of link k
moves, when joint j turns by dq, by at most dist(p, axis_j) |dq| <= R_j |dq| (a rotation
about an axis), and joints j > k do not move it; along the segment the joints turn together,
so :math:`\|p(s') - p(s)\| \le |s' - s| \sum_j R_j |\Delta q_j| \le |s' - s| n \delta`.
Every s is within 1 / (2 n) of a checked s or of 0, hence within :math:`\delta / 2`. A set
whose every point moves by at most e changes its distance to any obstacle (and to another
set whose points move by at most e') by at most e (e + e'). So if the geometry came within
:math:`c - \delta / 2` of an obstacle anywhere along the motion, a checked configuration is
within c and stops it; with :math:`\delta = c`, contact is always caught. For
self-collision the pair moves by at most :math:`\delta` relative to each other, so the
check runs with ``self_spacing`` (half the spacing, not below 1 mm) in the count above and
every point is within :math:`\delta / 4` of a checked position, the pair within
:math:`\delta / 2` relative to each other: a pair that touches anywhere along the motion is
closer than the self spacing at a checked configuration, which is the margin the pairs are
judged with (a point check judges them at contact).

Standard- and modified-DH arms run the whole sweep in one compiled call of seven arguments
(:func:`~vqtam.robot.safety.tick_kernel.sweep_tick`, on the model packed once, with bounding
balls before exact distances and the last answer kept; the distances are those of
:mod:`vqtam.robot.safety.capsule_kernels`); other toolbox models get their frames from
``fkine_all`` per configuration (the same answers, slower).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..plants.arm_geometry import ArmGeometry, arm_geometry
from ..plants.obstacles import Floor, Obstacle
from .capsule_kernels import check_frames, frames_dh
from .collision import _KINDS, _MAX_SWEEP, ArmSkeleton, Hit
from .tick_kernel import new_state, pack_model, sweep_tick

__all__ = ["ArmCollision", "collision_model", "segment_clear"]


def _dh(robot: Any) -> tuple | None:
    try:
        links = robot.links
        if not all(getattr(lk, "isrevolute", False) for lk in links):
            return None
        a = np.array([lk.a for lk in links], dtype=float)
        d = np.array([lk.d for lk in links], dtype=float)
        alpha = np.array([lk.alpha for lk in links], dtype=float)
        offset = np.array([lk.offset for lk in links], dtype=float)
        mdh = bool(getattr(robot, "mdh", 0))
        base = np.ascontiguousarray(robot.base.A, dtype=float)
    except (AttributeError, TypeError, ValueError):
        return None
    return a, d, np.cos(alpha), np.sin(alpha), offset, mdh, base


class ArmCollision:
    """The collision model of one run: the arm's capsules, the obstacles, the clearance.

    Parameters
    ----------
    robot : toolbox robot
    obstacles : sequence of Obstacle
    clearance : float
        Metres between the arm's geometry and an obstacle.
    self_collision : bool, default=True
        Also check capsules of non-adjacent links against each other.
    geometry : ArmGeometry, optional
        Default :func:`~vqtam.robot.plants.arm_geometry.arm_geometry` of ``robot``.

    Attributes
    ----------
    reach : ndarray, shape (n_joints,)
        R_j of the module docstring, metres.
    compiled : bool
        Whether the sweep runs in the compiled DH kernel.

    Notes
    -----
    The compiled :meth:`sweep` writes its scratch space and last answer into the model's
    ``state`` array (:mod:`vqtam.robot.safety.tick_kernel`): one model per thread (the
    supervisor builds its own at every ``reset``).
    """

    def __init__(
        self,
        robot: Any,
        obstacles: Sequence[Obstacle],
        clearance: float,
        self_collision: bool = True,
        geometry: ArmGeometry | None = None,
    ) -> None:
        self.robot = robot
        self.geometry = g = arm_geometry(robot) if geometry is None else geometry
        self.obstacles = tuple(obstacles)
        unknown = [o for o in self.obstacles if type(o) not in _KINDS]
        if unknown:
            raise TypeError(
                f"obstacle {unknown[0]!r}: the collision model knows floor, sphere, box"
            )
        self.clearance = float(clearance)
        self.kinds = np.array([_KINDS[type(o)] for o in self.obstacles], dtype=np.int64)
        self.pars = np.zeros((len(self.obstacles), 6))
        for k, o in enumerate(self.obstacles):
            p = ArmSkeleton._params(o)
            self.pars[k, : len(p)] = p
        fixed = g.link == 0
        self.mask = np.ones((len(self.obstacles), g.n_capsules), dtype=np.bool_)
        for k, o in enumerate(self.obstacles):
            if isinstance(o, Floor):
                self.mask[k, fixed] = False  # the pedestal stands on the floor
        self.pairs = g.pairs if self_collision else np.zeros((0, 2), dtype=np.int64)
        self.self_collision = bool(self_collision)
        self.reach = g.reach(robot)
        self._dh = _dh(robot)
        self._caps = np.ascontiguousarray(np.column_stack([g.p0, g.p1, g.radius]))
        self.compiled = False
        if self._dh is not None:
            q = np.random.default_rng(1).uniform(-1, 1, int(robot.n))
            mine = np.empty((len(q) + 1, 4, 4))
            frames_dh(q, *self._dh, mine)
            theirs = np.asarray(robot.fkine_all(q).A, dtype=float)
            self.compiled = bool(np.allclose(mine, theirs, rtol=0, atol=1e-9))
            self._fdat, self._idat = pack_model(self, _MAX_SWEEP)
            self._state = new_state(int(robot.n), g.n_capsules)

    def frames(self, q: np.ndarray) -> np.ndarray:
        """The frames of ``q`` (n + 1, 4, 4): the base, then every link."""
        if self.compiled:
            out = np.empty((len(q) + 1, 4, 4))
            frames_dh(np.asarray(q, dtype=float), *self._dh, out)
            return out
        return np.asarray(self.robot.fkine_all(np.asarray(q, dtype=float)).A, dtype=float)

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Signed distances (n_obstacles, n_caps), metres, of every capsule at ``q``."""
        from .capsule_kernels import capsule_distance

        w0, w1 = self.geometry.world(self.frames(q))
        out = np.empty((len(self.obstacles), self.geometry.n_capsules))
        for o in range(len(self.obstacles)):
            for c in range(self.geometry.n_capsules):
                out[o, c] = capsule_distance(
                    self.kinds[o], self.pars[o], w0[c], w1[c], self.geometry.radius[c]
                )
        return out

    def n_sweep(self, q_a: np.ndarray, q_b: np.ndarray, spacing: float) -> int:
        """Configurations checked along q_a -> q_b (at least 1: q_b itself)."""
        bound = float(np.dot(self.reach, np.abs(np.asarray(q_b) - np.asarray(q_a))))
        if not np.isfinite(bound):
            return 1
        if self.self_collision and len(self.pairs):
            spacing = self.self_spacing(spacing)
        return int(min(_MAX_SWEEP, max(1, math.ceil(bound / spacing))))

    @staticmethod
    def self_spacing(spacing: float) -> float:
        """The spacing of a sweep with self-collision pairs, and their margin: half the
        spacing, at least 1 mm (module docstring)."""
        return max(spacing / 2.0, 1e-3)

    def sweep(self, q_a, q_b, spacing: float | None) -> Hit | None:
        """The first collision along q_a -> q_b (s in (0, 1]), or None.

        ``q_a`` None or ``spacing`` None: only ``q_b`` is checked.
        """
        q_b = np.asarray(q_b, dtype=float)
        if self.compiled:  # the 1 kHz path: one call of few arguments, the count inside
            swept = q_a is not None and spacing is not None
            q_a = q_b if q_a is None else np.asarray(q_a, dtype=float)
            n_joints = self._idat[0]
            if q_b.shape != (n_joints,) or q_a.shape != (n_joints,):  # the kernel reads n
                raise ValueError(
                    f"q_a, q_b must have shape ({n_joints},), got {q_a.shape} and {q_b.shape}"
                )
            st = self._state
            if sweep_tick(q_a, q_b, spacing or 1.0, swept, self._fdat, self._idat, st) < 0:
                return None
            h = 2 * len(q_b) + 3
            n, i, what, idx, cap = (int(v) for v in st[h : h + 5])
            q_a = q_a if swept else q_b
            return self._hit(q_a, q_b, n, i, what, idx, cap, float(st[h + 5]))
        g = self.geometry
        if q_a is None or spacing is None:
            q_a, n, margin = q_b, 1, 0.0
        else:
            q_a = np.asarray(q_a, dtype=float)
            n = self.n_sweep(q_a, q_b, spacing)
            margin = self.self_spacing(spacing)
        args = (g.frame, g.p0, g.p1, g.radius, self.kinds, self.pars, self.mask, self.pairs)
        i = -1
        w0, w1 = np.empty((g.n_capsules, 3)), np.empty((g.n_capsules, 3))
        for k in range(1, n + 1):
            frames = self.frames(q_a + k / n * (q_b - q_a))
            what, idx, cap, dist = check_frames(frames, *args, self.clearance, margin, w0, w1)
            if what >= 0:
                i = k
                break
        return None if i < 0 else self._hit(q_a, q_b, n, i, what, idx, cap, dist)

    def _hit(self, q_a, q_b, n, i, what, idx, cap, dist) -> Hit:
        """The Hit of violation (what, idx, cap, dist) at configuration i of n."""
        g = self.geometry
        s = i / n
        q = q_a + s * (q_b - q_a)
        w0, w1 = g.world(self.frames(q))
        if what == 0:
            obs = self.obstacles[idx]
            return Hit(q, s, 0.5 * (w0[cap] + w1[cap]), g.labels[cap], obs, float(dist))
        j = int(self.pairs[idx, 1])
        return Hit(q, s, 0.5 * (w0[cap] + w1[cap]), g.labels[cap], _Self(g.labels[j]), dist)


class _Self:
    """The other link of a self-collision, as a Hit's obstacle."""

    def __init__(self, label: str) -> None:
        self.label = label

    def __str__(self) -> str:
        return f"{self.label} (self-collision)"


def segment_clear(
    robot: Any,
    q_from,
    q_to,
    obstacles: Sequence[Obstacle | str] = (),
    clearance: float = 0.05,
    *,
    self_collision: bool = True,
    spacing: float | None = None,
) -> Hit | None:
    """Whether the motion q_from -> q_to (or the configuration q_to, ``q_from`` None) is clear.

    The check of the supervisor's collision rule, for a caller outside a run (e.g. the move to
    the start): the arm's geometry against ``obstacles`` and itself, swept as in the module
    docstring (``spacing`` default ``clearance``, at least 1 mm).

    Returns
    -------
    Hit or None
        The first collision (``Hit.s`` how far along, ``Hit.label`` the link, ``Hit.obstacle``),
        or None when clear.
    """
    from ..plants.obstacles import parse_obstacle

    obs = [parse_obstacle(o) for o in ([obstacles] if isinstance(obstacles, str) else obstacles)]
    model = ArmCollision(robot, obs, clearance, self_collision)
    return model.sweep(q_from, q_to, spacing or max(clearance, 1e-3))


def collision_model(
    robot: Any,
    obstacles: Sequence[Obstacle],
    clearance: float,
    geometry: str = "mesh",
    self_collision: bool = True,
    samples_per_link: int = 4,
) -> tuple[Any, str | None]:
    """The supervisor's collision model of a run and its description for the log.

    ``geometry="mesh"``: :class:`ArmCollision` (an arm with a prismatic joint falls back to
    the skeleton); ``"skeleton"``: :class:`~vqtam.robot.safety.collision.ArmSkeleton` (obstacles
    only). Returns (model or None, description or None).
    """
    if geometry == "mesh":
        try:
            model = ArmCollision(robot, obstacles, clearance, self_collision)
        except ValueError:  # a prismatic joint: the skeleton's check
            model = None
        if model is not None:
            return model, f"mesh capsules ({model.geometry.source})"
    if not obstacles:
        return None, None
    return ArmSkeleton(robot, samples_per_link, obstacles, clearance), "skeleton"
