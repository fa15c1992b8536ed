"""Dense figure-eights at 1 kHz on the dynamic PUMA 560, both ways (issue 5, item 3).

For every eight and both dense paths (the toolbox's ``jtraj``: at rest at each of the 9
taught states; ``mstraj``: blended through them), each model is trained on the dense path and
reproduces it in closed loop on :class:`vqtam.robot.DynamicPuma` (1 kHz, computed torque, a
2 kg payload the controller does not know; unlimited torques unless ``--torque-limits auto``,
as in the tests: the 50 ms eight is beyond the PUMA's motors) with
:func:`vqtam.robot.reproduce_dense`:

- ``per_step``: trained on the 1 kHz path itself, the model predicts the reference of every
  control tick from the last ``memory`` measured ticks (memory 16 by default);
- ``via_points``: trained on every 10th sample (a via point every 10 ms), the model predicts
  the next via point from the last ``memory`` measured via points (memory 4), and the
  toolbox's ``jtraj`` joins them at 1 kHz.

Models (the same settings in both modes): ``winner-50``, plain VQTAM with the paper's settings
(50 neurons, sigma0 = 25, T = 5000); ``winner-200``, ``llm-50``, ``llm-200``, ``ksom-200``:
50 or 200 neurons, sigma0 = 5, T = 20 epochs (at least 5000); ``winner-2/state``: plain VQTAM
sized by the hyper-parameter guide (2 neurons per training state, sigma0 = 5, 100 epochs).

Every run has the default :class:`~vqtam.robot.Supervisor` (novelty rule on), with the
velocity bound set per control tick: 1.5 x the desired path's largest step per tick + 0.5 deg.
Columns: NRMSE (eq. 14, degrees) of the measured joints against the desired 1 kHz path at the
best constant delay (searched over +-100 ms in whole ticks; the delay is the next column), the
largest joint error at that delay, how many of the eight's via states were reached in order
(16 = two laps; "round" = at least one full lap), the stop reason ("@k ms": at tick k), the
model's training time, the wall time of the run and its real-time factor (simulated seconds
per wall second).

Run: ``PYTHONPATH=src python examples/sim_dense_eight.py`` (the main table, 96 runs, about 20 s
on 2 cores); ``--memory-sweep`` and ``--ablations`` add the tables of memories and of the
loop's options on the first eight; ``--help`` for the rest (speed of the eight, via period,
payload). docs/dense.md holds the tables and what they say.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from vqtam import TrajectoryModel
from vqtam.robot import (
    EIGHT_NAMES,
    DynamicPuma,
    Supervisor,
    dense_eight,
    get_eight,
    reproduce_dense,
    score_dense,
)
from vqtam.robot.figures.dense_docs import HEADER, format_row

DT = 1e-3  # the control tick, s


def _model_params(name: str, n_states: int) -> dict:
    """TrajectoryModel parameters of a model name for ``n_states`` training states."""
    if name == "winner-50":
        return {}  # the paper's settings (the defaults)
    if name == "winner-2/state":
        return {"n_neurons": 2 * n_states, "sigma0": 5.0, "n_iter": max(5000, 100 * n_states)}
    output, size = name.split("-")
    return {
        "output": output,
        "n_neurons": int(size),
        "sigma0": 5.0,
        "n_iter": max(5000, 20 * n_states),
    }


MODELS = ("winner-50", "winner-200", "winner-2/state", "llm-50", "llm-200", "ksom-200")


def run_one(eight, path: str, mode: str, model_name: str, memory: int, args, **options) -> dict:
    """Train, reproduce and score one configuration: a row of the table."""
    stride = round(args.via_period_ms)
    desired = dense_eight(eight, DT, args.segment_time, path, multiple_of=stride)
    train = desired if mode == "per_step" else desired[::stride]
    n_states = len(train) - 1
    t0 = time.perf_counter()
    params = {"preset": "paper", "lag": 1, **_model_params(model_name, n_states)}  # as measured
    model = TrajectoryModel(memory=memory, random_state=0, **params)
    model.fit(train, cyclic=True)
    fit_s = time.perf_counter() - t0
    step = np.abs(np.diff(desired, axis=0)).max(axis=0)
    supervisor = Supervisor(max_joint_step=1.5 * step + np.deg2rad(0.5))
    plant = DynamicPuma(payload_kg=args.payload, q0=desired[0])
    if args.torque_limits == "none":
        plant.torque_limits = None  # unlimited, as in the tests (the default: the motors')
    n_ticks = args.laps * (len(desired) - 1)
    if mode == "via_points":
        options["via_period"] = stride * DT
    t0 = time.perf_counter()
    log = reproduce_dense(
        model,
        plant,
        model.start_histories_[0],
        n_ticks * DT,
        mode,
        supervisor=supervisor,
        move_to_start=False,  # the arm is placed at rest at the start
        **options,
    )
    wall = time.perf_counter() - t0
    score = score_dense(log, desired, eight.cycle)
    return {
        "eight": eight.name,
        "path": path,
        "mode": mode + "".join(f" {v}" for k, v in options.items() if k != "via_period"),
        "model": model_name,
        "memory": memory,
        "states": n_states,
        "nrmse": np.rad2deg(score.nrmse),
        "delay": score.delay * 1e3,
        "maxdev": np.rad2deg(score.max_deviation),
        "order": score.states_in_order,
        "round": score.went_round,
        "stop": log.stop_reason if log.completed else f"{log.stop_reason} @{log.n_steps} ms",
        "fit": fit_s,
        "wall": wall,
        "rt": log.n_steps * DT / wall if wall > 0 else float("nan"),
    }


def print_header(title: str) -> None:
    print(f"\n{title}\n\n{HEADER}")
    print("|" + "---|" * (HEADER.count("|") - 1), flush=True)


def emit(rows: list, row: dict) -> None:
    rows.append(row)
    print(format_row(row), flush=True)


def parse_args(argv=None) -> argparse.Namespace:
    """The example's options (``--help``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--eights", default=",".join(EIGHT_NAMES))
    parser.add_argument("--paths", default="jtraj,mstraj")
    parser.add_argument("--models", default=",".join(MODELS))
    parser.add_argument(
        "--segment-time", type=float, default=0.05, help="seconds between taught states"
    )
    parser.add_argument("--via-period-ms", type=float, default=10.0)
    parser.add_argument("--memory-per-step", type=int, default=16)
    parser.add_argument("--memory-via", type=int, default=4)
    parser.add_argument("--payload", type=float, default=2.0, help="kg, unknown to the control")
    parser.add_argument("--laps", type=int, default=2)
    parser.add_argument(
        "--torque-limits",
        choices=("none", "auto"),
        default="none",
        help="the PUMA's motor limits: none (unlimited, as the tests; a 0.4 s lap is beyond "
        "its motors) or auto (the toolbox's limits)",
    )
    parser.add_argument("--memory-sweep", action="store_true")
    parser.add_argument("--ablations", action="store_true")
    parser.add_argument("--no-main", action="store_true", help="skip the main table")
    parser.add_argument(
        "--update-docs",
        metavar="ROOT",
        help="store the tables in ROOT/docs/dense_numbers.json and rewrite the dense:* blocks",
    )
    parser.add_argument(
        "--docs-run", default="default", help="the run's name in the numbers file (default)"
    )
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.update_docs is not None:
        from vqtam.report.docs_blocks import check_markers

        check_markers(args.update_docs, ["dense"])  # before the long work
    t_all = time.perf_counter()
    tables = run_tables(args)
    total_s = time.perf_counter() - t_all
    print(f"\n{sum(map(len, tables.values()))} runs in {total_s:.0f} s")
    if args.update_docs is not None:
        _update_docs(args, argv, tables, total_s)
    return 0


