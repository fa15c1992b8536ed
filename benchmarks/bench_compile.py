"""Compile cost of the numba kernels: first calls with an empty cache (cold), then warm.

Runs the same probe twice in fresh processes that share a new temporary ``NUMBA_CACHE_DIR``:
the first compiles every kernel, the second loads them from the cache. Every first call of a
kernel is timed, in wall and in CPU time (compilation runs on one thread, so on a shared
machine the CPU time is the figure to trust). Prints one table, the dispatchers compiled for
more than one signature (each extra one is a whole compilation: a C/A layout, an int32, a
read-only array or a literal argument where the others have another) and the issue-12 target
(cold start <= 5 s for all first calls together, the imports included). Reproduce from the
repository root::

    PYTHONPATH=src python benchmarks/bench_compile.py      # about 20 s on a quiet machine
    PYTHONPATH=src python benchmarks/bench_compile.py --baseline /tmp/main/src

``--study`` instead measures the paper study's kernels: each group of
:data:`vqtam.study.runner.precompile.GROUPS` in its own fresh process on its own empty cache (as
the
two workers of a first ``vqtam paper`` run them), CPU seconds per kernel from numba's
``numba:compile`` events (exclusive of the kernels compiled inside it), then the groups once
more on the cache they wrote::

    PYTHONPATH=src python benchmarks/bench_compile.py --study

``--baseline SRC`` also measures another source tree (e.g. ``git archive main src | tar -x
-C /tmp/main``) cold, in the same minute (baseline and this tree alternate, each with its own
empty cache), and prints both CPU columns.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

COLD_TARGET_S = 5.0

_PROBE = r"""
import json, time
out = {}
def timed(name, fn):
    w, c = time.perf_counter(), time.process_time()
    r = fn()
    out[name] = (time.perf_counter() - w, time.process_time() - c)
    return r
np = timed("import numpy", lambda: __import__("numpy"))
vqtam = timed("import vqtam", lambda: __import__("vqtam"))
rng = np.random.default_rng(0)
t = np.linspace(0.0, 2.0 * np.pi, 25)
q = np.column_stack([np.sin(t), np.sin(t) * np.cos(t)])
m = timed("first online fit (winner)",
          lambda: vqtam.TrajectoryModel(memory=2, n_iter=200, random_state=0).fit(q, cyclic=True))
timed("first predict_next", lambda: m.predict_next(q[:2]))
timed("first fast_path() (winner)", lambda: m.fast_path())
X = rng.random((3000, 18))
timed("first batch VQTAM.fit", lambda: vqtam.VQTAM((5, 5), algorithm="batch", n_iter=3,
      winner_mask=np.ones(18), random_state=0).fit(X[:, :12], X[:, 12:]))
from vqtam.som import pruned
pruned.PRUNE_BELOW = 2.0  # the pruned pass, as smooth data (delay vectors) would choose it
timed("first pruned batch VQTAM.fit", lambda: vqtam.VQTAM((8, 8), algorithm="batch", n_iter=2,
      random_state=0).fit(X[:, :12], X[:, 12:]))
for output in ("llm", "ksom"):
    mo = timed(f"first online fit ({output})", lambda: vqtam.TrajectoryModel(
        memory=2, output=output, n_neurons=20, n_iter=200, random_state=0).fit(q, cyclic=True))
    timed(f"first fast_path() ({output})", lambda: mo.fast_path())
import sys
from numba.core.registry import CPUDispatcher
multi = {}
for name, mod in list(sys.modules.items()):
    if name.startswith("vqtam"):
        for attr, obj in vars(mod).items():
            if isinstance(obj, CPUDispatcher) and len(obj.signatures) > 1:
                multi[f"{name}.{attr}"] = [str(s) for s in obj.signatures]
