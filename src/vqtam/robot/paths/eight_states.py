"""One figure-eight of the benchmark: its 9 states and the questions asked of them.

:class:`Eight` holds the joints and end-effector points of a closed eight (states 0, 4 and 8
the crossing via point, 1-3 and 5-7 its lobes) and answers what the studies and the CLI ask of
a reproduction: which states it visited (:meth:`Eight.visited`), which it reached in the
eight's order (:meth:`Eight.reproduced`), the states it should have produced
(:meth:`Eight.desired`), and the eight at the control rate (:meth:`Eight.dense`). The four
eights themselves are solved in :mod:`vqtam.robot.paths.eights`; an eight placed on another
arm in :mod:`vqtam.robot.paths.placement`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..._validation import check_array, check_choice, check_real

__all__ = ["IK_CONFIG", "Eight"]

_N_CYCLE = 8  # states of one period; the ninth closes it
_CROSSING = (0, 4)
_LOBES = ((1, 2, 3), (5, 6, 7))
#: The PUMA 560 arm configuration every eight is solved on (``ikine_a``: right, up, flip).
IK_CONFIG = "ruf"


@dataclass(frozen=True, eq=False)
class Eight:
    """One closed figure-eight: 9 states, states 0, 4 and 8 the crossing via point.

    Attributes
    ----------
    name : str
    description : str
    joints : ndarray, shape (9, n_joints)
        Joint angles of the states, radians (read-only); row 8 equals row 0 and row 4.
    points : ndarray, shape (9, 3)
        End-effector positions of the states, metres, base frame (read-only).
    rotation : ndarray, shape (3, 3)
        The tool orientation kept along the eight.
    config : str
        How the joints were solved: the ``ikine_a`` branch (the PUMA benchmark) or
        ``"ikine_LM"`` (an eight placed on another arm, :func:`vqtam.robot.place_eight`).
    crossing : tuple of int
        Indices of the crossing state within one period, (0, 4).
    lobes : tuple of tuple of int
        The states of each lobe, ((1, 2, 3), (5, 6, 7)).
    robot : str
        The arm the joints are for (a name of :func:`vqtam.robot.plants.arms.resolve_arm`).
    scale : float
        Size of the eight relative to the benchmark's (1 for the PUMA's four).
    """

    name: str
    description: str
    joints: np.ndarray
    points: np.ndarray
    rotation: np.ndarray
    config: str = IK_CONFIG
    crossing: tuple[int, int] = _CROSSING
    lobes: tuple[tuple[int, ...], ...] = field(default=_LOBES)
    robot: str = "Puma560"
    scale: float = 1.0

    def __repr__(self) -> str:
        on = "" if self.robot == "Puma560" and self.scale == 1.0 else f" on {self.robot}"
        return f"Eight({self.name!r}{on}, 9 states, joint spans {self.span_text()})"

    def span_text(self, prismatic=None) -> str:
        """How far each joint moves, for people (deg; mm on a prismatic joint, ``prismatic``
        default the arm's): :func:`vqtam.robot.plants.joint_units.format_spans`."""
        from ..plants.joint_units import format_spans, prismatic_joints

        if prismatic is None and self.robot != "Puma560":
            from ..plants.arms import resolve_arm

            prismatic = prismatic_joints(resolve_arm(self.robot), self.joints.shape[1])
        return format_spans(np.ptp(self.joints, axis=0), prismatic)

    @property
    def n_states(self) -> int:
        """9: the states including the closing repeat."""
        return len(self.joints)

    @property
    def cycle(self) -> np.ndarray:
        """The 8 states of one period, shape (8, n_joints) (the closing repeat dropped)."""
        return self.joints[:-1]

    @property
    def distinct_states(self) -> tuple[int, ...]:
        """Indices of the 7 distinct states, (0, 1, 2, 3, 5, 6, 7); 0 is the crossing."""
        return tuple(k for k in range(_N_CYCLE) if k != self.crossing[1])

    def visited(self, path, tol: float = np.deg2rad(3.0)) -> tuple[int, ...]:
        """Which distinct states a path passes.

        Parameters
        ----------
        path : array_like, shape (n_steps, n_joints)
            Joint angles, radians (e.g. the measured states of a reproduction).
        tol : float, default=3 deg (in radians)
            A state counts as visited when some row of ``path`` is within ``tol`` of it
            (Euclidean norm over the joints).

        Returns
        -------
        tuple of int
            Sorted indices among :attr:`distinct_states`.
        """
        p = check_array(path, "path", ndim=2, n_cols=self.joints.shape[1])
        tol = check_real(tol, "tol", low=0.0, low_open=True)
        d = np.linalg.norm(p[:, None, :] - self.cycle[None, :, :], axis=2).min(axis=0)
        return tuple(k for k in self.distinct_states if d[k] <= tol)

    def reproduced(self, path, tol: float = np.deg2rad(3.0)) -> tuple[int, ...]:
        """Which distinct states a path reaches *in the eight's order*.

        State s_j counts when two consecutive rows of ``path`` are within ``tol`` of s_{j-1}
        and of s_j (its predecessor on the eight, wrapping round; the crossing has two
        predecessors, states 3 and 7). This is the temporal order the paper's memory is
        about: a path that reaches a state from anywhere else does not reproduce it.

        Parameters
        ----------
        path : array_like, shape (n_steps, n_joints)
            Joint angles, radians, including the start (e.g.
            ``log.trajectory(include_start=True)``).
        tol : float, default=3 deg (in radians)

        Returns
        -------
        tuple of int
            Sorted indices among :attr:`distinct_states` (0 for the crossing).
        """
        p = check_array(path, "path", ndim=2, n_cols=self.joints.shape[1])
        tol = check_real(tol, "tol", low=0.0, low_open=True)
        near = np.linalg.norm(p[:, None, :] - self.cycle[None, :, :], axis=2) <= tol
        hits = set()
        for j in range(_N_CYCLE):
            if np.any(near[1:, j] & near[:-1, (j - 1) % _N_CYCLE]):
                hits.add(self.crossing[0] if j == self.crossing[1] else j)
        return tuple(sorted(hits))

    def lobes_visited(self, path, tol: float = np.deg2rad(3.0)) -> tuple[int, ...]:
        """Indices (0, 1) of the lobes in which ``path`` visits at least one state."""
        seen = set(self.visited(path, tol))
        return tuple(i for i, lobe in enumerate(self.lobes) if seen & set(lobe))

    def desired(self, n_steps: int, start: int = 0) -> np.ndarray:
        """The states a reproduction started at state ``start`` should produce.

        Returns
        -------
        ndarray, shape (n_steps, n_joints)
            States start + 1, start + 2, ... going round the eight as often as needed.
        """
        idx = (start + 1 + np.arange(n_steps)) % _N_CYCLE
        return self.cycle[idx]

    def dense(
        self,
        dt: float = 1e-3,
        segment_time: float = 1.0,
        method: str = "jtraj",
        tacc: float = 0.2,
    ) -> np.ndarray:
        """The eight at control rate, by the toolbox's trajectory generators (their fixed-order
        twins of :mod:`vqtam.robot.paths.quintic`, the same on every machine).

        Parameters
        ----------
        dt : float, default=1e-3
            Sample time, seconds (1 kHz).
        segment_time : float, default=1.0
            Time from one state to the next, seconds.
        method : {"jtraj", "mstraj"}
            ``"jtraj"``: a quintic from each state to the next, at rest at every state (passes
            every state exactly). ``"mstraj"``: one continuous multi-segment motion with
            parabolic blends of ``tacc`` seconds (cuts the corners, does not stop).
        tacc : float, default=0.2
            Blend time of ``"mstraj"``, seconds.

        Returns
        -------
        ndarray, shape (n_samples, n_joints)
            Radians; closed (the last sample equals the first state). With ``"jtraj"``,
            rows k * round(segment_time / dt) are the 9 states.
        """
        from .quintic import jtraj, mstraj

        check_choice(method, "method", ("jtraj", "mstraj"))
        dt = check_real(dt, "dt", low=0.0, low_open=True)
        segment_time = check_real(segment_time, "segment_time", low=dt)
        if method == "jtraj":
            n = max(2, round(segment_time / dt))
            t = np.arange(n + 1) * dt
            parts = [self.joints[0][None, :]]
            for a, b in zip(self.joints[:-1], self.joints[1:], strict=True):
                parts.append(jtraj(a, b, t).q[1:])
            return np.vstack(parts)
        tacc = check_real(tacc, "tacc", low=0.0, high=segment_time)
        traj = mstraj(
            self.joints[1:], dt, tacc, [segment_time] * (self.n_states - 1), self.joints[0]
        )
        q = np.vstack([self.joints[0][None, :], traj.q])
        q[-1] = self.joints[0]
        return q
