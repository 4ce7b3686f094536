"""Cost of the scenario 2 maxima searched alone or together (the piecewise method's option ``metrics``).

On ``--configurations`` configurations drawn (seeded) from the 4-joint grid of ``reyes2017_4joint``
(every 30 deg, the grid of ``reproduce``'s Fig. 2(e)), one process, one worker: the median of
``--repeat`` sweeps per setting, in ms per configuration, and each against both. These are the
numbers behind ``studies.reproduce.SWEEP_OPTIONS`` (the 4-joint scenario 2 sweep searches
``Omega_max`` only). Run: ``python benchmarks/metrics_cost.py`` (``--write``: also
``benchmarks/results/metrics_cost.md``).
"""

import argparse
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, median_time, publish  # noqa: E402

import frictionwrench as fw  # noqa: E402

SETTINGS = {"psi and omega": ("psi", "omega"), "psi": ("psi",), "omega": ("omega",)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configurations", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    problem = fw.load_problem("reyes2017_4joint")
    values = np.asarray(problem.grid_deg, dtype=float)
    rng = np.random.default_rng(14)
    joints = rng.choice(values, size=(args.configurations, problem.task.snake.n_joints))
    fw.sweep(problem, 2, configurations=joints[:2])     # compile (or load) every kernel first
    ms = {}
    for label, metrics in SETTINGS.items():
        t, _ = median_time(lambda: fw.sweep(problem, 2, configurations=joints, options={"metrics": metrics}),
                           args.repeat)
        ms[label] = 1e3 * t / len(joints)
    lines = ["# Scenario 2 maxima searched alone or together (4-joint grid)", "", machine_report(), "",
             f"Command: `python benchmarks/metrics_cost.py --configurations {args.configurations} --repeat "
             f"{args.repeat}`; load average (1 min) {os.getloadavg()[0]:.1f}", "",
             f"{len(joints)} configurations drawn (seed 14) from the grid {values.tolist()} deg; median of "
             f"{args.repeat} sweeps in one process, one worker", "",
             "| metrics | ms per configuration | against both |", "|---|---|---|"]
    lines += [f"| {label} | {v:.2f} | {v / ms['psi and omega']:.2f} |" for label, v in ms.items()]
    publish(lines, "metrics_cost", args.write)


if __name__ == "__main__":
    main()
