"""Speed of the VQTAM core against MiniSom and fastersom, measured in the same run.

Prints one markdown table (operation, vqtam, peer, peer value, ratio = peer / vqtam, target,
met?) and the conditions of the run. Every figure is the best of several repeats; nothing fails
on time. Reproduce from the repository root::

    PYTHONPATH=src python benchmarks/bench_core.py            # about 30 s
    PYTHONPATH=src python benchmarks/bench_core.py --quick    # fewer repeats, about 15 s
    PYTHONPATH=src python benchmarks/bench_core.py --full     # MiniSom's batch over all epochs
    PYTHONPATH=src python benchmarks/bench_core.py --profile  # and the batch pass per epoch

Workloads (issue 2):

1. online training in the paper's configuration: a 50-neuron chain, memory 2 on 6 joints
   (x_in of 12, x_out of 6, the 9 delay vectors of a closed joint-space eight), T = 5000,
   linear eta0 = 0.9 and sigma0 = 25, bubble and Gaussian. MiniSom trains a 1 x 50 map on the
   same 18-dimensional vectors (it has no input mask) for 5000 random-order iterations.
2. one closed-loop prediction through the fast path: ``FastPredictor.step`` (Python method),
   the raw kernel call, and ``feedback`` (the autonomous step, no measurement); and the
   validated everyday calls ``TrajectoryModel.predict_next`` and ``VQTAM.predict`` on one row
   (issue 12: <= 3 us and >= 2x the peer); MiniSom: ``winner(x)`` plus the weight lookup on
   the trained 1 x 50 map.
3. batch training, 20 x 20 neurons, 100,000 x 18 samples (uniform in [0, 1]^18; a second row
   uses the delay vectors of a smooth trajectory), 10 epochs, Gaussian, sigma 5 -> 0.5
   exponentially, every feature in the winner search; peers fastersom (CPU torch) and
   MiniSom's ``train_batch_offline`` (one epoch timed and multiplied by 10 unless ``--full``).
   Issue 18's rows: ``VQTAM.fit(algorithm="batch")`` over ``train_batch`` on the same data,
   the two calls alternating (:func:`paired_best`), once with every feature in the winner
   search (as above) and once with the paper's metric, the winner on x_in alone (the default
   ``winner_mask``), whose prepared search the fit's final pass reuses.
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import os
import platform
import sys
import time
from itertools import cycle, islice

import numpy as np

import vqtam
from vqtam.som import make_lattice
from vqtam.som.init import initialize
from vqtam.som.schedules import decay
from vqtam.som.train import train_batch, train_online, training_order

N_NEURONS, T_ONLINE = 50, 5000
BATCH_SHAPE, BATCH_N, BATCH_EPOCHS = (20, 20), 100_000, 10
# issue 12: the fused batch pass, seconds for 10 epochs (and >= 4x fastersom in the same run)
BATCH_TARGETS = {"uniform": 0.10, "smooth delay vectors": 0.12}
# issue 18: VQTAM.fit(algorithm="batch") within this factor of train_batch on the same data
FIT_OVER_TRAIN = 1.15


# ------------------------------------------------------------------------------ utilities
def best_of(fn, repeats: int, warm: bool = True, clock=time.perf_counter) -> float:
    """Smallest time of ``repeats`` calls of ``fn()`` (seconds), after one warm-up call unless
    ``warm`` is False. ``clock`` is wall time by default; ``time.process_time`` gives CPU time
    (user + sys of every thread of this process), which other processes cannot inflate much."""
    if warm:
        fn()
    best = np.inf
    for _ in range(repeats):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


def paired_best(fn_a, fn_b, repeats: int, clock=time.perf_counter) -> tuple[float, float]:
    """Smallest times of ``fn_a()`` and ``fn_b()`` (seconds) over ``repeats`` alternating
    calls, after one warm-up call of each: both minima come from the same stretch of time, so
    their ratio does not carry a change of the machine's load between two blocks of repeats."""
    fn_a()
    fn_b()
    best_a = best_b = np.inf
    for _ in range(repeats):
        t0 = clock()
        fn_a()
        t1 = clock()
        fn_b()
        t2 = clock()
        best_a, best_b = min(best_a, t1 - t0), min(best_b, t2 - t1)
    return best_a, best_b


