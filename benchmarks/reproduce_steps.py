"""Per-step times of a warm ``frictionwrench reproduce``, this tree against another (a baseline).

Each run is a fresh process (``python -m frictionwrench reproduce --no-progress``) whose step
timings come from its ``reproduction.json``; the trees run alternately, in the order A B B A
(a run second in turn is often slower), after one ``--quick`` warm-up run each (numba's cache),
so both see the same machine load. Prints the median per step
of each tree, the ratio, and the load. Run: ``python benchmarks/reproduce_steps.py --before DIR``
(``DIR``: a checkout of the baseline, e.g. from ``git worktree add``); without ``--before``
only this tree. With ``--rest``: the steps after the sweeps only, in this process, on sweeps computed
once (or read from ``--sweeps-pickle``), with the figure worker and without it, alternately (its
processes start anew in every run, as in a fresh ``reproduce``). Prints its table; with ``--write``
(not with ``--rest``) also writes it to ``benchmarks/results/reproduce_steps.md``.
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

sys.path.insert(0, str(Path(__file__).parent))
from _machine import in_turn, machine_report, publish, revision  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def run(tree, quick=False):
    env = dict(os.environ, PYTHONPATH=str(tree))
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "frictionwrench", "reproduce", "--out", out, "--no-progress"]
                       + (["--quick"] if quick else []), check=True, env=env, cwd=tree, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        steps = json.loads((Path(out) / "reproduction.json").read_text())["options"]["timings_s"]
    return dict(steps, wall=wall)


def rest(repeat, pickle_path):
    """Medians of the steps after the sweeps, with and without the figure worker, alternately (A B B A)."""
    import importlib
    import pickle

    rep = importlib.import_module("frictionwrench.studies.reproduce")
    if pickle_path is not None and pickle_path.is_file():
        sweeps = pickle.loads(pickle_path.read_bytes())
    else:
        with tempfile.TemporaryDirectory() as out:
            steps = [s for s in rep.STEPS if _is_sweep(s.name)]
            sweeps = rep.reproduce(out, steps=steps, figure_worker=False).sweeps
        if pickle_path is not None:
            pickle_path.write_bytes(pickle.dumps(sweeps))
    cached = rep.Step("sweeps", lambda ctx: ctx.sweeps.update(sweeps) or [])
    runs = {"figure worker": [], "no worker": []}
    loads = [os.getloadavg()[0]]
    for i in range(repeat):
        for name in in_turn(list(runs), i):
            with tempfile.TemporaryDirectory() as out:
                ctx = rep.reproduce(out, steps=[cached] + [s for s in rep.STEPS if not _is_sweep(s.name)],
                                    figure_worker=name == "figure worker")
            runs[name].append(dict(ctx.timings, rest=ctx.timings["total"] - ctx.timings["sweeps"]))
            loads.append(os.getloadavg()[0])
    print(f"load average (1 min) at the start and after each run: {', '.join(f'{x:.1f}' for x in loads)}")
    keys = list(dict.fromkeys(k for rs in runs.values() for r in rs for k in r if k != "sweeps"))
    print(f"{repeat} run(s) each, medians in s (rest: everything after the sweeps, to the last figure written)")
    print("| step | " + " | ".join(runs) + " |")
    print("|---|" + "---|" * len(runs))
    for k in keys:
        print(f"| {k} | " + " | ".join(f"{statistics.median(r.get(k, 0.0) for r in rs):.2f}" for rs in runs.values())
              + " |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", type=Path, help="a checkout of the baseline")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--rest", action="store_true", help="the steps after the sweeps, with and without the worker")
    ap.add_argument("--sweeps-pickle", type=Path, help="with --rest: the sweeps read from (or saved to) this file")
    ap.add_argument("--write", action="store_true", help="also write benchmarks/results/reproduce_steps.md")
    args = ap.parse_args()
    if args.rest:
        print(machine_report(("numpy", "scipy", "numba", "matplotlib")))
        return rest(args.repeat, args.sweeps_pickle)
    trees = {"before": args.before.resolve()} if args.before else {}
    trees["after"] = ROOT
    lines = ["# Per-step times of a warm `frictionwrench reproduce`", "",
             machine_report(("numpy", "scipy", "numba", "matplotlib")), "",
             "Command: `python benchmarks/reproduce_steps.py" + (" --before DIR" if args.before else "")
             + f" --repeat {args.repeat}`" + (f" (DIR: {revision(args.before)})" if args.before else "")
             + f"; this tree: {revision(ROOT)}.", ""]
    for tree in trees.values():
        run(tree, quick=True)
    runs = {name: [] for name in trees}
    loads = [os.getloadavg()[0]]
    for i in range(args.repeat):
        for name, tree in in_turn(list(trees.items()), i):
            runs[name].append(run(tree))
            loads.append(os.getloadavg()[0])
    for rs in runs.values():        # the sweeps in one row, whatever steps a tree splits them into
        for r in rs:
            r["sweeps (all)"] = sum(v for k, v in r.items() if _is_sweep(k))
    keys = list(dict.fromkeys(k for rs in runs.values() for r in rs for k in r))
    med = {name: {k: statistics.median(r.get(k, 0.0) for r in rs) for k in keys} for name, rs in runs.items()}
    lines.append(f"load average (1 min) at the start and after each run: {', '.join(f'{x:.1f}' for x in loads)}")
    lines.append(f"{args.repeat} run(s) per tree, medians in s (total: the run's own total; wall: the process)")
    lines += ["", "| step | " + " | ".join(trees) + (" | before / after |" if args.before else " |"),
              "|---|" + "---|" * (len(trees) + bool(args.before))]
    for k in keys:
        cells = [f"{med[n][k]:.2f}" for n in trees]
        ratio = []
        if args.before:
            both = min(med["before"][k], med["after"][k]) >= 0.05      # a step moved elsewhere: no ratio
            ratio = [f"{med['before'][k] / med['after'][k]:.1f}x" if both else "-"]
        lines.append(f"| {k} | " + " | ".join(cells + ratio) + " |")
    non_sweep = {n: med[n]["total"] - med[n]["sweeps (all)"] for n in trees}
    lines += ["", "everything but the sweeps (total - sweeps): "
              + ", ".join(f"{n} {v:.2f} s" for n, v in non_sweep.items())]
    publish(lines, "reproduce_steps", args.write)


def _is_sweep(step):
    """Whether a step of ``reproduce`` computes sweeps ("sweeps", "sweeps (2 joints)", ...)."""
    return step.startswith("sweeps") and step != "sweeps (all)"


if __name__ == "__main__":
    main()
