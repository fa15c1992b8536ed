"""Both loops (sparse setpoints, control-rate references) against numbers recorded before they
became one loop (issue 9, item 5): every plant, mode and option gives the run it gave.

The fingerprints in ``tests/data/robot_loop_fingerprints.json`` were recorded by these very runs
on the two separate loops (commit 85149a4); a run now must stop for the same reason at the same
step with the same setpoints, measurements, timestamps, held and rejected vectors (to 1e-9).
They were recorded again when the numerics stopped depending on the CPU's BLAS kernel (issue 20:
the fixed-order quintic, solve, IK and principal directions), and are now the same bits under
every OpenBLAS kernel: CI runs these tests (marked ``blas``) under a second kernel as well.
"""

import functools
import json
from pathlib import Path

import numpy as np
import pytest

import vqtam
from vqtam.robot import DynamicPuma, KinematicPuma, Supervisor, get_eight, reproduce, teach
from vqtam.robot.loop.dense import dense_eight, reproduce_dense

RECORDED = json.loads(
    (Path(__file__).parent / "data" / "robot_loop_fingerprints.json").read_text()
)
EIGHT = get_eight("vertical_gerono")


def fingerprint(log):
    def vec(a):
        return [None if not np.isfinite(v) else float(v) for v in a]

    return {
        "reason": log.stop_reason,
        "step": int(log.stop_step),
        "sp": float(np.sum(log.setpoints)),
        "m": float(np.sum(log.measured)),
        "sp_sq": float(np.sum(log.setpoints**2)),
        "m_last": [float(v) for v in (log.measured[-1] if log.n_steps else [])],
        "ts": float(np.sum(log.timestamps)),
        "held": vec(log.held_setpoint),
        "rej_sp": vec(log.rejected_setpoint),
        "rej_m": vec(log.rejected_measurement),
        "start": [float(v) for v in log.initial_history[-1]],
    }


class Slow:
    """The model seen only through predict_next (the generic stepper)."""

    def __init__(self, m):
        self.m, self.memory, self.n_dims_ = m, m.memory, m.n_dims_

    def predict_next(self, h):
        return self.m.predict_next(h)


@functools.cache
def sparse_model():
    taught = teach(KinematicPuma(0.5, random_state=0), EIGHT.joints)
    return vqtam.TrajectoryModel.paper(memory=2, random_state=0).fit(taught, cyclic=True)


@functools.cache
def dense_models():
    desired = dense_eight(EIGHT, 1e-3, 0.05, "jtraj", multiple_of=10)
    kw = {"n_neurons": 60, "sigma0": 5.0, "n_iter": 2000, "random_state": 0, "lag": 1}
    ms = vqtam.TrajectoryModel.paper(memory=16, output="llm", **kw).fit(desired, cyclic=True)
    mv = vqtam.TrajectoryModel.paper(memory=4, **kw).fit(desired[::10], cyclic=True)
    return desired, ms, mv


def run_sparse(name):
    m2 = sparse_model()
    h = m2.start_histories_[0]
    if name == "kin_default":
        return reproduce(m2, KinematicPuma(0.5, random_state=10), h, 16, Supervisor())
    if name == "kin_feedback_only":
        return reproduce(m2, KinematicPuma(0.5, random_state=3), h, 12, move_to_start=False)
    if name == "kin_collision":
        sup = Supervisor(obstacles=["floor:z=0.45"])
        return reproduce(m2, KinematicPuma(0.5, random_state=4), h, 16, sup)
    if name == "kin_generic":
        return reproduce(Slow(m2), KinematicPuma(0.5, random_state=5), h, 10, Supervisor())
    taught = teach(DynamicPuma(q0=EIGHT.joints[0]), EIGHT.joints)
    md = vqtam.TrajectoryModel.paper(memory=2, random_state=0).fit(taught, cyclic=True)
    # torque_limits=None: recorded before the motors had limits (issue 16)
    plant = DynamicPuma(payload_kg=2.0, q0=EIGHT.joints[0], torque_limits=None)
    return reproduce(md, plant, md.start_histories_[0], 8, Supervisor())


def run_dense(name):
    desired, ms, mv = dense_models()
    step = np.abs(np.diff(desired, axis=0)).max(axis=0)

    def plant():
        # torque_limits=None: recorded before the motors had limits (issue 16)
        return DynamicPuma(payload_kg=2.0, q0=desired[0], torque_limits=None)

    if name == "dense_step_mts":
        sup = Supervisor(novelty_threshold=None)
        return reproduce_dense(ms, plant(), ms.start_histories_[0], 0.1, supervisor=sup)
    if name.startswith("dense_step_"):
        sup = Supervisor(max_joint_step=1.5 * step + np.deg2rad(0.5))
        ff = name.removeprefix("dense_step_")
        return reproduce_dense(
            ms,
            plant(),
            ms.start_histories_[0],
            0.3,
            feedforward=ff,
            supervisor=sup,
            move_to_start=False,
        )
    interp, ss = (
        ("jtraj_rest", name.split("_")[-1]) if "rest" in name else ("jtraj", name.split("_")[-1])
    )
    return reproduce_dense(
        mv,
        plant(),
        mv.start_histories_[0],
        0.3,
        "via_points",
        via_period=0.01,
        interpolation=interp,
        segment_start=ss,
        supervisor=Supervisor(),
        move_to_start=False,
    )


# the sparse runs drive the compiled fast path and are quick as plain Python too (the no-JIT
# pass reruns them); the dense ones fit 1 kHz models, too slow without numba
@pytest.mark.blas
@pytest.mark.parametrize(
    "name",
    [
        n if n.startswith("dense") else pytest.param(n, marks=pytest.mark.kernels)
        for n in sorted(RECORDED)
    ],
)
def test_the_run_is_the_recorded_one(name):
    log = run_dense(name) if name.startswith("dense") else run_sparse(name)
    got, want = fingerprint(log), RECORDED[name]
    assert (got["reason"], got["step"]) == (want["reason"], want["step"])
    for key in ("sp", "m", "sp_sq", "ts", "m_last", "start"):
        assert np.allclose(got[key], want[key], rtol=1e-9, atol=1e-12), key
    for key in ("held", "rej_sp", "rej_m"):
        g = np.array([np.nan if v is None else v for v in got[key]], dtype=float)
        w = np.array([np.nan if v is None else v for v in want[key]], dtype=float)
        assert np.allclose(g, w, rtol=1e-9, atol=1e-12, equal_nan=True), key
