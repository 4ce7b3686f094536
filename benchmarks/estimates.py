"""How true the time estimates of ``frictionwrench sweep`` and ``optimize`` are.

Each case runs the command as a user would (a child process, ``--json``), reads the estimate it
printed on stderr (``...: estimated 12 s``) and the run's own time from its JSON (``seconds``,
which leaves out the imports and the pilot itself), and prints their ratio: the target is that the
estimate lies within a factor of 2 of the run it announces, for runs of a second or more (below, the
one-time costs of a fresh process dominate both; the optimization's estimate is an upper bound by
design: every local search to its evaluation limit). The cases: the paper's 2-joint problem
in its three scenarios, the 3- and 4-joint snakes of ``problems/`` in scenario 2, in process (the
default: worker processes where the run repays them) and in chunks (``--chunk-size``), and a
posture optimization. Writes ``benchmarks/results/estimates.md``.
Run: ``python benchmarks/estimates.py [--quick]`` (``--quick``: the 2-joint cases only).
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish, revision  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
UNITS = {"s": 1.0, "min": 60.0, "h": 3600.0}

CASES = [  # (label, argv)
    ("reyes2017, scenario 1", ["sweep", "--scenario", "1"]),
    ("reyes2017, scenario 2", ["sweep", "--scenario", "2"]),
    ("reyes2017, scenario 3", ["sweep", "--scenario", "3"]),
    ("reyes2017, scenario 2, chunks of 64", ["sweep", "--scenario", "2", "--chunk-size", "64"]),
    ("reyes2017, optimize psi, scenario 2", ["optimize", "--scenario", "2", "--starts", "2", "--design", "64"]),
    ("reyes2017_3joint, scenario 2", ["sweep", "--problem", "reyes2017_3joint", "--scenario", "2"]),
    ("reyes2017_3joint, scenario 2, 30-deg grid, chunks of 256",
     ["sweep", "--problem", "reyes2017_3joint", "--scenario", "2", "--grid=-135,135,30", "--chunk-size", "256"]),
    ("reyes2017_4joint, scenario 2", ["sweep", "--problem", "reyes2017_4joint", "--scenario", "2"]),
    ("reyes2017_4joint, scenario 1", ["sweep", "--problem", "reyes2017_4joint", "--scenario", "1"]),
]


def run(argv, folder):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if argv[0] == "sweep":
        argv = argv + ["--out", str(Path(folder) / "s.csv"), "--no-progress"]
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "frictionwrench.cli", *argv, "--json", "--yes"], env=env,
                          capture_output=True, text=True, cwd=folder)
    wall = time.perf_counter() - t
    if proc.returncode:
        raise RuntimeError(f"{argv}: exit {proc.returncode}: {proc.stderr}")
    match = re.search(r"estimated ([0-9.]+) (s|min|h)", proc.stderr)
    estimate = float(match.group(1)) * UNITS[match.group(2)]
    return estimate, json.loads(proc.stdout)["seconds"], wall, proc.stderr.strip().splitlines()[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the 2-joint cases only")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    lines = ["# Time estimates of the command line against the runs they announce", "", machine_report(),
             f"Code: {revision(ROOT)}.", "",
             "Command: `python benchmarks/estimates.py" + (" --quick`" if args.quick else "`") + "; each case one "
             "run of the command in a child process, its stderr estimate against its JSON `seconds` (the run "
             "itself: neither the imports nor the pilot).", "",
             "| case | estimate (s) | run (s) | run / estimate | within 2x | process wall (s) |", "|---|---|---|---|---|---|"]
    worst = 1.0   # over the sweeps of a second or more
    for label, argv in CASES:
        if args.quick and not label.startswith("reyes2017,"):
            continue
        with tempfile.TemporaryDirectory() as folder:
            estimate, seconds, wall, said = run(argv, folder)
        ratio = seconds / estimate if estimate > 0 else float("inf")
        bound = argv[0] == "optimize"
        if seconds >= 1 and not bound:
            worst = max(worst, ratio, 1 / ratio if ratio > 0 else float("inf"))
        verdict = ("upper bound: " + ("yes" if ratio <= 1 else "NO")) if bound else \
            ("yes" if 0.5 <= ratio <= 2 else "NO") + ("" if seconds >= 1 else " (under 1 s)")
        lines.append(f"| {label} | {estimate:.2f} | {seconds:.2f} | {ratio:.2f} | {verdict} | {wall:.1f} |")
        print(lines[-1], "--", said, flush=True)
    lines += ["", f"Largest factor between estimate and run, sweeps of a second or more: {worst:.2f} (target: at most 2).",
              f"Load average (1 min) at the start and the end: {load0:.2f}, {os.getloadavg()[0]:.2f}."]
    publish(lines, "estimates", write=not args.quick)


if __name__ == "__main__":
    main()
