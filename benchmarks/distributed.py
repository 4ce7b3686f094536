"""Large studies: the in-process sweep against 1 and 2 local Dask workers, and a projection.

The 4-joint problem (``reyes2017_4joint``) on the 10-deg grid, -135..135 deg: 28^4 =
614,656 configurations. Scenarios 1 and 3 sweep the whole grid; scenario 2 (sampled
maxima, about 10^2 configurations/s per process) sweeps a seeded fixed subset of it
(``--subset`` configurations drawn without replacement, seed 0), stated in the table.
Each run is a fresh process, so its peak memory (``ru_maxrss``) is its own:

* ``in-process``: ``frictionwrench.sweep`` of all the configurations at once (today's sweep);
* ``dask 1`` / ``dask 2``: :func:`~frictionwrench.studies.distributed.study` on a
  ``LocalCluster`` of 1 or 2 worker processes (one thread each), written to Parquet;
  peak memory of the client and of the largest worker. The cluster start is timed
  apart; configurations/s are over the study alone.

Then the 5-joint snake (the same links, 6 of them) on the 15-deg grid, 19^5 =
2,476,099 configurations: rates measured on seeded subsets in process, and the time
projected for N workers as ``configurations / (N x rate of one 1-thread worker)``
(linear scaling; the 2-worker efficiency measured above says how far that holds here).

Writes ``benchmarks/results/distributed.md``. Run: ``python benchmarks/distributed.py``
(``--subset 24576`` for scenario 2, ``--quick`` for a small smoke run).
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# this file's name would shadow the `distributed` package: take its folder off the path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]
sys.path.insert(0, str(HERE.parent))
from benchmarks._machine import machine_report, publish  # noqa: E402

VALUES_4 = np.arange(-135.0, 136.0, 10.0)     # 28 values
VALUES_5 = np.arange(-135.0, 136.0, 15.0)     # 19 values


def six_link_problem():
    """The 4-joint problem file with 6 links (5 joints), written beside the results' temp files."""
    import frictionwrench as fw

    text = Path(fw.load_problem("reyes2017_4joint").source).read_text()
    text = text.replace('name = "reyes2017_4joint"', 'name = "reyes2017_5joint"').replace("n_links = 5",
                                                                                          "n_links = 6")
    text = text.replace("joints = [-135.0, -135.0, -135.0, -135.0]", "joints = [-135.0, -135.0, -135.0, -135.0, "
                                                                      "-135.0]")
    path = Path(tempfile.gettempdir()) / "frictionwrench_reyes2017_5joint.toml"
    path.write_text(text)
    return fw.load_problem(path)


def source_for(problem, values, subset, seed=0):
    from frictionwrench.studies.sampling import GridSource, SubsetSource

    grid = GridSource(values, problem.task.snake.n_joints)
    if subset is None or subset >= len(grid):
        return grid
    idx = np.sort(np.random.default_rng(seed).choice(len(grid), size=subset, replace=False))
    return SubsetSource(grid, idx)


def _fmt(value, spec):
    return "-" if value is None else format(value, spec)


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def one(mode, scenario, subset, name="reyes2017_4joint"):
    """One measurement in this process (called in a fresh subprocess); prints JSON."""
    import frictionwrench as fw
    from frictionwrench.studies.distributed import WORKER_ENV, study

    problem = six_link_problem() if name == "5joint" else fw.load_problem(name)
    values = VALUES_5 if name == "5joint" else VALUES_4
    source = source_for(problem, values, subset)
    n = len(source)
    fw.sweep(problem, scenario, configurations=source.at([0, n - 1]))   # compilation / caches
    out = {"mode": mode, "scenario": scenario, "configurations": n}
    if mode == "in-process":
        t = time.perf_counter()
        fw.sweep(problem, scenario, configurations=source.configurations(0, n))
        out["seconds"] = time.perf_counter() - t
        out["peak_mb"] = peak_mb()
    else:
        from distributed import Client, LocalCluster

        workers = int(mode.split()[1])
        t = time.perf_counter()
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                          env=WORKER_ENV) as cluster, Client(cluster) as client:
            out["startup"] = time.perf_counter() - t
            client.run(lambda: __import__("frictionwrench").sweep(problem, scenario,
                                                                  configurations=source.at([0])))  # warm workers
            with tempfile.TemporaryDirectory() as d:
                t = time.perf_counter()
                r = study(problem, scenario, source=source, out=Path(d) / "s.parquet", client=client)
                out["seconds"] = time.perf_counter() - t
                out["chunks"] = r.chunks
            worker_mb = client.run(lambda: __import__("resource").getrusage(0).ru_maxrss / 1024)
        out["peak_mb"] = peak_mb()
        out["worker_peak_mb"] = max(worker_mb.values())
    out["rate"] = n / out["seconds"]
    print(json.dumps(out))


