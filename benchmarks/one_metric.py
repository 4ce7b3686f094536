"""The cost of searching one scenario 2 maximum or both (``maxima(..., metrics=...)``, ``sweep --metrics``).

On seeded samples of the 2-joint and 4-joint grids of the case study (``problems/*.toml``), the
piecewise method runs with ``metrics`` = both, ``("psi",)``, ``("omega",)``, alternately,
``--repeat`` times; prints the median ms per configuration, the box LCPs per configuration and
the ratio to both, and checks that one metric alone gives the bits of the search of both.
Writes ``benchmarks/results/one_metric.md``. Run: ``python benchmarks/one_metric.py [--configs N]``.
"""

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish  # noqa: E402

from frictionwrench import ContactSystem, load_problem, maxima  # noqa: E402
from frictionwrench.io.grid import grid_configurations  # noqa: E402

CHOICES = {"both": ("psi", "omega"), "psi": ("psi",), "omega": ("omega",)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=1000, help="configurations sampled per grid")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    lines = ["# One scenario 2 maximum or both: cost per configuration", "", machine_report(), "",
             f"Command: `python benchmarks/one_metric.py --configs {args.configs} --repeat {args.repeat}`; "
             f"{args.configs} configurations sampled (seed 0) from each grid, median of {args.repeat} alternating runs.",
             "", "| problem | metrics | ms / configuration | box LCPs / configuration | time / both |",
             "|---|---|---|---|---|"]
    for name in ("reyes2017", "reyes2017_4joint"):
        problem = load_problem(name)
        joints = grid_configurations(problem.grid_deg, problem.task.snake.n_joints)
        pick = np.sort(np.random.default_rng(0).choice(len(joints), min(args.configs, len(joints)), replace=False))
        q = np.hstack([np.zeros((pick.size, 3)), np.radians(joints[pick])])
        system = ContactSystem.assemble(problem.task, q, 2)
        maxima(system[:20])                                        # load the kernels
        times, results = {k: [] for k in CHOICES}, {}
        for _ in range(args.repeat):
            for key, metrics in CHOICES.items():
                t = time.perf_counter()
                results[key] = maxima(system, metrics=metrics)
                times[key].append(time.perf_counter() - t)
        both = results["both"]
        for key in ("psi", "omega"):
            for field in (f"{key}_max", f"{key}_max_upper"):
                assert np.array_equal(getattr(results[key], field), getattr(both, field)), (name, key, field)
        ms = {k: 1e3 * statistics.median(v) / pick.size for k, v in times.items()}
        for key in CHOICES:
            lines.append(f"| {name} | {key} | {ms[key]:.2f} | {results[key].evaluations} | "
                         f"{ms[key] / ms['both']:.2f} |")
    lines += ["", "One metric alone gives the same values and bounds, bit for bit, as the search of both (checked).",
              f"Load average (1 min) at the start and the end: {load0:.2f}, {os.getloadavg()[0]:.2f}."]
    publish(lines, "one_metric")


if __name__ == "__main__":
    main()
