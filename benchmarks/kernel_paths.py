"""The ``exact`` kernel's compile time and batch speed, this tree against another (issue 14).

For each source tree (``--compare DIR``: e.g. the tree before a change, ``git archive <commit> |
tar -x -C DIR``), alternately, a fresh process with an empty ``NUMBA_CACHE_DIR`` times the first
batch of each ``n`` (compiling), then a second process with that cache times the first batch
again (loading) and the median of ``--repeat`` batches of ``N`` problems per ``n`` and ``N``
(warm speed). In a tree with ``Budgets.unroll_after`` (``_dispatch.UNROLL_AFTER`` before; rent or buy between the generic kernel
and the one compiled per ``n``) the cold process then compiles the version for each ``n`` of
``UNROLL_NS`` (the price of buying it), and the warm one times both versions, serially, at
each of those ``n``: their difference per unit of ``N (n + 2)^2`` against that compile time
gives the break-even work, the basis of ``unroll_after``; the other warm tables of such a tree
time the generic version, a process's choice below that work. The problems: random positive definite ``D`` shared by blocks of 64 problems,
boxes ``[-1, 1]`` (the first row ``[0, inf)``), ``c`` normal: a mix of free and bound rows like
the case study's. Calls ``frictionwrench.solvers.exact.Exact().solve``, which both trees have.
Prints a markdown table with the machine and load; ``--write`` writes
``benchmarks/results/kernel_paths.md``.

Run: ``python benchmarks/kernel_paths.py --compare DIR [--write]``.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, median_time, publish  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NS = (3, 5, 9)
UNROLL_NS = (1, 3, 5, 9)
UNROLL_BATCH = 65536  #: problems per timed batch of the generic / unrolled comparison
SIZES = (64, 1024, 8192, 65536, 524288)
GROUP = 64


def problems(n, N, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(max(N // GROUP, 1), n, n))
    D = A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(n)
    lo, hi = -np.ones((1, n)), np.ones((1, n))
    lo[0, 0], hi[0, 0] = 0.0, np.inf
    return D, rng.normal(size=(N, n)) * 2, lo, hi


class Knobs:
    """The dispatch of a tree, either API: a ``solvers.kernels.Dispatch`` made current (this tree)
    or the module ``solvers._dispatch`` (trees before it). ``of_tree()`` is None in a tree without
    an interpreted path."""

    def __init__(self, target, new):
        self.t, self.new = target, new
        self.defaults = None if new else (target.threads, getattr(target, "_unrolled", None))

    @staticmethod
    def of_tree():
        try:
            from frictionwrench.solvers import kernels
            if hasattr(kernels, "Dispatch"):
                knobs = Knobs(kernels.Dispatch(), True)
                knobs.scope = kernels.using(knobs.t)  # (kept: the rest of this child process runs in it)
                knobs.scope.__enter__()
                return knobs
        except ImportError:
            pass
        try:
            from frictionwrench.solvers import _dispatch
        except ImportError:
            return None
        return Knobs(_dispatch, False)

    def get(self, budget):
        """``budget``: "interpreted", "unroll_after" or "parallel_min" (None where the tree has none)."""
        if self.new:
            return getattr(self.t.budgets, budget)
        return getattr(self.t, {"interpreted": "INTERPRETED_BUDGET", "unroll_after": "UNROLL_AFTER",
                                "parallel_min": "PARALLEL_MIN"}[budget], None)

    def set(self, budget, value):
        if self.new:
            setattr(self.t.budgets, budget, value)
        else:
            setattr(self.t, {"interpreted": "INTERPRETED_BUDGET", "parallel_min": "PARALLEL_MIN"}[budget], value)

    def threads(self, count):
        """Run large batches on ``count`` threads (None: the default)."""
        if self.new:
            self.t.budgets.threads = count
        else:
            self.t.threads = (lambda: count) if count else self.defaults[0]

    def version(self, unrolled):
        """Every later batch on the version compiled for its ``n`` (True), the generic one (False),
        or the dispatch's choice (None)."""
        if unrolled is not None:
            self.t._unrolled = lambda *a: unrolled
        elif self.new:
            vars(self.t).pop("_unrolled", None)
        else:
            self.t._unrolled = self.defaults[1]

    def interpret_all(self, on):
        """As if nothing were compiled or on disk, every batch interpreted (``on``); else back to compiled."""
        compiled = self.t.compiled if self.new else self.t._compiled
        on_disk = self.t.on_disk if self.new else self.t._on_disk
        if on:
            compiled.clear()
            self._cached, self.t.cached = self.t.cached, lambda *a: False
        else:
            self.t.cached = self._cached
        on_disk.clear()
        self.set("interpreted", 10 ** 12 if on else 0)

    def forced(self, unrolled):
        """Every later batch compiled (never interpreted), serially, on the version for its ``n``
        (``unrolled``) or on the generic one."""
        self.set("interpreted", 0)
        self.threads(1)
        self.version(unrolled)


