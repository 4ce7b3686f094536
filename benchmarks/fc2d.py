"""Time and accuracy of every 2-D friction-contact backend (issue 12).

Problems: the five Siconos files in ``tests/data/fc2d-siconos`` and synthetic chains of rigid
bodies (``tests/helpers.py::random_friction_contact``: ``M = J M_b^-1 J^T``, random velocities)
with 2000 and 5000 contacts. Every backend that applies solves each problem (``enumerate`` up to
6 contacts, ``lemke``'s dense tableau up to 700); the time is the median of up to 7 repeats after
one untimed call (numba compilation excluded), the error the natural-map error computed by
frictionwrench, beside Siconos' own test tolerance (1e-5). A second table times the exact backends
on random chains of 1 to 80 contacts (20 problems each up to 6 contacts, then 8), the measurement
behind the default's choice.

Writes ``benchmarks/results/fc2d.md``. Run: ``python benchmarks/fc2d.py`` (about two minutes).
"""

import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(Path(__file__).parent), str(ROOT / "tests")]
from _machine import machine_report, median_time, publish  # noqa: E402
from helpers import random_friction_contact  # noqa: E402

from frictionwrench import read_siconos_friction_contact, solve_friction_contact  # noqa: E402

SICONOS_TOL = 1e-5
DATA = ROOT / "tests" / "data" / "fc2d-siconos"
BACKENDS = [("default", None, {}), ("nsgs", "nsgs", {}), ("lemke", "lemke", {}), ("enumerate", "enumerate", {}),
            ("convex (clarabel)", "convex", {"engine": "clarabel"}), ("convex (cvxpy)", "convex", {"engine": "cvxpy"})]


def applies(solver, n):
    return not ((solver == "enumerate" and n > 6) or (solver == "lemke" and n > 700))


def timed(M, q, mu, solver, options):
    first = solve_friction_contact(M, q, mu, solver, **options)  # compiles / warms up
    repeats = int(np.clip(2.0 / max(first.seconds, 1e-6), 1, 7))
    seconds, res = median_time(lambda: solve_friction_contact(M, q, mu, solver, **options), repeats)
    return seconds, res


def problem_table():
    problems = [(f.name, read_siconos_friction_contact(f)) for f in sorted(DATA.glob("*.dat"))]
    rng = np.random.default_rng(2026)
    for n in (2000, 5000):
        M, q, mu = random_friction_contact(rng, n, mu=0.5)
        problems.append((f"synthetic chain, {n} contacts", type("P", (), {"M": M, "q": q, "mu": mu, "n_contacts": n})))
    lines = ["| problem | contacts | backend | time (s) | error | residual | success (residual <= 1e-10) | "
             "error <= 1e-5 (Siconos) | status |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, p in problems:
        for label, solver, options in BACKENDS:
            if not applies(solver, p.n_contacts):
                continue
            seconds, res = timed(p.M, p.q, p.mu, solver, options)
            used = f" ({res.solver})" if solver is None else ""
            lines.append(f"| {name} | {p.n_contacts} | {label}{used} | {seconds:.2e} | {res.error:.1e} | {res.residual:.1e} | "
                         f"{'yes' if res.success else 'no'} | {'yes' if res.error <= SICONOS_TOL else 'no'} | "
                         f"{res.status[:60]} |")
            print(lines[-1], flush=True)
    return lines


def small_table():
    rng = np.random.default_rng(7)
    lines = ["| contacts | backend | median time (s) | solved |", "|---|---|---|---|"]
    for n in (1, 2, 3, 4, 5, 6, 10, 20, 40, 80):
        count = 20 if n <= 6 else 8
        problems = [random_friction_contact(rng, n, mu=rng.uniform(0.1, 1.0), sparse=False) for _ in range(count)]
        for solver in ("enumerate", "nsgs", "lemke") if n <= 6 else ("nsgs", "lemke"):
            times, solved = [], 0
            for M, q, mu in problems:
                t, res = timed(M, q, mu, solver, {})
                times.append(t)
                solved += res.success
            lines.append(f"| {n} | {solver} | {np.median(times):.2e} | {solved} of {count} |")
            print(lines[-1], flush=True)
    return lines


def main():
    head = ["# 2-D friction-contact backends (issue 12)", "",
            machine_report(("numpy", "scipy", "numba", "clarabel", "cvxpy")),
            f"Load average before the run: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
            "(2 cores shared with other jobs).", "",
            "Time: median of up to 7 calls of `solve_friction_contact` after one untimed call. Error: the "
            "natural-map (De Saxce) error computed by frictionwrench; Siconos' own tests accept 1e-5. Residual: "
            "the largest violation of Signorini's and Coulomb's conditions, each contact relative to its own "
            "terms (scale-invariant), the test behind `success`. "
            "`convex` is the convex relaxation, a different model (sliding contacts separate): its error "
            "is the Coulomb error of its answer.", ""]
    body = problem_table()
    small = small_table()
    out = head + ["## Siconos problems and large synthetic problems", ""] + body + [
        "", "## Random chains by size (the default's choice)", ""] + small + [
        "", f"Load average after the run: {', '.join(f'{x:.2f}' for x in os.getloadavg())}.", ""]
    publish(out[:-1], "fc2d")


if __name__ == "__main__":
    main()
