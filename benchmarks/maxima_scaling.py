"""Scenario 2 maxima for 2..5 joints: piecewise branch and bound against today's sampled method.

Snakes: the case study (reyes2017, 2 joints), its 4-joint variant (reyes2017_4joint) and
3- and 5-joint snakes with the same links (``task.with_(snake=Snake.uniform(n, ...))``).
Configurations: seeded random joint angles in [-135, 135] deg (4 joints: half of them a
seeded subset of the 30-deg grid). Methods, timed on the same configurations:
``piecewise_maxima`` (defaults, no per-joint setting) and the method ``"sampled"`` with the
per-joint-count settings the sweep used before (``TUNED``, version 0.1's ``SAMPLING`` table;
the defaults where it had none).

Reference per configuration and metric: the largest of (a) dense samples (``DENSE``
points per configuration: uniform on the sphere for Psi, in the ball and on the sphere
for Omega), each of the best ``POLISHED`` samples then climbed by the exact local ascent
of ``piecewise`` (region quadratics with kinks, every step checked by a box LCP), and
(b) the values of both methods (so every error is a deficit >= 0). Every dense sample and
the reference must lie below the certified upper bound (counted in the table).

Run: ``python benchmarks/maxima_scaling.py [configurations per snake]``; writes
``benchmarks/results/maxima_scaling.md``.
"""

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish  # noqa: E402

import frictionwrench as fw  # noqa: E402
from frictionwrench.metrics import MaximaProblem  # noqa: E402
from frictionwrench.metrics import piecewise as pw  # noqa: E402
from frictionwrench.model.snake import Snake  # noqa: E402

#: the sweep's scenario 2 settings per number of joints before the piecewise method (version 0.1)
TUNED = {
    2: {"n_directions": 60, "n_radii": 3, "refine": 2, "min_step": 1e-8, "polish_iterations": 60},
    4: {"n_directions": 64, "n_radii": 1, "refine": 3, "polish": 1, "min_step": 1e-3, "polish_iterations": 16,
        "ascent_iterations": 4},
}

DENSE = 20000
POLISHED = 24


def snakes():
    base = fw.load_problem("reyes2017").task
    four = fw.load_problem("reyes2017_4joint")
    s = base.snake
    make = lambda n: base.with_(snake=Snake.uniform(n + 1, s.lengths[0], s.masses[0], s.inertias[0]))  # noqa: E731
    return [(2, base, None), (3, make(3), None), (4, four.task, four.grid()), (5, make(5), None)]


