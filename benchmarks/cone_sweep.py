"""Scenario 2 with friction at the object: time and memory of a sweep against scenarios 1 and 3, and
the accuracy of its maxima (method "sampled") against a dense reference.

The case of issue 29: the 3-joint snake of ``problems/reyes2017_3joint.toml`` on a 45-deg grid (343
configurations) with ``--mu-object 0.3``, each scenario one ``frictionwrench sweep`` in a child
process (its JSON ``seconds``, its wall time and its peak memory, ``ru_maxrss``); then 30 seeded
configurations of that grid with the defaults and with a dense reference (4x the directions, 2x the
rings, 6 starts, 3000 compass steps to 1e-12): the largest shortfall ``1 - value / reference`` (a
sampled maximum is a lower bound). Writes ``benchmarks/results/cone_sweep.md``.
Run: ``python benchmarks/cone_sweep.py``.
"""

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish, revision  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ARGV = ["sweep", "--problem", "reyes2017_3joint", "--grid=-135,135,45", "--mu-object", "0.3", "--no-progress",
        "--yes", "--json"]
DENSE = dict(n_directions=2400, n_radii=16, refine=6, polish_iterations=3000, min_step=1e-12)


def run(scenario, folder):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "frictionwrench.cli", *ARGV, "--scenario", str(scenario), "--out",
                           str(Path(folder) / f"s{scenario}.csv")], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if proc.returncode:
        raise RuntimeError(proc.stderr)
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss    # the largest child so far (KB)
    return json.loads(proc.stdout)["seconds"], wall, peak, before


def accuracy():
    import frictionwrench as fw
    from frictionwrench.studies.sampling import GridSource

    problem = fw.load_problem("reyes2017_3joint")
    task = problem.task.with_mu_object(0.3)
    joints = GridSource(np.arange(-135.0, 136.0, 45.0), 3).configurations(0, 343)
    pick = np.random.default_rng(0).choice(len(joints), 30, replace=False)
    system = fw.ContactSystem.assemble(task, np.hstack([np.zeros((30, 3)), np.radians(joints[pick])]), 2)
    default, reference = fw.maxima(system), fw.maxima(system, method="sampled", **DENSE)
    return {k: float(np.max(1 - getattr(default, k) / getattr(reference, k))) for k in ("psi_max", "omega_max")}, \
        default.evaluations, reference.evaluations


def main():
    load0 = os.getloadavg()[0]
    lines = ["# Scenario 2 with friction at the object (3 joints, 343 configurations, mu_o = 0.3)", "",
             machine_report(), f"Code: {revision(ROOT)}.", "",
             "Command: `python benchmarks/cone_sweep.py`; each scenario one `frictionwrench sweep` in a child "
             "process (" + " ".join(ARGV) + " --scenario N).", "",
             "| scenario | run (s) | process wall (s) | peak memory (MB) |", "|---|---|---|---|"]
    walls, peak_seen = {}, 0
    with tempfile.TemporaryDirectory() as folder:
        for scenario in (1, 3, 2):
            seconds, wall, peak, before = run(scenario, folder)
            walls[scenario] = wall
            mem = f"{peak / 1024:.0f}" if peak > before or not peak_seen else f"at most {peak / 1024:.0f}"
            peak_seen = max(peak_seen, peak)
            lines.append(f"| {scenario} | {seconds:.2f} | {wall:.1f} | {mem} |")
            print(lines[-1], flush=True)
    short, evaluations, dense = accuracy()
    lines += ["", f"Wall time of scenario 2 / scenario 3: {walls[2] / walls[3]:.2f} (target: at most 3).", "",
              f"Accuracy on 30 seeded configurations (box-and-cone solves per configuration: {evaluations} with the "
              f"defaults, {dense} for the reference): largest shortfall of Psi_max {short['psi_max']:.1e}, of "
              f"Omega_max {short['omega_max']:.1e}.",
              "(`ru_maxrss` of the children is the largest of them so far: a row says `at most` where it did not "
              "raise it.)",
              f"Load average (1 min) at the start and the end: {load0:.2f}, {os.getloadavg()[0]:.2f}."]
    publish(lines, "cone_sweep")


if __name__ == "__main__":
    main()
