"""A reproduction log built by hand, for the tests of log files (no run needed)."""

from __future__ import annotations

import numpy as np

from vqtam.robot import ReproductionLog


def make_log(n: int = 3, nj: int = 2, seed: int | None = None) -> ReproductionLog:
    """A completed log of ``n`` steps of ``nj`` joints: zeros, or uniform values for ``seed``."""
    rng = None if seed is None else np.random.default_rng(seed)
    fill = (lambda *shape: np.zeros(shape)) if rng is None else (lambda *shape: rng.random(shape))
    z = fill(n)
    return ReproductionLog(
        setpoints=fill(n, nj),
        measured=fill(n, nj),
        ee_positions=fill(n, 3),
        timestamps=z,
        step_time=z,
        model_time=z,
        supervisor_time=z,
        plant_time=z,
        initial_history=np.zeros((2, nj)),
        held_setpoint=np.full(nj, np.nan),
        rejected_setpoint=np.full(nj, np.nan),
        rejected_measurement=np.full(nj, np.nan),
        stop_reason="completed",
        stop_message="",
        stop_step=n,
        meta={},
    )