def child(repeat, warm):
    from frictionwrench.solvers.exact import Exact

    solver = Exact()
    out = {"first": {}, "batch": {}}
    for n in NS:
        D, c, lo, hi = problems(n, 65536)
        t0 = time.perf_counter()
        solver.solve(D, c, lo, hi)  # a large batch: the compiled kernel in either tree
        out["first"][n] = time.perf_counter() - t0
    knobs = Knobs.of_tree()
    rent_or_buy = knobs is not None and knobs.get("unroll_after") is not None
    if rent_or_buy and not warm:  # the price of buying: compile each n's version (numba is warm)
        out["unroll_after"] = knobs.get("unroll_after")
        knobs.forced(True)
        for n in UNROLL_NS:
            D, c, lo, hi = problems(n, 64, seed=4)
            t0 = time.perf_counter()
            solver.solve(D, c, lo, hi)
            out.setdefault("compile", {})[n] = time.perf_counter() - t0
    if rent_or_buy and warm:  # the rent: generic against unrolled (both loaded), alternately
        budget = knobs.get("interpreted")
        for n in UNROLL_NS:
            D, c, lo, hi = problems(n, UNROLL_BATCH, seed=5)
            times = {True: [], False: []}
            for _ in range(repeat + 1):  # the first pair untimed (loading)
                for unrolled in (False, True):
                    knobs.forced(unrolled)
                    t0 = time.perf_counter()
                    solver.solve(D, c, lo, hi)
                    times[unrolled].append(time.perf_counter() - t0)
            out.setdefault("rent", {})[n] = [float(np.median(times[u][1:])) for u in (False, True)]
        knobs.set("interpreted", budget)
        knobs.threads(None)
        knobs.version(None)
    if warm:
        if knobs is not None:
            out["budget"] = knobs.get("interpreted")
        for n in NS:
            if knobs is not None:
                D, c, lo, hi = problems(n, 256, seed=2)
                knobs.interpret_all(True)
                out["interpreted"] = out.get("interpreted", {}) | {
                    n: median_time(lambda: solver.solve(D, c, lo, hi), repeat)[0] / 256}
                knobs.interpret_all(False)  # (the cache's answers above were faked)
                if rent_or_buy:  # the threads and batch tables: the generic version, the dispatch's
                    knobs.version(False)  # choice below unroll_after (the other: "rent")
                least = knobs.get("parallel_min")
                knobs.set("parallel_min", 1)
                for N in (4096, 8192, 65536):  # the threaded path against the serial one, both forced
                    D, c, lo, hi = problems(n, N, seed=3)
                    for label, count in (("serial", 1), ("threads", None)):
                        knobs.threads(count)
                        out.setdefault("threads", {})[f"{n},{N},{label}"] = median_time(
                            lambda: solver.solve(D, c, lo, hi), repeat, warmup=True)[0]
                knobs.set("parallel_min", least)
            for N in SIZES:
                D, c, lo, hi = problems(n, N, seed=1)
                out["batch"][f"{n},{N}"] = median_time(lambda: solver.solve(D, c, lo, hi), repeat, warmup=True)[0]
    print(json.dumps(out))


