"""The LASA experiment: every shape, every method, one table.

Protocol (issue 5, item 4): for every LASA shape, the 7 demonstrations are resampled to
``n_points`` states (uniformly in time, so the recorded speed profile is kept); each method
learns from demonstrations 1-6 and reproduces demonstration 7 from its start (the first
``n_start`` states of the method); the reproduction is compared with demonstration 7 by the
measures of :mod:`vqtam.lfd.metrics`. The settings are the same for every shape. Shapes run in
parallel (joblib), each in one worker, with one seed per shape derived from ``seed``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import check_int
from .data import lasa_shapes, load_lasa, resample, unknown_names
from .methods import DEFAULT_METHODS, METHODS, MethodUnavailable, make_method
from .metrics import METRICS, trajectory_metrics

__all__ = [
    "QUICK_SHAPES",
    "LfdProtocol",
    "LfdResult",
    "ShapeResult",
    "run_benchmark",
    "run_shape",
]

#: The ``--quick`` subset: a simple stroke, a loop, a multi-start shape and a wave.
QUICK_SHAPES: tuple[str, ...] = ("Angle", "GShape", "Multi_Models_1", "Sine")

#: A reproduction whose final-point error exceeds this (mm) did not reach the target.
REACHED_MM = 5.0

#: The stricter target of issue 18: the final point within this (mm) of the target.
ARRIVED_MM = 1.0


@dataclass(frozen=True)
class LfdProtocol:
    """The settings shared by every shape and method.

    Attributes
    ----------
    n_points : int, default=100
        States per demonstration after resampling (LASA records 1000).
    n_train : int, default=6
        Demonstrations learned from (the first ones).
    test_demo : int, default=6
        Index of the held-out demonstration (the 7th).
    metric_points : int, default=100
        Common length of the comparison (:func:`vqtam.lfd.metrics.trajectory_metrics`).
    seed : int, default=0
        Shape k (in :func:`lasa_shapes` order) uses random_state ``seed + k``.
    """

    n_points: int = 100
    n_train: int = 6
    test_demo: int = 6
    metric_points: int = 100
    seed: int = 0

    def check(self) -> LfdProtocol:
        """Validate the fields; returns self."""
        check_int(self.n_points, "n_points", minimum=4)
        check_int(self.n_train, "n_train", minimum=1)
        check_int(self.test_demo, "test_demo", minimum=0)
        check_int(self.metric_points, "metric_points", minimum=2)
        check_int(self.seed, "seed", minimum=0)
        if self.test_demo < self.n_train:
            raise ValueError(
                f"test_demo must not be one of the {self.n_train} training demonstrations "
                f"(indices 0..{self.n_train - 1}), got {self.test_demo}"
            )
        if self.test_demo > 6:
            raise ValueError(f"test_demo must be <= 6 (LASA has 7 demos), got {self.test_demo}")
        return self


@dataclass
class ShapeResult:
    """One shape: the data it was run on, each method's reproduction and measures.

    Attributes
    ----------
    name : str
    train : list of ndarray, shape (n_points, 2)
    test : ndarray, shape (n_points, 2)
    reproductions : dict of str -> ndarray, shape (n_points, 2)
    metrics : dict of str -> dict
        Per method: the measures of :data:`METRICS` plus ``fit_s`` and ``reproduce_s``
        (seconds), or ``error`` (a message) if the method failed on this shape.
    """

    name: str
    train: list[np.ndarray]
    test: np.ndarray
    reproductions: dict[str, np.ndarray] = field(default_factory=dict)
    metrics: dict[str, dict[str, Any]] = field(default_factory=dict)


def run_shape(name: str, methods, protocol: LfdProtocol | None = None) -> ShapeResult:
    """Run the protocol on one shape for the given method names.

    A method that raises ``ValueError`` or ``LinAlgError`` on this shape is recorded as
    failed (NaN measures and the message), so one numerical failure does not lose the run.
    """
    protocol = (protocol or LfdProtocol()).check()
    shape = load_lasa(name)
    demos = [resample(p, protocol.n_points) for p in shape.positions]
    train, test = demos[: protocol.n_train], demos[protocol.test_demo]
    seed = protocol.seed + lasa_shapes().index(name)
    result = ShapeResult(name=name, train=train, test=test)
    for m in methods:
        method = make_method(m)
        try:
            t0 = time.perf_counter()
            method.fit(train, random_state=seed)
            t1 = time.perf_counter()
            rep = np.asarray(method.reproduce(test[: method.n_start], len(test)))
            t2 = time.perf_counter()
            if not np.all(np.isfinite(rep)):
                raise ValueError("the reproduction is not finite (diverged)")
        except (ValueError, np.linalg.LinAlgError) as exc:
            nan = dict.fromkeys(METRICS, float("nan"))
            result.metrics[m] = {**nan, "fit_s": float("nan"), "reproduce_s": float("nan")}
            result.metrics[m]["error"] = f"{type(exc).__name__}: {exc}"
            continue
        result.reproductions[m] = rep
        result.metrics[m] = {
            **trajectory_metrics(test, rep, protocol.metric_points),
            "fit_s": t1 - t0,
            "reproduce_s": t2 - t1,
        }
    return result


@dataclass
class LfdResult:
    """The whole run: protocol, what ran, what was skipped and why, and the results.

    Attributes
    ----------
    protocol : LfdProtocol
    shapes : list of str
    methods : list of str
        The methods that ran.
    skipped : dict of str -> str
        Methods asked for but not available, with the reason.
    per_shape : list of ShapeResult
        In the order of ``shapes``.
    wall_s : float
        Wall time of the run, seconds.
    n_jobs : int
    """

    protocol: LfdProtocol
    shapes: list[str]
    methods: list[str]
    skipped: dict[str, str]
    per_shape: list[ShapeResult]
    wall_s: float
    n_jobs: int

    def values(self, method: str, metric: str) -> np.ndarray:
        """One measure of one method over the shapes, shape (n_shapes,) (NaN if failed)."""
        return np.array([s.metrics[method][metric] for s in self.per_shape], dtype=float)

    def best_counts(self, metric: str = "nrmse") -> dict[str, int]:
        """On how many shapes each method has the lowest value of ``metric``."""
        counts = dict.fromkeys(self.methods, 0)
        for s in self.per_shape:
            vals = {m: s.metrics[m][metric] for m in self.methods}
            vals = {m: v for m, v in vals.items() if np.isfinite(v)}
            if vals:
                counts[min(vals, key=vals.get)] += 1
        return counts

    def summary(self) -> list[dict[str, Any]]:
        """One row per method: mean, standard deviation and median over shapes of each
        measure, how many shapes reached the target, on how many it was best, time."""
        best = self.best_counts("nrmse")
        rows = []
        for m in self.methods:
            method = METHODS[m]()
            row: dict[str, Any] = {"method": m, "family": method.family}
            for metric in METRICS:
                v = self.values(m, metric)
                ok = v[np.isfinite(v)]
                row[f"{metric}_mean"] = float(ok.mean()) if ok.size else float("nan")
                row[f"{metric}_std"] = float(ok.std(ddof=1)) if ok.size > 1 else float("nan")
                row[f"{metric}_median"] = float(np.median(ok)) if ok.size else float("nan")
            final = self.values(m, "final")
            row["reached"] = f"{int(np.sum(final <= REACHED_MM))}/{len(final)}"
            row["arrived"] = f"{int(np.sum(final <= ARRIVED_MM))}/{len(final)}"
            row["best_nrmse"] = best[m]
            row["failed"] = int(np.sum(~np.isfinite(final)))
            fit = self.values(m, "fit_s") + self.values(m, "reproduce_s")
            row["time_ms"] = float(np.nanmean(fit) * 1e3) if np.isfinite(fit).any() else np.nan
            rows.append(row)
        return rows

    def per_shape_rows(self) -> list[dict[str, Any]]:
        """Long format: one row per (shape, method) with every measure and the times."""
        rows = []
        for s in self.per_shape:
            for m in self.methods:
                r = s.metrics[m]
                rows.append(
                    {
                        "shape": s.name,
                        "method": m,
                        **{k: r[k] for k in (*METRICS, "fit_s", "reproduce_s")},
                        "error": r.get("error", ""),
                    }
                )
        return rows


def _resolve(names, valid, what: str) -> list[str]:
    names = list(valid if names is None else names)
    if isinstance(names, str):
        names = [names]
    if not names:
        raise ValueError(f"{what}: expected at least one name")
    message = unknown_names(names, valid)
    if message:
        raise ValueError(f"{what}: {message}")
    return list(dict.fromkeys(names))


def run_benchmark(
    shapes=None,
    methods=None,
    protocol: LfdProtocol | None = None,
    *,
    n_jobs: int | None = None,
    progress: bool = True,
) -> LfdResult:
    """Run the LASA protocol on ``shapes`` for ``methods``.

    Parameters
    ----------
    shapes : sequence of str, optional
        LASA shape names; default all 30 (:func:`lasa_shapes`).
    methods : sequence of str, optional
        Names in :data:`vqtam.lfd.methods.METHODS`; default :data:`DEFAULT_METHODS`.
        Methods that are registered but not available (class not built yet) are skipped and
        listed in ``LfdResult.skipped``.
    protocol : LfdProtocol, optional
    n_jobs : int, optional
        Worker processes (joblib); default: one per core, at most one per shape. 1 runs in
        this process.
    progress : bool, default=True
        Show a progress bar (tqdm, on standard error) over the shapes.

    Returns
    -------
    LfdResult

    Raises
    ------
    ValueError
        Unknown shape or method names (the message lists the valid ones), or no method
        available.
    """
    protocol = (protocol or LfdProtocol()).check()
    shapes = _resolve(shapes, lasa_shapes(), "shapes")
    methods = _resolve(methods, DEFAULT_METHODS if methods is None else METHODS, "methods")
    skipped, ready = {}, []
    for m in methods:
        try:
            make_method(m)
            ready.append(m)
        except MethodUnavailable as exc:
            skipped[m] = str(exc)
    if not ready:
        raise ValueError(
            "methods: none of the requested methods is available: "
            + "; ".join(f"{k}: {v}" for k, v in skipped.items())
        )

    if n_jobs is None:
        n_jobs = min(os.cpu_count() or 1, len(shapes))
    n_jobs = check_int(n_jobs, "n_jobs", minimum=1)
    from tqdm.auto import tqdm

    t0 = time.perf_counter()
    bar = tqdm(total=len(shapes), desc="LASA shapes", unit="shape", disable=not progress)
    results: dict[str, ShapeResult] = {}
    try:
        if n_jobs == 1:
            for name in shapes:
                results[name] = run_shape(name, ready, protocol)
                bar.update(1)
        else:
            from joblib import Parallel, delayed

            from .._workers import run_in_worker

            me = os.getpid()
            par = Parallel(n_jobs=n_jobs, return_as="generator_unordered")
            jobs = (delayed(run_in_worker)(me, run_shape, n, ready, protocol) for n in shapes)
            for res in par(jobs):
                results[res.name] = res
                bar.update(1)
    finally:
        bar.close()
    return LfdResult(
        protocol=protocol,
        shapes=shapes,
        methods=ready,
        skipped=skipped,
        per_shape=[results[n] for n in shapes],
        wall_s=time.perf_counter() - t0,
        n_jobs=n_jobs,
    )
