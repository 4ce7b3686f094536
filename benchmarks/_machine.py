"""What every benchmark shares: the machine and package versions it states, median timing, and
how it publishes its report (printed, and written to ``benchmarks/results/``)."""

import os
import platform
import subprocess
import time
from importlib import metadata
from pathlib import Path

import numpy as np


def machine_report(packages=("numpy", "scipy", "numba")):
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    versions = []
    for name in packages:
        try:
            versions.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{name} (absent)")
    return (f"Machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}; "
            + ", ".join(versions))


def revision(tree):
    """The git commit of source tree ``tree`` (short), with `` + changes`` where files other than
    ``benchmarks/results`` differ from it, or a note that it is not a git checkout."""
    git = ["git", "-C", str(tree)]
    try:
        commit = subprocess.run(git + ["rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                check=True).stdout.strip()
        changed = subprocess.run(git + ["status", "--porcelain", "--", ".", ":!benchmarks/results"],
                                 capture_output=True, text=True, check=True).stdout.strip()
    except (subprocess.CalledProcessError, FileNotFoundError):
        return "(not a git checkout)"
    return commit + (" + changes" if changed else "")


def in_turn(items, i):
    """The list ``items`` in round ``i`` of alternating runs: in order for even ``i``, reversed for odd
    (A B B A: a run second in its round is often slower, so each goes second as often)."""
    return items if i % 2 == 0 else items[::-1]


def median_time(fn, repeats, warmup=False):
    """``(median seconds of repeats calls of fn(), the last result)``; one untimed call first if ``warmup``."""
    if warmup:
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def publish(lines, name, write=True):
    """Print the report ``lines`` and, with ``write``, write it to ``benchmarks/results/<name>.md``."""
    text = "\n".join(lines) + "\n"
    print(text)
    if write:
        out = Path(__file__).parent / "results" / f"{name}.md"
        out.parent.mkdir(exist_ok=True)
        out.write_text(text)