def run_tables(args: argparse.Namespace) -> dict[str, list[dict]]:
    """Run and print the tables ``args`` ask for: table name -> rows (:func:`run_one`)."""
    memory = {"per_step": args.memory_per_step, "via_points": args.memory_via}
    paths = args.paths.split(",")
    rows: list = []
    tables: dict = {}
    if not args.no_main:
        rows = tables.setdefault("main", [])
        print_header(
            f"segment time {args.segment_time:g} s, via period {args.via_period_ms:g} ms, "
            f"payload {args.payload:g} kg, {args.laps} laps"
        )
        for name in args.eights.split(","):
            eight = get_eight(name)
            for path in paths:
                for mode in ("per_step", "via_points"):
                    for model_name in args.models.split(","):
                        emit(rows, run_one(eight, path, mode, model_name, memory[mode], args))
    eight = get_eight(args.eights.split(",")[0])
    if args.memory_sweep:
        rows = tables.setdefault("memory", [])
        print_header(f"memory ({eight.name})")
        for path in paths:
            for mode, model_name, memories in (
                ("per_step", "llm-200", (1, 2, 4, 8, 16, 32)),
                ("via_points", "winner-200", (1, 2, 4, 8)),
                ("via_points", "llm-200", (1, 2, 4, 8)),
            ):
                for mem in memories:
                    emit(rows, run_one(eight, path, mode, model_name, mem, args))
    if args.ablations:
        rows = tables.setdefault("options", [])
        print_header(f"options of the loop ({eight.name})")
        for path in paths:
            for ff in ("implied", "difference", "none"):
                row = run_one(
                    eight, path, "per_step", "llm-200", memory["per_step"], args, feedforward=ff
                )
                emit(rows, row)
            for model_name in ("winner-200", "llm-200"):
                for start, interp in (
                    ("measured", "jtraj"),
                    ("reference", "jtraj"),
                    ("measured", "jtraj_rest"),
                ):
                    row = run_one(
                        eight,
                        path,
                        "via_points",
                        model_name,
                        memory["via_points"],
                        args,
                        segment_start=start,
                        interpolation=interp,
                    )
                    emit(rows, row)
    return tables


def _update_docs(args, argv, tables: dict, total_s: float) -> None:
    """Store this run's tables under ``--docs-run`` and rewrite the docs' dense blocks."""
    from pathlib import Path

    from vqtam.report.docs_blocks import FAMILIES, load_numbers, machine_record, update_family

    path = Path(args.update_docs) / FAMILIES["dense"].numbers
    numbers = load_numbers(path) if path.exists() else {"runs": {}}
    words = list(sys.argv[1:] if argv is None else argv)
    settings = {
        k: getattr(args, k)
        for k in ("segment_time", "via_period_ms", "memory_per_step", "memory_via", "payload")
    } | {"laps": args.laps, "torque_limits": args.torque_limits}

    def clean(v):  # JSON: plain Python numbers, no NaN (None)
        v = v.item() if isinstance(v, np.generic) else v
        return None if isinstance(v, float) and not np.isfinite(v) else v

    numbers["runs"][args.docs_run] = {
        "command": "python examples/sim_dense_eight.py " + " ".join(words),
        "settings": settings,
        "tables": {k: [{c: clean(x) for c, x in r.items()} for r in v] for k, v in tables.items()},
        "timings": {"total_s": total_s, **machine_record()},
    }
    for p in update_family(args.update_docs, "dense", numbers):
        print(f"docs: rewrote {p}")


if __name__ == "__main__":
    sys.exit(main())
