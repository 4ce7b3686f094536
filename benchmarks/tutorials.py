"""How long each tutorial (docs/tutorials/*.ipynb) takes to run from top to bottom, as a reader runs it.

    python benchmarks/tutorials.py [--repeats 1]

Each notebook runs in a fresh kernel (nbclient) in its own folder; the table (median seconds over
the repeats, the kernel's start included) goes to ``benchmarks/results/tutorials.md``. The
tutorials should each run in well under a minute on a laptop.
"""

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish, revision  # noqa: E402

TUTORIALS = Path(__file__).resolve().parent.parent / "docs" / "tutorials"


def run(path):
    book = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    NotebookClient(book, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}).execute()
    return time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    load0 = os.getloadavg()[0]
    paths = sorted(TUTORIALS.glob("*.ipynb"))
    seconds = {p.name: statistics.median(run(p) for _ in range(args.repeats)) for p in paths}
    lines = ["# The tutorials' run times (`python benchmarks/tutorials.py`)", "",
             f"Revision {revision(TUTORIALS.parent.parent)}; each notebook in a fresh kernel, its start included; "
             f"median of {args.repeats} run(s).", "", "| tutorial | seconds |", "|---|---|"]
    lines += [f"| {name} | {s:.1f} |" for name, s in seconds.items()]
    lines += ["", machine_report(("numpy", "scipy", "numba", "nbclient", "ipykernel"))
              + f"; load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end (the machine is shared)"]
    publish(lines, "tutorials", write=not args.no_write)


if __name__ == "__main__":
    main()
