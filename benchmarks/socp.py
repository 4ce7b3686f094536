"""Ground friction as cone programs (issue 25): the exact solver against Clarabel and cvxpy, side by side.

Per snake of 3, 5 and 9 links (uniform links of 0.15 m and 1 kg, the paper's object of 100 kg, one
random configuration each) with a ``coulomb`` and a ``limit-surface`` ground on every link
(``mu_lat = 0.1``, ``mu_long = 0.05``), torques uniform in ``|tau_i| <= tau_max``: 1 N m (nearly every
link slides) and 0.1 N m (sticking and sliding links mixed). ``exact`` solves a batch of ``N`` torques
in one call, with one thread and with the default threads; Clarabel called directly (set up once per
configuration, updated per torque: ``solver="clarabel"``) and cvxpy (clarabel, scs; compiled once, DPP)
solve the first torques of the batch one at a time, and their time per problem is extrapolated from
those (stated in the table). Accuracy: every answer judged by frictionwrench's residual; agreement with
``exact`` as ``max |w - w_exact|`` over the largest of the row's terms. Writes
``benchmarks/results/socp.md``. Run: ``python benchmarks/socp.py`` (``--quick`` for a short run).
"""

import argparse
import os
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))
from _machine import machine_report, publish, revision  # noqa: E402

from frictionwrench import PushingTask, RigidObject, Snake, load_problem, sweep  # noqa: E402
from frictionwrench.contact import ContactSystem  # noqa: E402
from frictionwrench.model.ground import Ground  # noqa: E402
from frictionwrench.solvers import kernels  # noqa: E402
from frictionwrench.solvers.socp import solve_socp  # noqa: E402

TARGET = 50.0  #: the issue's target: exact at least 50x faster per problem than Clarabel


def program(n_links, model, seed):
    rng = np.random.default_rng(seed)
    task = PushingTask(Snake.uniform(n_links, 0.15, 1.0, 0.002), RigidObject(100.0, 0.2),
                       ground=Ground(model, 0.05, 0.1))
    q = task.snake.configuration(rng.uniform(-1.5, 1.5, n_links - 1))
    S = ContactSystem.assemble(task, q, 2)
    return rng, S.D, S.C, S.c_ext, S.lo, S.hi, S.blocks, S.semi_axes


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def agreement(res, ref, D, c):
    terms = np.abs(c) + np.abs(np.nan_to_num(ref.lam)) @ np.abs(D).T
    ok = res.success & ref.success
    if not ok.any():
        return np.nan
    return float((np.abs(res.w - ref.w).max(axis=1) / terms.max(axis=1))[ok].max())


