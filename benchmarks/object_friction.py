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
from _machine import machine_report, publish  # noqa: E402

from frictionwrench import ContactSystem, load_problem, solve_contact  # noqa: E402
from frictionwrench.studies.object_friction import object_friction, object_friction_summary  # noqa: E402
from frictionwrench.studies.sweep import sweep  # noqa: E402


def uniqueness(rng, tasks=20, torques=20):
    """Lemke's failures and several solutions on random 5-link snakes with two object contacts (links
    1, 3) and an obstacle (link 5), scenario 2: Lemke on every problem, enumeration of every pattern."""
    from frictionwrench import Contact, PushingTask, RigidObject, Snake
    from frictionwrench.solvers.mixed import solve_mixed

    rows = []
    for mu in (0.3, 1.0, 3.0):
        counts = {"lemke failed": 0, "one solution": 0, "several": 0, "none": 0, "lemke = smallest": 0}
        for _ in range(tasks):
            lengths = rng.uniform(0.08, 0.3, 5)
            snake = Snake(lengths, rng.uniform(0.5, 2, 5), rng.uniform(0.001, 0.01, 5))
            obj = RigidObject(rng.uniform(2, 50), rng.uniform(0.05, 0.5), (rng.uniform(-0.05, 0.05), 0.1))
            task = PushingTask(snake, obj, mu=0.3, contacts=(Contact(0, mu=mu), Contact(2, mu=mu),
                                                             Contact(4, side=-1, touches="obstacle", mu=mu)))
            q = snake.configuration(rng.uniform(-2.3, 2.3, 4))
            s = ContactSystem.assemble(task, q, 2)
            c = s.c(rng.normal(scale=3.0, size=(torques, 4)))
            lam_l, err_l, st_l = solve_mixed(s.D[None], c, s.lo[None], s.hi[None], *s.cones)
            lam_e, err_e, st_e = solve_mixed(s.D[None], c, s.lo[None], s.hi[None], *s.cones, solver="enumerate")
            for k in range(torques):
                counts["lemke failed"] += not err_l[k] <= 1e-10
                counts["one solution"] += st_e[k] == "solved"
                counts["several"] += st_e[k].startswith("solved: one of")
                counts["none"] += not st_e[k].startswith("solved")
                counts["lemke = smallest"] += bool(np.allclose(lam_l[k], lam_e[k], rtol=1e-8, atol=1e-10))
        rows.append(f"| {mu:g} | {tasks * torques} | " + " | ".join(str(v) for v in counts.values()) + " |")
    return ["## Uniqueness on random snakes (scenario 2, two object contacts and an obstacle)", "",
            "Random 5-link snakes (links 0.08-0.3 m, 0.5-2 kg), objects 2-50 kg, 20 configurations x 20 torques "
            "per mu; every contact with friction mu. Lemke's method with the pattern solve against the enumeration "
            "of every state pattern (4^3 x 3^2 = 576).", "",
            "| mu | problems | Lemke failed | one solution | several solutions | no solution "
            "| Lemke's = the smallest |",
            "|---|---|---|---|---|---|---|"] + rows + [""]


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
    dev = max(np.max(np.abs(full.psi_max[idx] / sub.psi_max - 1)),
              np.max(np.abs(full.omega_max[idx] / sub.omega_max - 1)))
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
    lines += uniqueness(rng)
    publish(lines, "object_friction")


if __name__ == "__main__":
    main()
