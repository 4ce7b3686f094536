"""The figures of ``reproduce``: CPU time of each with its fixed layout (``new_figure(margins=...)``,
what ``reproduce`` draws) against matplotlib's constrained layout engine (``margins=None``), in one
run, alternating, on the data of the case study (computed first, figures not drawn then).

Run: ``python benchmarks/figures.py [--repeat N] [--write]``; writes ``benchmarks/results/figures.md``
with ``--write``.
"""

import argparse
import os
import resource
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish  # noqa: E402

import frictionwrench.studies.reproduce  # noqa: E402,F401  (read from sys.modules below)
from frictionwrench.plotting import canvas, continuation, figures, object_friction  # noqa: E402

reproduce_module = sys.modules["frictionwrench.studies.reproduce"]   # (the package names the function so)
MODULES = (figures, continuation, object_friction)   # the modules whose figures reproduce draws


def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def figure_calls(out):
    """Every figure call of ``reproduce``'s steps (function, args, kwargs), its data computed."""
    calls = []

    class Capture(reproduce_module.Context):
        def submit(self, fn, *args, **kwargs):
            if not fn.__module__.startswith("frictionwrench.plotting"):
                return fn(*args, **kwargs)          # the tables and the study's parts
            calls.append((fn, args, kwargs))
            return Path(out) / "unused"

    ctx = Capture(Path(out))
    for step in reproduce_module.STEPS:
        step.run(ctx)
    return calls


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    fixed = canvas.new_figure

    def engine(width, height, margins=None):
        return fixed(width, height)

    with tempfile.TemporaryDirectory() as out:
        calls = figure_calls(out)
        canvas.require_matplotlib()
        try:
            rows, totals = time_figures(calls, out, args.repeat, fixed, engine)
        finally:
            for m in MODULES:
                setattr(m, "_figure" if m is figures else "new_figure", fixed)
    lines = ["# The figures of `reproduce`: fixed layout against the constrained layout engine "
             "(`python benchmarks/figures.py`)", "", machine_report(("numpy", "matplotlib")),
             f"Load average (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}", "",
             f"CPU seconds per figure (this process), median of {args.repeat}, the two layouts alternating. "
             "The engine's figures keep everything else of the fixed ones (legends placed below the "
             "panels, colour bar sizes): the time of the layout alone.", "",
             "| figure | constrained layout s | fixed layout s | ratio |", "|---|---|---|---|", *rows,
             f"| **all {len(rows)}** | {totals['engine']:.2f} | {totals['fixed']:.2f} | "
             f"{totals['engine'] / totals['fixed']:.2f}x |"]
    publish(lines, "figures", write=args.write)


def time_figures(calls, out, repeat, fixed, engine):
    """Per figure the median CPU time of each layout: table rows and the totals."""
    rows, totals = [], {"fixed": 0.0, "engine": 0.0}
    for plot, a, k in calls:
        times = {"fixed": [], "engine": []}
        path = next(v for v in a if isinstance(v, Path)).name
        for r in range(repeat + 1):            # the first round untimed (caches)
            for name, make in (("fixed", fixed), ("engine", engine)):
                for m in MODULES:
                    setattr(m, "_figure" if m is figures else "new_figure", make)
                a2 = [Path(out) / f"{name}_{path}" if isinstance(v, Path) else v for v in a]
                t = cpu()
                plot(*a2, **k)
                if r:
                    times[name].append(cpu() - t)
        med = {name: statistics.median(v) for name, v in times.items()}
        for name in totals:
            totals[name] += med[name]
        rows.append(f"| {plot.__name__} ({path}) | {med['engine']:.3f} | {med['fixed']:.3f} | "
                    f"{med['engine'] / med['fixed']:.2f}x |")
    return rows, totals


if __name__ == "__main__":
    main()