class OtherLoad:
    """CPU time used by other processes while the benchmark ran (Linux /proc only)."""

    def __init__(self) -> None:
        self.start = self._sample()

    @staticmethod
    def _sample():
        try:
            with open("/proc/stat", encoding="ascii") as f:
                fields = [int(v) for v in f.readline().split()[1:]]
            with open("/proc/self/stat", encoding="ascii") as f:
                own = f.read().rsplit(")", 1)[1].split()
            busy = sum(fields) - fields[3] - fields[4]  # minus idle and iowait
            return busy, int(own[11]) + int(own[12]), time.monotonic()
        except (OSError, ValueError, IndexError):
            return None

    def fraction(self) -> float | None:
        end = self._sample()
        if self.start is None or end is None:
            return None
        busy = end[0] - self.start[0]
        own = end[1] - self.start[1]
        ticks = os.sysconf("SC_CLK_TCK") * (end[2] - self.start[2]) * (os.cpu_count() or 1)
        return max(0.0, (busy - own) / ticks) if ticks > 0 else None


def eight_training_vectors() -> tuple[np.ndarray, np.ndarray]:
    """The 9 delay vectors (memory 2) of a closed 9-state figure eight on 6 joints, radians."""
    t = np.linspace(0.0, 2.0 * np.pi, 9)
    base = np.deg2rad([10.0, 40.0, -60.0, 0.0, 30.0, 0.0])
    q = np.tile(base, (9, 1))
    a = np.deg2rad(30.0)
    q[:, 0] += a * np.sin(t)
    q[:, 1] += a * np.sin(t) * np.cos(t)
    q[-1] = q[0]
    q[4] = q[0]
    return q, np.hstack(vqtam.delay_embed(q, memory=2, cyclic=True))


