"""Time of ``frictionwrench reproduce`` against a straightforward per-sample cvxpy loop.

1. ``frictionwrench reproduce`` run as a fresh process (``--repeat`` times; median), with
   the per-step timings it records in ``reproduction.json``.
2. The same sweeps done the straightforward way: for every configuration and scenario,
   assemble the contact system, build and solve one cvxpy QP (Clarabel) per torque sample
   of the ellipsoid, keep the largest ``||lambda||^2`` and ``||a_obj||^2``. Timed on a few
   configurations and samples, then extrapolated per configuration to the whole case study
   with the sample counts of the defaults of ``maxima``'s method ``"sampled"`` (2 joints: 180 directions x 8
   rings = 1440 samples; 4 joints: 800 x 8 = 6400), which without refinement is still
   less accurate than the reproduction's maxima.
Writes ``benchmarks/results/reproduce.md`` and the last run's ``summary.md`` as ``benchmarks/results/summary.md``.
Run: ``python benchmarks/reproduce.py``.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish, revision  # noqa: E402

import frictionwrench as fw  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = {"reyes2017": 1440, "reyes2017_4joint": 6400}   # samples per configuration of the baseline


def time_reproduce(repeat):
    times, steps = [], []
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "frictionwrench", "reproduce", "--out", out, "--no-progress"],
                           check=True, env=env, cwd=ROOT, stdout=subprocess.DEVNULL)
            times.append(time.perf_counter() - t0)
            steps.append(json.loads((Path(out) / "reproduction.json").read_text())["options"]["timings_s"])
            summary = (Path(out) / "summary.md").read_text()
    (Path(__file__).parent / "results" / "summary.md").write_text(summary)   # the last run's, as published
    return times, steps


def cvxpy_per_sample(problem, scenario, joints, n_samples):
    """Seconds per configuration of the straightforward loop (assembly + one cvxpy problem per sample)."""
    import cvxpy as cp

    task = problem.task
    n_a = task.snake.n_joints
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for j in joints:
        s = fw.ContactSystem.assemble(task, task.snake.configuration(np.radians(j)), scenario)
        L = np.linalg.cholesky(s.W)
        x = rng.normal(size=(n_samples, n_a))
        x *= rng.random((n_samples, 1)) ** (1 / n_a) / np.linalg.norm(x, axis=1, keepdims=True)
        best = [0.0, 0.0]
        for tau in np.linalg.solve(L.T, x.T).T:
            lam = cp.Variable(s.n_rows)
            cons = [lam[0] >= 0]
            if s.n_rows > 1 and scenario == 2:
                cons += [lam[1:] <= s.hi[1:], lam[1:] >= s.lo[1:]]
            cp.Problem(cp.Minimize(0.5 * cp.quad_form(lam, cp.psd_wrap(s.D)) + s.c(tau) @ lam), cons).solve(
                solver=cp.CLARABEL)
            l_ = lam.value
            a = np.linalg.solve(s.I_obj, s.G @ l_)
            best = [max(best[0], l_ @ s.D @ l_), max(best[1], a @ s.I_obj @ a)]
    return (time.perf_counter() - t0) / len(joints)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3, help="runs of frictionwrench reproduce")
    ap.add_argument("--samples", type=int, default=40, help="cvxpy solves timed per configuration")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    times, steps = time_reproduce(args.repeat)
    lines = ["# `frictionwrench reproduce` against a per-sample cvxpy loop", "", machine_report(
        ("numpy", "scipy", "numba", "matplotlib", "cvxpy", "clarabel")), "", f"Source: {revision(ROOT)}.", "",
        f"`frictionwrench reproduce` (fresh process, figures included): runs {', '.join(f'{t:.1f}' for t in times)} s, "
        f"**median {statistics.median(times):.1f} s** (load average, 1 min: {load:.1f} before the runs, "
        f"{os.getloadavg()[0]:.1f} after them; the machine is shared).", "", "Steps of the median run (s): "
        + ", ".join(f"{k} {v:.1f}" for k, v in steps[times.index(statistics.median(times))].items()), "",
        "| problem | scenario | configurations | cvxpy samples / configuration | cvxpy s / configuration "
        "(measured on 2, extrapolated) | cvxpy total (extrapolated) s |", "|---|---|---|---|---|---|"]
    total = 0.0
    for name, n_samples in CASES.items():
        p = fw.load_problem(name)
        grid = p.grid()
        picks = grid[[0, len(grid) // 3]]
        for scenario in (1, 2, 3):
            per_sample = cvxpy_per_sample(p, scenario, picks, args.samples) / args.samples
            per_conf = per_sample * n_samples
            total += per_conf * len(grid)
            lines.append(f"| {name} | {scenario} | {len(grid)} | {n_samples} | {per_conf:.2f} | "
                         f"{per_conf * len(grid):.0f} |")
    med = statistics.median(times)
    lines += ["", f"Whole case study by the cvxpy loop (extrapolated, without figures): {total:.0f} s "
              f"= {total / 3600:.1f} h; ratio to `frictionwrench reproduce`: **{total / med:.0f}x**.", "",
              f"Each cvxpy sample was timed {args.samples} times on 2 configurations per problem and scenario "
              "(the problem rebuilt for every sample, as a straightforward loop does)."]
    publish(lines, "reproduce")


if __name__ == "__main__":
    main()
