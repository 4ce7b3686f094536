"""Cold against warm start of the command line (issue 14): the cost of compiling the kernels.

Each job runs as a fresh process twice with one new, empty ``NUMBA_CACHE_DIR``: first cold
(every numba kernel compiled and written to that cache), then warm (loaded from it);
``--repeat`` such pairs, medians and the ratio cold / warm, with the CPU time of each run (its
processes, the figure worker's included) and the lowest cold / warm that this CPU time allows on
this machine's cores: a cold run cannot take less wall time than its CPU time over the cores.

Jobs: a single ``solve`` (the default problem, scenario 2, ``--tau 1,1``), ``maxima`` of the
default configuration in the three scenarios, a ``sweep`` of scenario 2 on ``--samples``
configurations, and with ``--reproduce`` the whole ``reproduce`` (minutes; ``--quick``:
``reproduce --quick``, its coarse grids; ``--workers N``: passed to ``reproduce``). ``--compare
DIR`` times a second source tree (e.g. ``git archive <commit> | tar -x -C DIR``) in the same run,
job by job alternately in the order A B B A, so the two are measured under the same load. Prints
a markdown table (machine, load, versions); ``--write`` also writes it to
``benchmarks/results/cold_start.md``.

Run: ``python benchmarks/cold_start.py [--compare DIR] [--reproduce] [--write]``.
"""

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _machine import in_turn, machine_report, publish, revision  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def jobs(samples, reproduce, quick=False, workers=None):
    """``{name: argv after "python -m frictionwrench"}``; ``{out}`` is a fresh temporary directory."""
    out = {"solve --tau 1,1": ["solve", "--tau", "1,1"],
           "maxima (3 scenarios)": ["maxima"],
           f"sweep --scenario 2 --samples {samples}": ["sweep", "--scenario", "2", "--samples", str(samples),
                                                       "--out", "{out}/sweep.csv", "--no-progress"]}
    if reproduce:
        extra = (["--quick"] if quick else []) + ([] if workers is None else ["--workers", str(workers)])
        out[" ".join(["reproduce"] + extra)] = ["reproduce", "--out", "{out}/reproduction", "--no-progress"] + extra
    return out


def run(source, argv, cache):
    """Wall and CPU seconds of one fresh process of ``frictionwrench argv`` from ``source`` with ``cache``
    (the CPU of every process it started and waited for included)."""
    env = dict(os.environ, PYTHONPATH=str(source), NUMBA_CACHE_DIR=str(cache))
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "frictionwrench"] + [a.replace("{out}", out) for a in argv]
        before, t0 = cpu(), time.perf_counter()
        subprocess.run(cmd, check=True, env=env, cwd=out, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0, cpu() - before


def cpu():
    """CPU seconds (user + system) of the waited-for child processes so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def load():
    return os.getloadavg()[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3, help="cold + warm pairs per job (median)")
    ap.add_argument("--samples", type=int, default=64, help="configurations of the sweep job")
    ap.add_argument("--compare", type=Path, help="a second source tree timed alternately (e.g. before a change)")
    ap.add_argument("--reproduce", action="store_true", help="also time reproduce (minutes)")
    ap.add_argument("--quick", action="store_true", help="with --reproduce: time reproduce --quick")
    ap.add_argument("--workers", type=int, help="with --reproduce: its --workers")
    ap.add_argument("--write", action="store_true", help="write benchmarks/results/cold_start.md")
    args = ap.parse_args()
    sources = {"this tree": ROOT} | ({"compared": args.compare.resolve()} if args.compare else {})
    for source in sources.values():  # bytecode written, imports warm: only numba's caches stay cold
        subprocess.run([sys.executable, "-m", "frictionwrench", "--version"], check=True, stdout=subprocess.DEVNULL,
                       env=dict(os.environ, PYTHONPATH=str(source)))
    loads, cores = [load()], len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    times = {}
    for name, argv in jobs(args.samples, args.reproduce, args.quick, args.workers).items():
        for i in range(args.repeat):
            for label, source in in_turn(list(sources.items()), i):
                with tempfile.TemporaryDirectory() as cache:
                    cold = run(source, argv, cache)
                    warm = run(source, argv, cache)
                times.setdefault((name, label), []).append((cold, warm))
                print(f"{name} [{label}]: cold {cold[0]:.2f} s (CPU {cold[1]:.2f} s), warm {warm[0]:.2f} s "
                      f"(CPU {warm[1]:.2f} s), load {load():.2f}", file=sys.stderr)
        loads.append(load())
    lines = ["# Cold against warm start (`benchmarks/cold_start.py`)", "",
             machine_report(), f"numba threads (NUMBA_NUM_THREADS) {os.environ.get('NUMBA_NUM_THREADS', 'default')}; "
             f"load average (1 min) {min(loads):.2f} to {max(loads):.2f} during the run.", "",
             *(f"- {label}: `{source}` at {revision(source)}" for label, source in sources.items()), "",
             f"Median of {args.repeat} pairs; cold: a fresh empty `NUMBA_CACHE_DIR`, warm: the same directory "
             "again (each run a fresh process; times include Python's start and imports). CPU: user + system "
             f"time of the run's processes. Lowest cold / warm: the cold run's CPU time over the {cores} cores, "
             "divided by the warm run's wall time (a cold run on every core all the time).", "",
             "| job | source | cold s | warm s | cold / warm | cold CPU s | warm CPU s | lowest cold / warm |",
             "|---|---|---|---|---|---|---|---|"]
    for (name, label), pairs in times.items():
        cold, warm = (statistics.median(p[i][0] for p in pairs) for i in (0, 1))
        cold_cpu, warm_cpu = (statistics.median(p[i][1] for p in pairs) for i in (0, 1))
        ratio = statistics.median(p[0][0] / p[1][0] for p in pairs)
        floor = statistics.median(p[0][1] / cores / p[1][0] for p in pairs)
        lines.append(f"| `{name}` | {label} | {cold:.2f} | {warm:.2f} | {ratio:.2f} | {cold_cpu:.2f} | {warm_cpu:.2f} "
                     f"| {floor:.2f} |")
    publish(lines, "cold_start", args.write)


if __name__ == "__main__":
    main()
