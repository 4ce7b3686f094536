"""Friction at the object contact (beyond the paper): the study of ``reproduce`` and its cost.

Runs :func:`frictionwrench.studies.object_friction.object_friction` on Table I (mu_o = 0, 0.2,
0.5, 1; scenarios 1 and 3 on the 784 configurations, exact; scenario 2 sampled on the 10 x 10
sub-grid), prints its summary, and times scenario 2 on all 784 configurations for one mu_o (the
cost that made the study use the sub-grid), beside the frictionless scenario 2 sweep. Also the
mixed box-and-cone solve per problem against the box LCP on the frictionless task. Writes
``benchmarks/results/object_friction.md``. Run: ``python benchmarks/object_friction.py``.
"""

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report  # noqa: E402

from frictionwrench import ContactSystem, load_problem, solve_contact  # noqa: E402
from frictionwrench.studies.object_friction import object_friction, object_friction_summary  # noqa: E402
from frictionwrench.studies.sweep import sweep  # noqa: E402


def main():
    problem = load_problem("reyes2017")
    lines = ["# Friction at the object contact over Table I", "", machine_report(),
             f"Load average at the start (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}.", ""]
    t0 = time.perf_counter()
    study = object_friction(problem)
    total = time.perf_counter() - t0
    lines += [f"The study as `reproduce` runs it: {total:.1f} s (per sweep: the last column).", ""]
    lines += object_friction_summary(study) + [""]
    t0 = time.perf_counter()
    sweep(problem, 2)
    frictionless = time.perf_counter() - t0
    t0 = time.perf_counter()
    full = sweep(problem.with_task(problem.task.with_mu_object(0.5)), 2)
    with_friction = time.perf_counter() - t0
    sub = study.sweeps[2, 0.5]
    idx = [int(np.flatnonzero(np.all(full.joints_deg == j, axis=1))[0]) for j in sub.joints_deg]
    dev = max(np.max(np.abs(full.psi_max[idx] / sub.psi_max - 1)), np.max(np.abs(full.omega_max[idx] / sub.omega_max - 1)))
    lines += ["## Scenario 2 on all 784 configurations", "",
              f"Frictionless sweep {frictionless:.1f} s; with mu_o = 0.5 (box-and-cone solves) {with_friction:.1f} s "
              f"({with_friction / frictionless:.0f} times); on the sub-grid's 100 configurations the two sweeps agree "
              f"to {dev:.1e} (relative).", ""]
    # one solve: box LCP (frictionless) against the mixed solve (mu_o = 0.5), 10^4 torques at once
    rng = np.random.default_rng(0)
    q = problem.task.snake.configuration(np.radians(problem.example_deg))
    tau = rng.normal(size=(10_000, 2))
    rows = []
    for mu in (0.0, 0.5):
        system = ContactSystem.assemble(problem.task.with_mu_object(mu), q, 2)
        solve_contact(system, tau[:10])
        t0 = time.perf_counter()
        sol = solve_contact(system, tau)
        dt = time.perf_counter() - t0
        rows.append(f"| {mu:g} | {sol.solver} | {1e6 * dt / len(tau):.1f} | {np.max(sol.kkt_residual):.1e} |")
    lines += ["## One configuration, 10^4 torques in one call (scenario 2, Fig. 1's configuration)", "",
              "| mu_o | solver | us per torque | largest natural-map error |", "|---|---|---|---|"] + rows + [""]
    text = "\n".join(lines) + "\n"
    out = Path(__file__).parent / "results" / "object_friction.md"
    out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