def smooth_delay_vectors(n_rows: int, seed: int) -> np.ndarray:
    """Delay vectors (memory 2, 6 dims -> 12 + 6 = 18 columns) of a smooth trajectory."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 40.0 * np.pi, n_rows + 2)
    phase = rng.uniform(0.0, np.pi, 6)
    y = 0.5 * np.sin(t[:, None] + phase) + 0.2 * np.sin(3.1 * t[:, None] + 2.0 * phase)
    x_in, x_out = vqtam.delay_embed(y, memory=2)
    return np.ascontiguousarray(np.hstack([x_in, x_out])[:n_rows])


class Table:
    def __init__(self) -> None:
        self.rows: list[tuple[str, ...]] = []

    def add(self, op, ours, peer, theirs, ratio, target, met) -> None:
        self.rows.append((op, ours, peer, theirs, ratio, target, met))

    def print(self) -> None:
        head = ("operation", "vqtam", "peer", "peer value", "ratio", "target", "met?")
        rows = [head, *self.rows]
        widths = [max(len(r[i]) for r in rows) for i in range(len(head))]

        def line(r):
            return "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |"

        print(line(head))
        print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
        for r in self.rows:
            print(line(r))


def fmt_ratio(peer: float, ours: float) -> str:
    return f"{peer / ours:.1f}x" if np.isfinite(peer) else "-"


# ------------------------------------------------------------------------------ workloads
def bench_online(table: Table, repeats: int, MiniSom) -> None:
    _, XY = eight_training_vectors()
    lattice = make_lattice(N_NEURONS)
    active, mask_w = np.arange(12), np.ones(12)
    for nb in ("bubble", "gaussian"):
        rng = np.random.default_rng(0)
        W0 = initialize(XY, lattice, "sample", rng)

        def ours(nb=nb, W0=W0):
            rng = np.random.default_rng(1)
            eta = decay("linear", 0.9, T_ONLINE, name="eta0")
            sigma = decay("linear", 25.0, T_ONLINE, name="sigma0")
            order = training_order(len(XY), T_ONLINE, "random", rng)
            train_online(W0, XY, order, eta, sigma, lattice, active, mask_w, nb)

        model = vqtam.VQTAM(N_NEURONS, neighborhood=nb, random_state=0)
        t_kernel = best_of(ours, repeats * 3) / T_ONLINE * 1e6
        t_fit = best_of(lambda m=model: m.fit(XY[:, :12], XY[:, 12:]), repeats * 3)
        t_fit = t_fit / T_ONLINE * 1e6
        if MiniSom is not None:
            som = MiniSom(1, N_NEURONS, 18, sigma=25.0, learning_rate=0.9,
                          neighborhood_function=nb, random_seed=0)  # fmt: skip
            som.random_weights_init(XY)
            t_peer = best_of(lambda s=som: s.train(XY, T_ONLINE, random_order=True), repeats)
            t_peer = t_peer / T_ONLINE * 1e6
        else:
            t_peer = np.nan
        for what, t in (("train_online", t_kernel), ("VQTAM.fit, end to end", t_fit)):
            table.add(
                f"online training, paper config, {nb}: {what} (us/iteration)",
                f"{t:.3f}",
                "MiniSom.train",
                f"{t_peer:.2f}",
                fmt_ratio(t_peer, t),
                ">= 40x",
                "yes" if t_peer / t >= 40.0 else "no",
            )


def bench_fast_path(table: Table, repeats: int, MiniSom) -> None:
    q, XY = eight_training_vectors()
    model = vqtam.TrajectoryModel.paper(memory=2, random_state=0).fit(q, cyclic=True)
    fast = model.fast_path()
    states = [np.ascontiguousarray(s) for s in q[:-1]]
    n_calls = 100_000

    def run_step():
        fast.reset(model.start_histories_[0])
        step = fast.step
        for theta in islice(cycle(states), n_calls):
            step(theta)

    def run_raw():
        fast.reset(model.start_histories_[0])
        kernel, buf = fast.step_kernel, fast.buf
        for theta in islice(cycle(states), n_calls):
            kernel(buf, theta)

    def run_feedback():
        fast.reset(model.start_histories_[0])
        feedback = fast.feedback
        for _ in range(n_calls):
            feedback()

    def run_loop():
        for _theta in islice(cycle(states), n_calls):
            pass

    t_loop = best_of(run_loop, repeats) / n_calls * 1e6
    results = {
        "FastPredictor.step": best_of(run_step, repeats) / n_calls * 1e6,
        "raw kernel step_kernel(buf, theta)": best_of(run_raw, repeats) / n_calls * 1e6,
        "FastPredictor.feedback": best_of(run_feedback, repeats) / n_calls * 1e6,
    }
    if MiniSom is not None:
        som = MiniSom(1, N_NEURONS, 18, sigma=25.0, learning_rate=0.9,
                      neighborhood_function="bubble", random_seed=0)  # fmt: skip
        som.random_weights_init(XY)
        som.train(XY, T_ONLINE, random_order=True)
        weights = som._weights  # MiniSom keeps the codebook here; get_weights() returns it
        x = XY[0].copy()
        n_peer = 20_000

        def run_peer():
            for _ in range(n_peer):
                weights[som.winner(x)][12:]

        t_peer = best_of(run_peer, repeats) / n_peer * 1e6
    else:
        t_peer = np.nan
    h = np.ascontiguousarray(q[:2])
    x_row = np.ascontiguousarray(h[::-1].ravel())[None, :]
    n_val = 20_000

    def run_predict_next():
        for _ in range(n_val):
            model.predict_next(h)

    def run_predict_row():
        est = model.estimator_
        for _ in range(n_val):
            est.predict(x_row)

    validated = {
        "TrajectoryModel.predict_next": best_of(run_predict_next, repeats) / n_val * 1e6,
        "VQTAM.predict, one row": best_of(run_predict_row, repeats) / n_val * 1e6,
    }
    for name, t in validated.items():
        table.add(
            f"one validated prediction: {name} (us/call)",
            f"{t:.3f}",
            "MiniSom winner + lookup",
            f"{t_peer:.2f}",
            fmt_ratio(t_peer, t),
            "<= 3 us and >= 2x",
            "yes" if t <= 3.0 and t_peer / t >= 2.0 else "no",
        )
    for name, t in results.items():
        ok = t <= 0.6 and t_peer / t >= 10.0
        table.add(
            f"one closed-loop prediction: {name} (us/call)",
            f"{t:.3f}",
            "MiniSom winner + lookup",
            f"{t_peer:.2f}",
            fmt_ratio(t_peer, t),
            "<= 0.6 us and >= 10x",
            "yes" if ok else "no",
        )
    print(f"(Python loop overhead included in the fast-path figures: {t_loop:.3f} us/call)")


def bench_batch(table: Table, repeats: int, full: bool, SOM, MiniSom) -> dict:
    X_uniform = np.random.default_rng(2).uniform(size=(BATCH_N, 18))
    data = {
        "uniform": X_uniform,
        "smooth delay vectors": smooth_delay_vectors(BATCH_N, seed=3),
    }
    notes = {}
    lattice = make_lattice(BATCH_SHAPE, "rect")
    sigma = decay("exponential", 5.0, BATCH_EPOCHS, 0.5, name="sigma0")
    active, mask_w = np.arange(18), np.ones(18)
    for label, X in data.items():
        model = vqtam.VQTAM(
            BATCH_SHAPE, algorithm="batch", n_iter=BATCH_EPOCHS, neighborhood="gaussian",
            sigma0=5.0, schedule="exponential", sigma_final=0.5, winner_mask=np.ones(18),
            init="sample", random_state=0,
        )  # fmt: skip
        W0 = initialize(X, lattice, "sample", np.random.default_rng(0))

        def train(X=X, W0=W0):
            return train_batch(W0, X, sigma, lattice, active, mask_w, "gaussian")

        # issue 18's ratio: the training and the whole fit alternate, 3x the repeats
        t_train, t_fit = paired_best(
            train, lambda X=X, m=model: m.fit(X[:, :12], X[:, 12:]), 3 * repeats
        )
        t_cpu = best_of(train, repeats, clock=time.process_time)
        peers = []
        if SOM is not None:
            fs = SOM(*BATCH_SHAPE, n_epochs=BATCH_EPOCHS, sigma_initial=5.0, sigma_final=0.5,
                     init="sample", random_state=0, device="cpu")  # fmt: skip
            peers.append(("fastersom SOM.fit (CPU)", best_of(lambda X=X, s=fs: s.fit(X), 2)))
        if MiniSom is not None and label == "uniform":
            epochs = BATCH_EPOCHS if full else 1
            som = MiniSom(*BATCH_SHAPE, 18, sigma=5.0, learning_rate=0.5, random_seed=0)
            t0 = time.perf_counter()
            som.train_batch_offline(X, epochs)
            t_ms = (time.perf_counter() - t0) * BATCH_EPOCHS / epochs
            name = "MiniSom train_batch_offline" + ("" if full else " (1 epoch x 10)")
            peers.append((name, t_ms))
        if not peers:
            peers = [("-", np.nan)]
        limit = BATCH_TARGETS[label]
        for what, t in (("train_batch", t_train), ("VQTAM.fit, end to end", t_fit)):
            for peer, tp in peers:
                factor = 4.0 if peer.startswith("fastersom") else 1.0
                ok = t <= limit and (tp / t >= factor if np.isfinite(tp) else False)
                table.add(
                    f"batch training 20x20, 100,000 x 18 {label}, 10 epochs: {what} (s)",
                    f"{t:.3f}",
                    peer,
                    f"{tp:.3f}",
                    fmt_ratio(tp, t),
                    f"<= {limit:.2f} s" + (" and >= 4x" if factor > 1 else ""),
                    "yes" if ok else "no",
                )
        # issue 18: the estimator's own work around the training (checks, the final winner
        # pass for quantization_error_) within 15 % of the training itself; second row: the
        # paper's metric (the winner on x_in alone, the default), whose search the final pass
        # reuses
        in_only = vqtam.VQTAM(**{**model.get_params(), "winner_mask": None})
        t_train_in, t_fit_in = paired_best(
            lambda X=X, W0=W0: train_batch(
                W0, X, sigma, lattice, np.arange(12), np.ones(12), "gaussian"
            ),
            lambda X=X, m=in_only: m.fit(X[:, :12], X[:, 12:]),
            3 * repeats,
        )
        for metric, t_a, t_b in (
            ("", t_train, t_fit),
            (", winner on x_in (default)", t_train_in, t_fit_in),
        ):
            table.add(
                f"batch training 20x20, 100,000 x 18 {label}{metric}: VQTAM.fit / train_batch",
                f"{t_b / t_a:.2f}x",
                "train_batch (same data, same run)",
                f"{t_a:.3f} s",
                f"{t_b / t_a:.2f}",
                f"<= {FIT_OVER_TRAIN:.2f}x",
                "yes" if t_b <= FIT_OVER_TRAIN * t_a else "no",
            )
        fastersom = dict(peers).get("fastersom SOM.fit (CPU)", np.nan)
        notes[label] = (t_train, t_cpu, limit, fastersom)
    return notes


def batch_profile(X: np.ndarray) -> str:
    """Per-epoch CPU profile of ``train_batch`` on one thread's worth of work: the fused pass,
    the float32 products of its tiles alone (the same 32-row sgemm calls), the update."""
    from threadpoolctl import threadpool_limits

    from vqtam.som.fused import epoch_sums
    from vqtam.som.pruned import block_order
    from vqtam.som.screen import ScreenedSearch
    from vqtam.som.train import batch_update

    lattice = make_lattice(BATCH_SHAPE, "rect")
    sigma = decay("exponential", 5.0, BATCH_EPOCHS, 0.5, name="sigma0")
    W = initialize(X, lattice, "sample", np.random.default_rng(0))
    search = ScreenedSearch(X, np.arange(X.shape[1]), np.ones(X.shape[1]))
    blocks = block_order(lattice.positions)
    t_pass = t_dot = t_update = t_pruned = 0.0
    checked = 0
    S = np.empty((32, lattice.n_neurons), dtype=np.float32)
    with threadpool_limits(limits=1, user_api="blas"):
        epoch_sums(search, W, threads=1)  # load (or compile) both passes before timing
        epoch_sums(search, W, threads=1, blocks=blocks)
        for s in sigma:
            WT32, _ = search.weights32(W)
            t0 = time.process_time()
            for r in range(0, len(X) - 31, 32):
                np.dot(search.X32[r : r + 32], WT32, S)
            t1 = time.process_time()
            sums, counts, k = epoch_sums(search, W, threads=1)
            t2 = time.process_time()
            epoch_sums(search, W, threads=1, blocks=blocks)
            t3 = time.process_time()
            W = batch_update(W, sums, counts, lattice, float(s), "gaussian")
            t4 = time.process_time()
            t_dot, t_pass, t_pruned = t_dot + t1 - t0, t_pass + t2 - t1, t_pruned + t3 - t2
            t_update += t4 - t3
            checked += k
    e = len(sigma)
    return (
        f"exhaustive fused pass {1e3 * t_pass / e:.1f} ms (float32 products alone "
        f"{1e3 * t_dot / e:.1f}, "
        f"so the per-sample decision and the sums {1e3 * (t_pass - t_dot) / e:.1f}), "
        f"pruned pass (train_batch's) {1e3 * t_pruned / e:.1f} ms, "
        f"update {1e3 * t_update / e:.2f} ms, re-checked {100 * checked / e / len(X):.2f} %"
    )


def print_batch_targets(notes: dict, profile: bool) -> None:
    """Issue 12's batch targets, met or not, with the CPU time and (optionally) the profile."""
    print("batch targets (issue 12; 20x20, 100,000 x 18, 10 epochs, train_batch):")
    for label, (t, t_cpu, limit, tp) in notes.items():
        ratio = tp / t if np.isfinite(tp) else np.nan
        met = t <= limit and ratio >= 4.0
        verdict = "met" if met else "NOT met"
        over = "" if t <= limit else f", {t / limit:.1f}x the time"
        peer = f"{ratio:.1f}x" if np.isfinite(ratio) else "fastersom not installed"
        print(
            f"  {label}: {t:.3f} s wall, {t_cpu:.3f} s CPU; target <= {limit:.2f} s and >= 4x "
            f"fastersom ({peer}): {verdict}{over}"
        )
        if profile:
            X = np.random.default_rng(2).uniform(size=(BATCH_N, 18))
            if label != "uniform":
                X = smooth_delay_vectors(BATCH_N, seed=3)
            print(f"    per epoch, one thread, CPU: {batch_profile(X)}")


