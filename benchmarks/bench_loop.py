"""Benchmark of the robot loop: what a step of Fig. 2 costs, and how fast the dynamic PUMA runs.

Prints one table, ratio first, every peer measured in the same run:

- model + supervisor per step (us), the part of a control step that vqtam adds: the
  TrajectoryModel through its compiled fast path (one kernel call, novelty from the same winner)
  against the same model through ``predict_next`` + ``novelty`` (validated calls), with the
  default supervisor and with two obstacles (collision tests on the toolbox's ``fkine_all``);
- the plant's own time per step: the kinematic PUMA's command + read, the dynamic PUMA's
  1 kHz control step and a whole 1 s setpoint move;
- DynamicPuma simulated seconds per wall second (target >= 10x real time), computed torque and
  PD + gravity, friction off and on, against the toolbox's own ``fdyn`` (SciPy RK45 on
  ``accel``, friction removed as its documentation advises) on the same motion.

Run: ``PYTHONPATH=src python benchmarks/bench_loop.py [--quick]``. It never fails on time.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

import vqtam
from vqtam.robot import DynamicPuma, KinematicPuma, Supervisor, figure_eights, reproduce, teach


def _median_us(values) -> float:
    return 1e6 * float(np.median(values))


class _Validated:
    """The same model seen only through predict_next / novelty (the generic path)."""

    def __init__(self, model):
        self._m = model
        self.memory, self.n_dims_ = model.memory, model.n_dims_
        self.estimator_ = model.estimator_
        self.training_sequences_, self.cyclic_ = model.training_sequences_, model.cyclic_

    def predict_next(self, h):
        return self._m.predict_next(h)

    def novelty(self, h):
        return self._m.novelty(h)


def loop_costs(n_laps: int) -> list[tuple]:
    eight = figure_eights()[0]
    taught = teach(KinematicPuma(0.5, random_state=0), eight.joints)
    model = vqtam.TrajectoryModel.paper(memory=2, random_state=0).fit(taught, cyclic=True)
    n = 8 * n_laps
    start = model.start_histories_[0]
    rows = []
    obstacles = ["floor:z=0.05", "box:-0.6,0.4,0.0,-0.2,0.8,0.6"]
    for label, sup in (
        ("default rules", lambda: Supervisor()),
        ("+ 2 obstacles", lambda: Supervisor(obstacles=obstacles)),
    ):
        fast = reproduce(model, KinematicPuma(0.5, random_state=1), start, n, sup())
        slow = reproduce(_Validated(model), KinematicPuma(0.5, random_state=1), start, n, sup())
        assert fast.completed and slow.completed
        ours = _median_us(fast.model_time + fast.supervisor_time)
        peer = _median_us(slow.model_time + slow.supervisor_time)
        rows.append(
            (
                f"model + supervisor per step, {label}",
                peer / ours,
                ours,
                peer,
                "us",
                "fast path vs predict_next + novelty",
            )
        )
        if label == "default rules":
            rows.append(
                (
                    "  of which the model (prediction + novelty)",
                    _median_us(slow.model_time) / _median_us(fast.model_time),
                    _median_us(fast.model_time),
                    _median_us(slow.model_time),
                    "us",
                    "",
                )
            )
            kin_plant = _median_us(fast.plant_time)
            kin_step = _median_us(fast.step_time)
    rows.append(
        (
            "kinematic PUMA command + read per step",
            kin_step / kin_plant,
            kin_plant,
            kin_step,
            "us",
            "plant vs whole loop step",
        )
    )
    return rows


def dynamic_speed(sim_seconds: float, fdyn_friction_seconds: float) -> list[tuple]:
    eight = figure_eights()[0]
    via = np.vstack([eight.joints[1:], eight.joints[1:]])
    n_moves = max(1, round(sim_seconds))
    rows = []
    dense_step = None
    rtf_of = {}
    for controller in ("computed_torque", "pd_gravity"):
        for friction in (False, True):
            plant = DynamicPuma(
                payload_kg=2.0, friction=friction, controller=controller, q0=eight.joints[0]
            )
            for q in via[:n_moves]:
                plant.command(q)
            rtf = plant.realtime_factor
            rtf_of[(controller, friction)] = rtf
            per_step = 1e6 * plant.wall_time / (plant.sim_time / plant.dt)
            name = f"DynamicPuma {controller}, friction {'on' if friction else 'off'}"
            rows.append(
                (
                    name,
                    rtf,
                    rtf,
                    None,
                    "sim s / wall s",
                    f"{per_step:.1f} us per 1 kHz step, {plant.sim_time:.0f} s simulated",
                )
            )
            if controller == "computed_torque" and not friction:
                dense_step = per_step
                move = 1e6 * plant.wall_time / n_moves
    # the toolbox's own integrator (SciPy RK45 on accel) on the same first move, with the same
    # computed-torque law on the nominal model: friction removed, and friction left in (not
    # compensated, as in our plant), where the variable step collapses
    from roboticstoolbox import jtraj

    from vqtam.robot.plants.kinematics import new_puma560

    nominal = new_puma560().nofriction(coulomb=True, viscous=True)
    q0, q1 = eight.joints[0], eight.joints[1]
    t_move = 0.7
    ref = jtraj(q0, q1, np.linspace(0, t_move, 701))
    w = 30.0
    kp, kd = w * w, 2 * w

    def torque(r, t, q, qd):
        k = min(int(t / t_move * 700), 700)
        return nominal.rne(q, qd, ref.qdd[k] + kd * (ref.qd[k] - qd) + kp * (ref.q[k] - q))

    for friction, T in ((False, min(1.0, sim_seconds)), (True, fdyn_friction_seconds)):
        robot = new_puma560() if friction else nominal
        t0 = time.perf_counter()
        robot.fdyn(T, q0, torque, dt=1e-3)
        wall = time.perf_counter() - t0
        ours = rtf_of[("computed_torque", friction)]
        rows.append(
            (
                f"  toolbox fdyn, friction {'on' if friction else 'off'}",
                ours / (T / wall),
                ours,
                T / wall,
                "sim s / wall s",
                f"ours vs fdyn (RK45), same move, {T:g} s simulated",
            )
        )
    rows.append(("dynamic PUMA control step (1 kHz)", None, dense_step, None, "us", ""))
    rows.append(("dynamic PUMA 1 s setpoint move", None, move, None, "us", "1000 control steps"))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer laps and seconds")
    parser.add_argument(
        "--update-docs",
        metavar="ROOT",
        help="store the table in ROOT/docs/perf_numbers.json and rewrite the perf:loop blocks",
    )
    args = parser.parse_args(argv)
    if args.update_docs is not None:
        from vqtam.report.docs_blocks import check_markers

        check_markers(args.update_docs, ["perf"])  # before the long work
    t0 = time.perf_counter()
    laps, seconds, fdyn_s = (4, 4.0, 0.02) if args.quick else (25, 16.0, 0.1)
    rows = loop_costs(laps) + dynamic_speed(seconds, fdyn_s)
    print(
        f"bench_loop: Python {platform.python_version()}, numpy {np.__version__}, "
        f"{laps} laps of 8 steps, {seconds:.0f} simulated s per plant"
    )
    head = f"{'what':48s} {'ratio':>7s} {'ours':>10s} {'peer':>10s}  unit            note"
    print(head)
    print("-" * len(head))
    for name, ratio, ours, peer, unit, note in rows:
        r = f"{ratio:7.1f}" if ratio is not None else f"{'':7s}"
        p = f"{peer:10.3g}" if peer is not None else f"{'':10s}"
        print(f"{name:48s} {r} {ours:10.3g} {p}  {unit:15s} {note}")
    slow = [r for r in rows if r[0].startswith("model + supervisor") and r[3] > 1000]
    if slow:
        print(
            "note: predict_next here pays the start-up of a numba parallel region on every "
            "call (the core's winners_direct is parallel=True); with NUMBA_NUM_THREADS=1 it "
            "costs about 12 us. The fast path has no parallel region."
        )
    if args.update_docs is not None:
        import sys

        from vqtam.report.perf_docs import store_run

        words = list(sys.argv[1:] if argv is None else argv)
        table = [
            (
                name,
                "" if ratio is None else f"{ratio:.1f}",
                f"{ours:.3g}",
                "" if peer is None else f"{peer:.3g}",
                unit,
                note,
            )
            for name, ratio, ours, peer, unit, note in rows
        ]
        changed = store_run(
            args.update_docs,
            "loop",
            "python benchmarks/bench_loop.py " + " ".join(words),
            table,
            head=("what", "ratio", "ours", "peer", "unit", "note"),
            notes=[f"{laps} laps of 8 steps, {seconds:.0f} simulated s per plant"],
            wall_s=time.perf_counter() - t0,
            versions={"numpy": np.__version__},
        )
        for p in changed:
            print(f"docs: rewrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