def rows_for(n_links, model, tau_max, N, peers, seed):
    rng, D, C, c_ext, lo, hi, blocks, s = program(n_links, model, seed)
    c = rng.uniform(-tau_max, tau_max, (N, C.shape[1])) @ C.T + c_ext
    solve_socp(D, c[:50], lo, hi, blocks, s)   # (compiled or loaded from the cache, outside the timing)
    previous = kernels.set_threads(1)
    try:
        t1, ref = timed(lambda: solve_socp(D, c, lo, hi, blocks, s))
    finally:
        kernels.set_threads(previous)
    tn, _ = timed(lambda: solve_socp(D, c, lo, hi, blocks, s))
    paths = np.bincount(ref.extras["path"], minlength=6) / N
    out = [dict(solver="exact (1 thread)", n=N, us=1e6 * t1 / N, res=float(np.nanmax(ref.residual)),
                fail=int((~ref.success).sum()), agree="reference", paths=paths),
           dict(solver=f"exact ({kernels.current().threads()} threads)", n=N, us=1e6 * tn / N, res=float(np.nanmax(ref.residual)),
                fail=int((~ref.success).sum()), agree="reference", paths=None)]
    for name, count in peers:
        sub = c[:count]
        solve_socp(D, sub[:2], lo, hi, blocks, s, solver=name)   # (cvxpy compiles its problem once)
        t, res = timed(lambda: solve_socp(D, sub, lo, hi, blocks, s, solver=name))
        ref_sub = solve_socp(D, sub, lo, hi, blocks, s)
        out.append(dict(solver=name, n=count, us=1e6 * t / count, res=float(np.nanmax(res.residual)),
                        fail=int((~res.success).sum()), agree=agreement(res, ref_sub, D, sub), paths=None))
    return D.shape[0], out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="10^3 torques, fewer for the peers (no file written)")
    args = parser.parse_args()
    big = 1000 if args.quick else 100_000
    mixed = 1000 if args.quick else 10_000
    peers = [("clarabel", 50 if args.quick else 400), ("cvxpy-clarabel", 20 if args.quick else 100),
             ("cvxpy-scs", 20 if args.quick else 100)]
    load = os.getloadavg()[0]
    versions = ", ".join(f"{p} {metadata.version(p)}" for p in ("clarabel", "cvxpy", "scs"))
    lines = ["# Ground friction as cone programs: the exact solver against Clarabel and cvxpy", "",
             machine_report() + f"; {versions}; numba threads {kernels.current().threads()}; load average at start "
             f"{load:.1f} (the machine is shared); frictionwrench {revision(Path(__file__).parent.parent)}", "",
             __doc__.split("\n\n")[1].replace("\n", " "), "",
             "`exact` solves all N torques of a configuration in one call; the peers solve the first `problems` of them "
             "one per call, and their µs per problem is that of those (extrapolated to N). `paths`: the share of "
             "`exact`'s problems solved from the previous problem's states / from every ball sticking / through the "
             "regularized search / through the barrier method / by proximal-point steps / by the Newton polish "
             "(docs/socp.md).", ""]
    summary = []
    seed = 25
    for tau_max, N in ((1.0, big), (0.1, mixed)):
        for n_links in (3, 5, 9):
            for model in ("coulomb", "limit-surface"):
                seed += 1
                n, rows = rows_for(n_links, model, tau_max, N, peers, seed)
                lines += [f"## {n_links} links, `{model}` (n = {n}), |tau| <= {tau_max:g} N m, N = {N}", "",
                          "| solver | problems | µs/problem | × exact (1 thread) | max rel. residual | failures "
                          "| max w disagreement |", "|---|---|---|---|---|---|---|"]
                base = rows[0]["us"]
                for r in rows:
                    agree = r["agree"] if isinstance(r["agree"], str) else f"{r['agree']:.1e}"
                    lines.append(f"| {r['solver']} | {r['n']} | {r['us']:.3g} | {r['us'] / base:.3g} | {r['res']:.1e} "
                                 f"| {r['fail']} | {agree} |")
                p = rows[0]["paths"]
                lines += ["", "paths of `exact`: " + " / ".join(f"{v:.4f}" for v in p), ""]
                clar = next(r for r in rows if r["solver"] == "clarabel")["us"]
                ratio = clar / base
                summary.append(f"| {n_links} | {model} | {tau_max:g} | {base:.3g} | {clar:.3g} | {ratio:.3g} | "
                               f"{'met' if ratio >= TARGET else 'not met'} |")
                print("\n".join(lines[-len(rows) - 6:]), flush=True)
    lines += ["## Summary: the target (exact at least 50x faster per problem than Clarabel, one thread each)", "",
              "| links | ground | tau_max (N m) | exact µs/problem | clarabel µs/problem | ratio | target |",
              "|---|---|---|---|---|---|---|"] + summary + [""]
    lines += sweep_ratio(args.quick)
    publish(lines, "socp", write=not args.quick)


def sweep_ratio(quick):
    """The issue's second target: a scenario 2 sweep with a ``coulomb`` ground at most 5x the cost per
    configuration of the wheel model (Table I's robot, one process, the default maxima of each)."""
    step = 90.0 if quick else 30.0
    rows = ["## Sweep cost per configuration: a coulomb ground against the wheels (target <= 5x)", "",
            f"Table I's robot, grid -135..135 deg step {step:g} deg, scenario 2, one process, each with its default "
            "maxima method (wheels: `piecewise`; ground: `lipschitz`, certified bounds to 1e-3 within 20,000 solves). "
            "Median of 3 runs.", "",
            "| problem | method | configurations | s per configuration | × wheels |", "|---|---|---|---|---|"]
    base = None
    for name in ("reyes2017", "reyes2017_coulomb", "reyes2017_limit_surface"):
        problem = load_problem(name)
        grid = np.arange(-135.0, 135.0 + 1e-9, step)
        sweep(problem, 2, grid_deg=grid, workers=1)                    # (compiled code loaded outside the timing)
        times, result = [], None
        for _ in range(3):
            t, result = timed(lambda: sweep(problem, 2, grid_deg=grid, workers=1))
            times.append(t / len(result))
        per = float(np.median(times))
        base = base or per
        rows.append(f"| {name} | {result.method} | {len(result)} | {per:.4g} | {per / base:.3g} |")
        print(rows[-1], flush=True)
    return rows + [""]


if __name__ == "__main__":
    main()
