"""Time to compute each kind of wrench set for the case study's Fig. 1 configuration.

Medians of repeated calls (the contact system assembled once per scenario, outside the
timing), each set checked against an independent value in the same run: ellipsoid
maxima against ``maxima(system, method="eigen")``, polytope vertices attained by box-LCP solves, the
static support in the normal direction against a HiGHS linear program. Writes
``benchmarks/results/wrenchsets_time.md``. Run: ``python benchmarks/wrenchsets_time.py``.
"""

import sys
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, median_time, publish  # noqa: E402

import frictionwrench as fw  # noqa: E402



def static_lp(s, tau_max, d):
    n_a = s.C.shape[1]
    bounds = [(-tau_max, tau_max)] * n_a + [(None if np.isinf(a) else a, None if np.isinf(b) else b)
                                            for a, b in zip(s.lo, s.hi)]
    res = linprog(-np.concatenate([np.zeros(n_a), s.G.T @ d]), A_eq=np.hstack([s.B, -s.J_s.T]),
                  b_eq=np.zeros(s.B.shape[0]), bounds=bounds, method="highs")
    return -res.fun


def main(repeat=21):
    task = fw.load_problem("reyes2017").task
    q = task.snake.configuration(np.radians([-135, -135]))
    systems = {s: fw.ContactSystem.assemble(task, q, s) for s in (1, 2, 3)}
    rows = []
    for s in (1, 3):
        sys_ = systems[s]
        t, E = median_time(lambda: fw.compute_ellipsoid(sys_, "object-wrench"), repeat, warmup=True)
        err = abs(E.max_norm2(np.linalg.inv(sys_.I_obj)) / fw.maxima(sys_, method="eigen").omega_max - 1)
        rows.append((f"ellipsoid, object-wrench, scenario {s}", t, f"dimension {E.dimension}",
                     f"max ||w||^2 vs Omega_max: rel. diff {err:.1e}"))
    for tau_max in (0.05, 0.3):
        for s in (1, 2, 3):
            sys_ = systems[s]
            t, T = median_time(lambda: fw.compute_torque_polytope(sys_, tau_max=tau_max, map="lambda"), repeat, warmup=True)
            sol = fw.solve_contact(sys_, T.attaining_torques())
            err = np.abs(sol.lam - T.hull.vertices).max()
            rows.append((f"torque polytope, lambda, tau_max {tau_max} N m, scenario {s}", t,
                         f"{len(T.union.pieces)} patterns, {len(T.hull.vertices)} hull vertices",
                         f"vertices vs box LCP at their torques: {err:.1e} N"))
    for s in (1, 2, 3):
        sys_ = systems[s]
        t, P = median_time(lambda: fw.compute_static_polytope(sys_, tau_max=0.05), repeat, warmup=True)
        d = sys_.G[:, 0]
        err = abs(P.support(d) - static_lp(sys_, 0.05, d))
        rows.append((f"static polytope, object-wrench, tau_max 0.05 N m, scenario {s}", t,
                     f"dimension {P.dimension}", f"support along G_c vs HiGHS LP: {err:.1e} N"))
    lines = ["# Wrench sets: time for the Fig. 1 configuration (joints -135, -135 deg)", "",
             machine_report(("numpy", "scipy", "pycddlib-standalone")), "",
             f"Median of {repeat} calls each (the contact system assembled beforehand).", "",
             "| set | median time | size | check |", "|---|---|---|---|"]
    lines += [f"| {name} | {t * 1e3:.2f} ms | {size} | {check} |" for name, t, size, check in rows]
    publish(lines, "wrenchsets_time")


if __name__ == "__main__":
    main()