def measure(mode, scenario, subset, name="reyes2017_4joint"):
    cmd = [sys.executable, __file__, "--one", mode, str(scenario), str(subset or 0), name]
    env = {**os.environ, "PYTHONPATH": str(HERE.parent)}
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if res.returncode:
        raise RuntimeError(res.stderr)
    data = json.loads(res.stdout.strip().splitlines()[-1])
    print(data, flush=True)
    return data


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--one", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--subset", type=int, default=24576, help="scenario 2 configurations (seeded subset)")
    ap.add_argument("--quick", action="store_true", help="small subsets everywhere (smoke run, not written)")
    args = ap.parse_args()
    if args.one:
        mode, scenario, subset, name = args.one
        one(mode, int(scenario), int(subset) or None, name)
        return
    subsets = {1: 2000, 2: 48, 3: 2000} if args.quick else {1: None, 2: args.subset, 3: None}
    t_all, load = time.perf_counter(), os.getloadavg()[0]
    rows = []
    for scenario in (1, 2, 3):
        for mode in ("in-process", "dask 1", "dask 2"):
            rows.append(measure(mode, scenario, subsets[scenario]))
    # the 5-joint 15-deg grid: rates of one process on seeded subsets, projected to N workers
    five = {s: measure("in-process", s, {1: 4096, 2: 64, 3: 4096}[s] // (8 if args.quick else 1), "5joint")
            for s in (1, 2, 3)}
    from frictionwrench.commands._study import duration

    rate2 = next(r["rate"] for r in rows if r["scenario"] == 2 and r["mode"] == "in-process")
    lines = ["# Large studies: in-process sweep against local Dask workers", "",
             machine_report(("numpy", "scipy", "numba", "dask", "distributed", "pyarrow")),
             f"Load average at start {load:.1f}: the machine is shared with other jobs, so times "
             "vary between runs; each row is one run (a fresh process).", "",
             "Command: `python benchmarks/distributed.py" + (f" --subset {args.subset}`" if not args.quick else
                                                            " --quick`"), "",
             "## 4-joint snake, 10-deg grid (28^4 = 614,656 configurations)", "",
             "Scenarios 1 and 3: the whole grid. Scenario 2: a seeded subset of the grid "
             f"({subsets[2]} configurations drawn without replacement with `numpy.random.default_rng(0)`; "
             f"the whole grid would take {duration(614656 / rate2)} in one process at the rate measured), "
             "its rate is per configuration of that subset. Speed-up: configurations/s against the in-process "
             "sweep. Peak memory: of the process running the sweep or the Dask client, and of the largest "
             "worker.", "",
             "| scenario | run | configurations | chunks | seconds | configurations/s | speed-up | "
             "peak memory (MB) | worker peak memory (MB) | cluster start (s) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for scenario in (1, 2, 3):
        base = next(r for r in rows if r["scenario"] == scenario and r["mode"] == "in-process")
        for r in (r for r in rows if r["scenario"] == scenario):
            lines.append(f"| {scenario} | {r['mode']} | {r['configurations']} | {r.get('chunks', 1)} | "
                         f"{r['seconds']:.1f} | {r['rate']:.0f} | {r['rate'] / base['rate']:.2f} | "
                         f"{r['peak_mb']:.0f} | {_fmt(r.get('worker_peak_mb'), '.0f')} | "
                         f"{_fmt(r.get('startup'), '.1f')} |")
    n5 = len(VALUES_5) ** 5
    lines += ["", f"## Projection: 5-joint snake, 15-deg grid (19^5 = {n5:,} configurations)", "",
              "Rate of one in-process sweep on a seeded subset of that grid (scenario 2: the maxima method "
              "the sweep chooses, piecewise, with its defaults); projected wall time on N workers = "
              "configurations / (N x rate), assuming each worker as fast as that process and linear scaling "
              "(which needs a free core per worker: the 2-worker rows above show what a shared machine gives).", "",
              "| scenario | subset | configurations/s (1 process) | 1 worker | 8 workers | 64 workers | 256 workers |",
              "|---|---|---|---|---|---|---|"]
    for s, r in five.items():
        proj = " | ".join(duration(n5 / (w * r["rate"])) for w in (1, 8, 64, 256))
        lines.append(f"| {s} | {r['configurations']} | {r['rate']:.1f} | {proj} |")
    lines += ["", f"Total benchmark time {time.perf_counter() - t_all:.0f} s."]
    publish(lines, "distributed", not args.quick)


if __name__ == "__main__":
    main()
