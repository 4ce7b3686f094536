"""``frictionwrench sweep``: Psi_max and Omega_max of every configuration of a joint grid (CSV + JSON)."""

import numpy as np

from ..errors import InputError
from ..io.output import check_output_path, output_lock
from ..io.grid import check_grid_size, grid_values
from ..io.schema import LIMITS
from ..studies import sweep, write_sweep
from ..io.tables import csv_metadata_path
from ..metrics.piecewise import METRICS, check_metrics
from ._common import add_mu_object, add_problem_options, load, numbers, with_mu_object, wrote
from ._progress import ProgressBar
from ._study import add_study_options, guard_plain, is_study, run_study


def add_parser(sub):
    p = sub.add_parser("sweep", help="Psi_max and Omega_max over the joint grid, written as CSV + JSON metadata")
    add_problem_options(p, scenario_default=2, joints=False)
    p.add_argument("--out", default="sweep.csv", help="CSV file to write; the metadata go beside it (.json)")
    p.add_argument("--grid", help="joint values START,STOP,STEP in deg for every joint (default: the problem's)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--metrics", default="psi,omega",
                   help="the maxima searched where they are not exact (scenario 2): psi, omega or psi,omega; the "
                        "other one is NaN in the CSV (on the 4-joint grid Omega_max alone, exact, takes 0.02x "
                        "the time of both, Psi_max alone 1.01x: benchmarks/results/one_metric.md)")
    add_mu_object(p)
    add_study_options(p)
    p.set_defaults(func=run)


def grid_from(text):
    """``START,STOP,STEP`` (deg) -> the values ``START, START + STEP, .. <= STOP``."""
    start, stop, step = numbers("--grid", text, 3)
    lo, hi, _ = LIMITS["grid.start"]
    if not (lo <= start <= hi and lo <= stop <= hi):
        raise InputError(f"--grid START and STOP must lie in {lo:g} .. {hi:g} deg, got {text!r}")
    return grid_values(start, stop, step, name="--grid")


def run(args, progress=None):
    csv_path = check_output_path(args.out, "--out")
    check_output_path(csv_metadata_path(csv_path), "--out (its .json metadata)")
    problem = with_mu_object(args, load(args))
    grid = None if args.grid is None else grid_from(args.grid)
    metrics = check_metrics(args.metrics, "--metrics")
    if is_study(args):      # chunked, streamed to disk: the configurations are never all in memory
        if metrics != METRICS:
            raise InputError(f"--metrics {args.metrics} applies to the in-process sweep, not to a chunked study "
                             "(--scheduler, --chunk-size, --samples), which searches both")
        return run_study(args, problem, grid, progress)
    # the in-process sweep holds every configuration at once
    check_grid_size(len(problem.grid_deg if grid is None else grid), problem.task.snake.n_joints,
                    "--grid" if args.grid else f"{problem.source}: [grid]")
    if metrics != METRICS and args.scenario == 2 and problem.task.has_friction:
        raise InputError(f"--metrics {args.metrics} applies to the piecewise method; a task with friction at a "
                         "contact (--mu-object > 0) is searched by the method 'sampled', which searches both")
    with output_lock(csv_path, csv_metadata_path(csv_path)):      # (one run at a time writes this pair)
        guard_plain(args, problem, grid)
        if progress is None and not args.no_progress:
            progress = ProgressBar(f"sweep {problem.name} scenario {args.scenario}")
        result = sweep(problem, args.scenario, grid_deg=grid, progress=progress, workers=args.workers,
                       options=None if metrics == METRICS else {"metrics": metrics})
        csv_path, json_path = write_sweep(result, csv_path)
    wrote(csv_path, json_path)
    if args.json:
        return {"csv": str(csv_path), "metadata": str(json_path), "configurations": len(result),
                "psi_max": _stats(result.psi_max), "omega_max": _stats(result.omega_max),
                "run_time": result.run_time, "out": str(csv_path), "chunks": result.chunks, "chunks_reused": 0,
                "seconds": result.run_time,
                "scheduler": "in-process" if result.processes == 1 else f"processes:{result.processes}"}
    ranges = ", ".join(f"{name} " + ("not computed" if _stats(v) is None else f"{v.min():.4g}..{v.max():.4g} W/s")
                       for name, v in (("Psi_max", result.psi_max), ("Omega_max", result.omega_max)))
    return f"{problem.name}, scenario {args.scenario}: {len(result)} configurations in {result.run_time:.1f} s; {ranges}"


def _stats(values):
    """min / mean / max of a sweep column (W/s), None where it was not computed (all NaN)."""
    if np.all(np.isnan(values)):
        return None
    return {"min": float(values.min()), "mean": float(values.mean()), "max": float(values.max())}