def peer_versions() -> dict[str, str]:
    out = {}
    for name in ("numpy", "numba", "MiniSom", "fastersom", "torch"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = "not installed"
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--full", action="store_true", help="MiniSom batch over all 10 epochs")
    parser.add_argument(
        "--profile", action="store_true", help="per-epoch CPU profile of the batch pass"
    )
    parser.add_argument(
        "--update-docs",
        metavar="ROOT",
        help="store the table in ROOT/docs/perf_numbers.json and rewrite the perf:core blocks",
    )
    args = parser.parse_args(argv)
    if args.update_docs is not None:
        from vqtam.report.docs_blocks import check_markers

        check_markers(args.update_docs, ["perf"])  # before the long work
    repeats = 3 if args.quick else 5
    try:
        from minisom import MiniSom
    except ImportError:
        MiniSom = None
    try:
        from fastersom import SOM
    except ImportError:
        SOM = None
    load = OtherLoad()
    t0 = time.perf_counter()
    table = Table()
    bench_online(table, repeats, MiniSom)
    bench_fast_path(table, repeats, MiniSom)
    notes = bench_batch(table, repeats, args.full, SOM, MiniSom)
    elapsed = time.perf_counter() - t0
    print()
    table.print()
    print()
    print_batch_targets(notes, args.profile)
    print()
    versions = ", ".join(f"{k} {v}" for k, v in peer_versions().items())
    print(f"Python {platform.python_version()}, {versions}")
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"numba threads {os.environ.get('NUMBA_NUM_THREADS', 'default')}")  # fmt: skip
    other = load.fraction()
    if other is not None:
        print(f"other processes used {100 * other:.0f}% of the CPUs during the run "
              "(figures are unreliable above ~10%)")  # fmt: skip
    print(f"benchmark wall time {elapsed:.1f} s")
    if args.update_docs is not None:
        update_docs(args, argv, table, notes, other, elapsed)
    return 0


def update_docs(args, argv, table: Table, notes: dict, other, elapsed: float) -> None:
    """Store this run under ``core`` in docs/perf_numbers.json; rewrite the perf blocks."""
    from vqtam.report.perf_docs import store_run

    words = list(sys.argv[1:] if argv is None else argv)
    lines = []
    for label, (t, t_cpu, limit, tp) in notes.items():
        ratio = f"{tp / t:.1f}x fastersom" if np.isfinite(tp) else "fastersom not installed"
        lines.append(
            f"batch target, {label}: {t:.3f} s wall, {t_cpu:.3f} s CPU (target <= "
            f"{limit:.2f} s and >= 4x; {ratio})"
        )
    changed = store_run(
        args.update_docs,
        "core",
        "python benchmarks/bench_core.py " + " ".join(words),
        table.rows,
        notes=lines,
        other_cpu_share=other,
        wall_s=elapsed,
        versions=peer_versions(),
        numba_threads=os.environ.get("NUMBA_NUM_THREADS", "default"),
    )
    for p in changed:
        print(f"docs: rewrote {p}")


if __name__ == "__main__":
    sys.exit(main())