print(json.dumps({"times": out, "multi": multi}))
"""


_STUDY_PROBE = r"""
import json, sys, time
from numba.core import event
cpu, stack = {}, []
class Listener(event.Listener):
    def on_start(self, ev):
        stack.append(time.process_time())
    def on_end(self, ev):
        t0 = stack.pop()
        dt = time.process_time() - t0
        d = ev.data["dispatcher"]
        name = f"{d.py_func.__module__}.{d.py_func.__name__}"
        cpu[name] = cpu.get(name, 0.0) + dt
        for i in range(len(stack)):  # exclusive: the caller's time without this kernel's
            stack[i] += dt
event.register("numba:compile", Listener())
from vqtam.study.runner.precompile import compile_group
t0 = time.process_time()
compile_group(sys.argv[1])
print(json.dumps({"group": time.process_time() - t0, "kernels": cpu}))
"""


def _study(groups) -> int:
    rows, totals = [], {}
    with tempfile.TemporaryDirectory(prefix="vqtam-numba-study-") as root:
        for group in groups:
            cache = os.path.join(root, group)
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            runs = []
            for _ in range(2):  # cold, then warm on the cache the cold run wrote
                done = subprocess.run(
                    [sys.executable, "-c", _STUDY_PROBE, group],
                    env=env,
                    check=True,
                    capture_output=True,
                    text=True,
                )
                runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
            totals[group] = (runs[0]["group"], runs[1]["group"])
            for name, sec in sorted(runs[0]["kernels"].items(), key=lambda kv: -kv[1]):
                rows.append((group, name, sec))
    print("| group | kernel | compile CPU (cold) |")
    print("|---|---|---|")
    for group, name, sec in rows:
        print(f"| {group} | {name} | {sec:.2f} s |")
    print()
    for group, (cold, warm) in totals.items():
        print(f"group {group}: {cold:.2f} s CPU cold, {warm:.2f} s warm (imports excluded)")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    return 0


def _run(cache_dir: str, src: str | None = None) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    done = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, check=True, capture_output=True, text=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="SRC", help="another source tree, measured cold")
    parser.add_argument(
        "--study", action="store_true", help="the paper study's kernel groups, per kernel"
    )
    args = parser.parse_args(argv)
    if args.study:
        from vqtam.study.runner.precompile import GROUPS

        return _study(GROUPS)
    base = None
    with tempfile.TemporaryDirectory(prefix="vqtam-numba-cache-") as cache:
        if args.baseline:
            with tempfile.TemporaryDirectory(prefix="vqtam-numba-base-") as other:
                base = _run(other, args.baseline)["times"]
        probe = _run(cache)
        warm = _run(cache)["times"]
    cold = probe["times"]
    head = "| first call | cold wall | cold CPU | warm wall | warm CPU |"
    if base is not None:
        head += " baseline cold CPU |"
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for key in cold:
        (cw, cc), (ww, wc) = cold[key], warm[key]
        row = f"| {key} | {cw:.3f} s | {cc:.3f} s | {ww:.3f} s | {wc:.3f} s |"
        if base is not None:
            row += f" {base[key][1]:.3f} s |" if key in base else " - |"
        print(row)
    tot = [sum(v[i] for v in d.values()) for d in (cold, warm) for i in (0, 1)]
    row = f"| total | {tot[0]:.2f} s | {tot[1]:.2f} s | {tot[2]:.2f} s | {tot[3]:.2f} s |"
    if base is not None:
        row += f" {sum(v[1] for v in base.values()):.2f} s |"
    print(row)
    imports = sum(cold[k][1] for k in cold if k.startswith("import"))
    print()
    print(f"first calls alone (CPU, without the imports): {tot[1] - imports:.2f} s")
    for name, sigs in probe["multi"].items():
        print(f"compiled {len(sigs)} times: {name}: " + "; ".join(sigs))
    met = "met" if tot[1] <= COLD_TARGET_S else "not met"
    print(f"target: cold start <= {COLD_TARGET_S:.0f} s for every first call together "
          f"(CPU time, imports included): {tot[1]:.2f} s, {met}")  # fmt: skip
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