def configurations(n, grid, count, rng):
    joints = rng.uniform(-135, 135, (count, n))
    if grid is not None:
        pick = np.sort(rng.choice(len(grid), count // 2, replace=False))
        joints[: count // 2] = grid[pick]
    return np.hstack([np.zeros((count, 3)), np.radians(joints)])


def arrays(task, q):
    b = fw.ContactSystem.assemble(task, q, 2)
    return (b.D, b.C, b.c_ext, b.lo, b.hi, b.G, b.I_obj, b.W, np.asarray(task.external_wrench, dtype=float)), b


def dense_reference(args, rng):
    """(reference values (K,) per metric, largest dense sample per metric) by sampling and polishing."""
    prob = pw.Region(MaximaProblem(*args), "exact")
    K, m = prob.K, prob.m
    out, samples = {}, {}
    for which in (0, 1):
        x = rng.normal(size=(K, DENSE, m))
        x /= np.linalg.norm(x, axis=2, keepdims=True)
        if which == 1:   # half in the ball, uniform in volume
            x[:, DENSE // 2:] *= rng.uniform(size=(K, DENSE - DENSE // 2, 1)) ** (1 / m)
        k = np.repeat(np.arange(K), DENSE)
        f = np.empty(K * DENSE)
        lam = np.empty((K * DENSE, prob.n))
        act = np.empty((K * DENSE, prob.n), dtype=np.int8)
        for s in range(0, K * DENSE, 200000):
            f[s:s + 200000], lam[s:s + 200000], act[s:s + 200000] = prob.evaluate(which, k[s:s + 200000],
                                                                                 x.reshape(-1, m)[s:s + 200000])
        fs = f.reshape(K, DENSE)
        samples[which] = fs.max(axis=1)
        top = np.argsort(-fs, axis=1)[:, :POLISHED] + np.arange(K)[:, None] * DENSE
        top = top.reshape(-1)
        _, af, _, _ = pw._ascend(prob, which, k[top], x.reshape(-1, m)[top], f[top], lam[top], act[top],
                                 ball=which == 1, done_at=np.full(K, np.inf))
        out[which] = af.reshape(K, POLISHED).max(axis=1)
    return out, samples


def main():
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    rng = np.random.default_rng(2026)
    load = os.getloadavg()
    rows = []
    cost = {}
    for n, task, grid in snakes():
        q = configurations(n, grid, count, rng)
        args, batch = arrays(task, q)
        pw.piecewise_maxima(*[a[:2] for a in args[:6]], args[6], args[7][:2], args[8])   # compile
        t0, c0 = time.perf_counter(), time.process_time()
        new = pw.piecewise_maxima(*args)
        t_new, c_new = time.perf_counter() - t0, time.process_time() - c0
        settings = TUNED.get(n, {})
        t0, c0 = time.perf_counter(), time.process_time()
        old = fw.maxima(batch, method="sampled", **settings)
        t_old, c_old = time.perf_counter() - t0, time.process_time() - c0
        ref, samples = dense_reference(args, np.random.default_rng(n))
        cost[n] = 1e3 * t_new / count
        for which, metric in ((0, "psi_max"), (1, "omega_max")):
            best = np.maximum.reduce([ref[which], getattr(new, metric), getattr(old, metric)])
            upper = getattr(new, metric + "_upper")
            for label, got, ub, t, c, ev in (
                    ("piecewise", getattr(new, metric), upper, t_new, c_new, new.evaluations.mean()),
                    ("sampled " + (str(settings) if settings else "(defaults)"), getattr(old, metric), None,
                     t_old, c_old, old.evaluations)):
                err = (best - got) / best
                row = [n, count, label, metric, f"{err.max():.2e}", f"{np.median(err):.1e}",
                       int(np.sum(err > 1e-6)), f"{np.median((ub - got) / got):.1e}" if ub is not None else "-",
                       f"{np.max((ub - got) / got):.1e}" if ub is not None else "-",
                       int(np.sum((ub < best) | (ub < samples[which]))) if ub is not None else "-",
                       f"{ev:.0f}", f"{1e3 * t / count:.2f}", f"{1e3 * c / count:.2f}"]
                rows.append(row)
                print(*row, sep=" | ", flush=True)
    lines = ["# Scenario 2 maxima for 2..5 joints: piecewise branch and bound vs sampled", "",
             machine_report(), f"Load average at the start (1, 5, 15 min): {load[0]:.2f}, {load[1]:.2f}, "
             f"{load[2]:.2f} (2 cores shared with other jobs: wall times are noisy, CPU times include the "
             "LCP kernel's threads)", "",
             f"Command: `python benchmarks/maxima_scaling.py {count}`. Reference: the largest of {DENSE} dense "
             f"samples per configuration and metric with the best {POLISHED} climbed by the exact local ascent, "
             "and both methods' values. Error: (reference - value) / reference. Gap: (upper bound - value) / "
             "value. 'bound < ref': configurations whose certified upper bound lies below the reference or "
             "below a dense sample (must be 0).", "",
             "| joints | configurations | method | metric | max error | median error | error > 1e-6 | "
             "median gap | max gap | bound < ref | LCPs / configuration | ms / configuration (wall) | "
             "ms / configuration (CPU) |", "|" + "---|" * 13]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in rows]
    lines += ["", "Cost of piecewise relative to 2 joints (wall): "
              + ", ".join(f"{n} joints {cost[n] / cost[2]:.2f}x" for n in sorted(cost))]
    publish(lines, "maxima_scaling")


if __name__ == "__main__":
    main()
