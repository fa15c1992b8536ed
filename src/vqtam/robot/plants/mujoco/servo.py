r"""The MuJoCo plant's servo: encoders, computed torque on the nominal arm, one physics step.

Every physics step (``dt``) runs ``mj_step1`` (kinematics, collision detection), the collision
check, the encoders (whole counts after Gaussian noise; velocity by filtered differences),
computed torque with the *nominal* arm through ``mj_inverse`` (clipped at the torque limits
by the actuators' ctrlrange) and ``mj_step2`` (see :mod:`vqtam.robot.plants.mujoco.plant`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Servo", "quintic"]


def quintic(q0: np.ndarray, q1: np.ndarray, n: int, dt: float) -> tuple[np.ndarray, ...]:
    """Quintic from q0 to q1 in n steps of dt (rest to rest): q, qd, qdd, each (n, n_joints)."""
    T = n * dt
    s = (np.arange(1, n + 1) * dt / T)[:, None]
    dq = (q1 - q0)[None, :]
    q = q0 + dq * (10 * s**3 - 15 * s**4 + 6 * s**5)
    qd = dq * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    qdd = dq * (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return q, qd, qdd


class Servo:
    """Mixin of :class:`~vqtam.robot.plants.mujoco.plant.MujocoPlant`: the servo loop over a
    reference.

    Uses the plant's models and data (``model``, ``data``, ``nominal``, ``_nd``), gains
    (``_kp``, ``_kd``), encoder state (``_cpr``, ``_enc``, ``_vel``, ``_alpha``, ``_rng``) and
    the collision check (``_contact``, ``_stop_for``); counts ``saturated_steps``,
    ``sim_time``, ``n_steps`` and records ``trace``.
    """

    def _encode(self, q: np.ndarray) -> np.ndarray:
        """The encoders' reading of joints ``q`` (n_joints,), rad: whole counts after noise."""
        if self._cpr is None:
            return q.copy()
        counts = q * self._cpr
        if self.encoder_noise_counts:
            counts = counts + self._rng.normal(0.0, self.encoder_noise_counts, self._n)
        return np.round(counts) / self._cpr

    def _hold_here(self, duration: float = 0.3) -> None:
        """Brake: hold the reference at the encoders' reading for ``duration`` seconds.

        A held arm feels no contact forces: MuJoCo's constraint solver is off while it is held
        (contacts are still detected, and their distances recorded in ``min_distance``), so an
        arm stopped inside an obstacle is not thrown out of it by the penetration it was
        stopped for (issue 16: a start inside a sphere threw the "held" arm 72 deg).
        """
        n = max(1, round(duration / self.dt))
        here = self._enc.copy()
        self._ref = here
        zeros = np.zeros((n, self._n))
        opt = self.model.opt
        flags = int(opt.disableflags)
        opt.disableflags = flags | int(self._mj.mjtDisableBit.mjDSBL_CONSTRAINT)
        try:
            self._run(np.repeat(here[None, :], n, axis=0), zeros, zeros, check=False)
        finally:
            opt.disableflags = flags

    def _run(self, qr, qdr, qddr, check: bool = True) -> None:
        """Servo the arm along a reference (n, n_joints) each: rad, rad/s, rad/s^2.

        With ``check``, the first contact within the clearance ends the run with a protective
        stop (:meth:`_stop_for`); without it (braking) the distance is only recorded.
        """
        mj, m, d, m0, d0 = self._mj, self.model, self.data, self.nominal, self._nd
        kp, kd, alpha, inv_dt = self._kp, self._kd, self._alpha, 1.0 / self.dt
        n = len(qr)
        ff = qddr + kd * qdr + kp * qr  # the reference part of the servo's acceleration
        cpr = self._cpr
        if cpr is not None:
            inv_cpr = 1.0 / cpr
            noise = (
                self._rng.normal(0.0, self.encoder_noise_counts, (n, self._n))
                if self.encoder_noise_counts
                else np.zeros((n, self._n))
            )
        rec = np.empty((n, self._n)) if self.record else None
        taus = np.empty((n, self._n))
        speeds = np.zeros((n, self._n))
        errors = np.zeros((n, self._n))
        enc, vel = self._enc, self._vel
        qacc, qpos0, qvel0, qfrc = d0.qacc, d0.qpos, d0.qvel, d0.qfrc_inverse
        watch = bool(self._obstacle_geoms or self._self_pairs)
        done = n
        for k in range(n):
            mj.mj_step1(m, d)
            if watch and d.ncon:
                hit = self._contact()
                if hit is not None:
                    if self._obstacle_hit(hit):  # min_distance: to the obstacles only
                        self.min_distance = min(self.min_distance, hit[0])
                    if check:
                        done = k
                        break
            new = np.round(d.qpos * cpr + noise[k]) * inv_cpr if cpr is not None else d.qpos.copy()
            vel = vel + alpha * ((new - enc) * inv_dt - vel)
            enc = new
            qpos0[:] = enc
            qvel0[:] = vel
            qacc[:] = ff[k] - kd * vel - kp * enc
            mj.mj_inverse(m0, d0)
            taus[k] = qfrc
            d.ctrl[:] = qfrc  # MuJoCo clamps it to the actuator's ctrlrange (torque limit)
            mj.mj_step2(m, d)
            speeds[k] = d.qvel
            errors[k] = qr[k] - d.qpos
            if rec is not None:
                rec[k] = d.qpos
        self._enc, self._vel = enc, vel
        if done and check:  # the peaks of the motion (braking is not the motion's)
            np.maximum(self._peak_qd, np.abs(speeds[:done]).max(axis=0), out=self._peak_qd)
            np.maximum(self._peak_err, np.abs(errors[:done]).max(axis=0), out=self._peak_err)
        self.saturated_steps += int(np.any(np.abs(taus[:done]) > self._tau, axis=1).sum())
        self.sim_time += done * self.dt
        self.n_steps += done
        if rec is not None and done:
            self.trace.append(rec[:done])
        if not np.all(np.isfinite(d.qpos)):
            raise FloatingPointError("the MuJoCo simulation diverged (non-finite state)")
        if done < n:
            self._stop_for(hit)

    def _tick(self, qr: np.ndarray, qdr: np.ndarray, qddr: np.ndarray) -> None:
        """One physics step of :meth:`_run` (the same operations in the same order, so the
        same numbers) for a single reference sample, without its per-call buffers."""
        mj, m, d, d0 = self._mj, self.model, self.data, self._nd
        kp, kd = self._kp, self._kd
        mj.mj_step1(m, d)
        if (self._obstacle_geoms or self._self_pairs) and d.ncon:
            hit = self._contact()
            if hit is not None:
                self._stop_for(hit)
        cpr = self._cpr
        if cpr is not None:
            noise = (
                self._rng.normal(0.0, self.encoder_noise_counts, (1, self._n))[0]
                if self.encoder_noise_counts
                else 0.0
            )
            new = np.round(d.qpos * cpr + noise) * (1.0 / cpr)
        else:
            new = d.qpos.copy()
        vel = self._vel + self._alpha * ((new - self._enc) * (1.0 / self.dt) - self._vel)
        d0.qpos[:] = new
        d0.qvel[:] = vel
        d0.qacc[:] = (qddr + kd * qdr + kp * qr) - kd * vel - kp * new
        mj.mj_inverse(self.nominal, d0)
        tau = d0.qfrc_inverse
        if np.any(np.abs(tau) > self._tau):
            self.saturated_steps += 1
        d.ctrl[:] = tau  # MuJoCo clamps it to the actuator's ctrlrange (torque limit)
        mj.mj_step2(m, d)
        np.maximum(self._peak_qd, np.abs(d.qvel), out=self._peak_qd)
        np.maximum(self._peak_err, np.abs(qr - d.qpos), out=self._peak_err)
        if self.record:
            self.trace.append(d.qpos[None, :].copy())
        self._enc, self._vel = new, vel
        self.sim_time += self.dt
        self.n_steps += 1
        if not np.all(np.isfinite(d.qpos)):
            raise FloatingPointError("the MuJoCo simulation diverged (non-finite state)")
