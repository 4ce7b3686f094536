"""The CSV writer of the sweeps (``io.tables.csv_rows``) against the per-value ``repr(float(v))`` with
:mod:`csv` that it replaced, on a sweep-sized table (10^4 rows x 14 columns, as the 4-joint sweeps),
and the same bytes checked. Run: ``python benchmarks/csv_writer.py``; prints only.
"""

import csv
import io
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report  # noqa: E402

from frictionwrench.io.tables import csv_rows  # noqa: E402


def before(columns):
    buf = io.StringIO()
    csv.writer(buf).writerows(zip(*[[repr(float(v)) for v in col] for col in columns.values()]))
    return buf.getvalue()


def main():
    rng = np.random.default_rng(0)
    columns = {f"c{i}": rng.normal(size=10_000) * 10.0 ** rng.integers(-5, 5) for i in range(14)}
    print(machine_report())
    print(f"Load average (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    assert before(columns) == csv_rows(columns)
    times = {}
    for name, fn in (("before: csv.writer, repr(float(v))", before), ("csv_rows", csv_rows)):
        runs = []
        for _ in range(7):
            t0 = time.perf_counter()
            fn(columns)
            runs.append(time.perf_counter() - t0)
        times[name] = statistics.median(runs)
        print(f"{name}: median of 7 {1e3 * times[name]:.1f} ms for 140000 values")
    a, b = times.values()
    print(f"same bytes; ratio {a / b:.2f}x")


if __name__ == "__main__":
    main()