def run(source, cache, warm, repeat):
    env = dict(os.environ, PYTHONPATH=str(source), NUMBA_CACHE_DIR=str(cache))
    cmd = [sys.executable, __file__, "--child", "--repeat", str(repeat)] + (["--warm"] if warm else [])
    return json.loads(subprocess.run(cmd, check=True, env=env, capture_output=True, text=True).stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--compare", type=Path, help="a second source tree")
    ap.add_argument("--repeat", type=int, default=7, help="timed batches per n and N (median)")
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--warm", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args.repeat, args.warm)
    sources = {"this tree": ROOT} | ({"compared": args.compare.resolve()} if args.compare else {})
    loads = [os.getloadavg()[0]]
    res = {}
    for label, source in sources.items():
        with tempfile.TemporaryDirectory() as cache:
            cold = run(source, cache, False, args.repeat)
            warm = run(source, cache, True, args.repeat)
        res[label] = (cold, warm)
        loads.append(os.getloadavg()[0])
    labels = list(sources)
    lines = ["# The `exact` kernel: compile time and batch speed (`benchmarks/kernel_paths.py`)", "",
             machine_report(), f"NUMBA_NUM_THREADS {os.environ.get('NUMBA_NUM_THREADS', 'default')}; load average "
             f"(1 min) {min(loads):.2f} to {max(loads):.2f}.", "",
             *(f"- {label}: `{source}`" for label, source in sources.items()), "",
             f"First batch of 65536 problems per n in a fresh process (n = {', '.join(map(str, NS))} in that "
             "order; cold: compiling into an empty cache, warm: loading it), seconds:", "",
             "| n | " + " | ".join(f"{lb} cold | {lb} warm" for lb in labels) + " |",
             "|---|" + "---|---|" * len(labels)]
    for n in NS:
        lines.append(f"| {n} | " + " | ".join(f"{res[lb][0]['first'][str(n)]:.2f} | {res[lb][1]['first'][str(n)]:.3f}"
                                             for lb in labels) + " |")
    generic = [lb for lb in labels if "rent" in res[lb][1]]
    lines += ["", f"Warm batches, median of {args.repeat}, microseconds per problem"
              + (" (and the ratio this tree / compared)" if len(labels) > 1 else "")
              + (f"; {', '.join(generic)}: the generic kernel version, the dispatch's choice below "
                 "`Budgets.unroll_after` (the version per n: the rent-or-buy table)" if generic else "") + ":", "",
              "| n | N | " + " | ".join(labels) + (" | ratio |" if len(labels) > 1 else ""),
              "|---|---|" + "---|" * (len(labels) + (len(labels) > 1))]
    for n in NS:
        for N in SIZES:
            t = [res[lb][1]["batch"][f"{n},{N}"] / N * 1e6 for lb in labels]
            lines.append(f"| {n} | {N} | " + " | ".join(f"{v:.3f}" for v in t)
                         + (f" | {t[0] / t[1]:.2f} |" if len(t) > 1 else " |"))
    for label in labels:
        if "interpreted" in res[label][1]:
            budget = res[label][1]["budget"]
            lines += ["", f"{label}: the kernel interpreted (256 problems, median of {args.repeat}), ms per problem: "
                      + ", ".join(f"n = {n}: {res[label][1]['interpreted'][str(n)] * 1e3:.3f}" for n in NS)
                      + "; the budget of `Budgets.interpreted` (" + f"{budget} units of "
                      "N (n + 2)^2) is then " + ", ".join(
                          f"{budget / (n + 2) ** 2 * res[label][1]['interpreted'][str(n)]:.2f} s"
                          for n in NS) + " of interpretation, against the warm first batch above."]
        if "threads" in res[label][1]:
            t = res[label][1]["threads"]
            lines += ["", f"{label}: the same compiled kernel serially and in chunks on {os.cpu_count()} threads "
                      "(PARALLEL_MIN forced to 1), microseconds per problem:", "",
                      "| n | N | serial | threads | threads / serial |", "|---|---|---|---|---|"]
            for key in sorted({k.rsplit(",", 1)[0] for k in t}, key=lambda k: tuple(map(int, k.split(",")))):
                n, N = map(int, key.split(","))
                a, b = t[f"{key},serial"] / N * 1e6, t[f"{key},threads"] / N * 1e6
                lines.append(f"| {n} | {N} | {a:.3f} | {b:.3f} | {b / a:.2f} |")
        if "rent" in res[label][1]:
            after = res[label][0]["unroll_after"]
            lines += ["", f"{label}: rent or buy. The generic kernel against the version compiled for each n "
                      f"(serial batches of {UNROLL_BATCH} problems, both loaded, alternately, median of "
                      f"{args.repeat}), and the time to compile that version in a process where the generic one is "
                      "compiled (numba warm): break-even = compile time / extra time, the generic work that costs "
                      "as much as compiling, in units of N (n + 2)^2 and in problems.", "",
                      "| n | generic µs/problem | unrolled µs/problem | generic / unrolled | extra ns per unit "
                      "| compile s | break-even units | break-even problems |", "|---|---|---|---|---|---|---|---|"]
            for n in UNROLL_NS:
                g, u = (t / UNROLL_BATCH for t in res[label][1]["rent"][str(n)])
                extra = (g - u) / (n + 2) ** 2
                comp = res[label][0]["compile"][str(n)]
                even = comp / extra if extra > 0 else float("inf")
                lines.append(f"| {n} | {g * 1e6:.3f} | {u * 1e6:.3f} | {g / u:.2f} | {extra * 1e9:.2f} | {comp:.2f} "
                             f"| {even:.2g} | {even / (n + 2) ** 2:.2g} |")
            lines += ["", f"`Budgets.unroll_after` = {after:.2g} units: n = "
                      + ", ".join(f"{n}: {after / (n + 2) ** 2:.2g}" for n in UNROLL_NS) + " problems."]
    publish(lines, "kernel_paths", args.write)


if __name__ == "__main__":
    main()
