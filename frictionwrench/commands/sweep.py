"""``frictionwrench sweep``: Psi_max and Omega_max of every configuration of a joint grid (CSV + JSON)."""

from ..errors import InputError
from ..io.output import check_output_path
from ..io.problem import LIMITS, check_grid_size, grid_values
from ..studies import sweep, write_sweep
from ..io.tables import csv_metadata_path
from ._common import add_mu_object, add_problem_options, load, numbers, with_mu_object, wrote
from ._progress import ProgressBar
from ._study import add_study_options, guard_plain, is_study, run_study


def add_parser(sub):
    p = sub.add_parser("sweep", help="Psi_max and Omega_max over the joint grid, written as CSV + JSON metadata")
    add_problem_options(p, scenario_default=2, joints=False)
    p.add_argument("--out", default="sweep.csv", help="CSV file to write; the metadata go beside it (.json)")
    p.add_argument("--grid", help="joint values START,STOP,STEP in deg for every joint (default: the problem's)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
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
    if is_study(args):      # chunked, streamed to disk: the configurations are never all in memory
        return run_study(args, problem, grid, progress)
    # the in-process sweep holds every configuration at once
    check_grid_size(len(problem.grid_deg if grid is None else grid), problem.task.snake.n_joints,
                    "--grid" if args.grid else f"{problem.source}: [grid]")
    guard_plain(args, problem, grid)
    if progress is None and not args.no_progress:
        progress = ProgressBar(f"sweep {problem.name} scenario {args.scenario}")
    result = sweep(problem, args.scenario, grid_deg=grid, progress=progress, workers=args.workers)
    csv_path, json_path = write_sweep(result, csv_path)
    wrote(csv_path, json_path)
    if args.json:
        return {"csv": str(csv_path), "metadata": str(json_path), "configurations": len(result),
                "psi_max": {"min": float(result.psi_max.min()), "mean": float(result.psi_max.mean()),
                            "max": float(result.psi_max.max())},
                "omega_max": {"min": float(result.omega_max.min()), "mean": float(result.omega_max.mean()),
                              "max": float(result.omega_max.max())},
                "run_time": result.run_time, "out": str(csv_path), "chunks": 1, "chunks_reused": 0,
                "seconds": result.run_time, "scheduler": "in-process"}
    return (f"{problem.name}, scenario {args.scenario}: {len(result)} configurations in {result.run_time:.1f} s; "
            f"Psi_max {result.psi_max.min():.4g}..{result.psi_max.max():.4g} W/s, Omega_max "
            f"{result.omega_max.min():.4g}..{result.omega_max.max():.4g} W/s")
