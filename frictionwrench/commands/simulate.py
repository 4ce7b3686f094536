"""``frictionwrench simulate``: time stepping of the push (docs/simulation.md)."""

import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.output import check_output_path, run_metadata
from ..io.tables import csv_metadata_path, write_csv, write_parquet
from ..simulation import simulate
from ._common import add_mu_object, add_problem_options, configuration, load, numbers, with_mu_object, wrote
from ._progress import ProgressBar


def add_parser(sub):
    p = sub.add_parser("simulate", help="time-stepping simulation of the push (Moreau-Jean)")
    add_problem_options(p, scenario_default=2)
    p.add_argument("--tau", help="constant joint torques in N m, comma-separated")
    p.add_argument("--tau-table", help="CSV of torques over time: a header, then rows t, tau_1 .. tau_na "
                   "(s, N m), interpolated linearly")
    p.add_argument("--duration", type=float, default=1.0, help="simulated time in s")
    p.add_argument("--dt", type=float, default=1e-3, help="time step in s")
    p.add_argument("--theta", type=float, default=1.0, help="theta of the theta-method, 0.5 .. 1")
    p.add_argument("--restitution", type=float, default=0.0, help="Newton's restitution at the object, 0 .. 1")
    p.add_argument("--mu-ground", help="the object's friction on the ground, >= 0 (default: the problem's)")
    add_mu_object(p)
    p.add_argument("--record-every", type=int, default=1, help="keep every k-th step")
    p.add_argument("--engine", default="compiled", choices=("compiled", "reference"),
                   help="compiled loop, or the reference solvers at every step")
    p.add_argument("--out", help="trajectory table to write: .parquet (the dask extra) or .csv (+ .json)")
    p.add_argument("--animate", help="animation to write: .gif, or .mp4 where ffmpeg is installed")
    p.add_argument("--plot", help="figure to write (.png, .pdf, ...): object displacement, wheel slip, energy")
    p.add_argument("--fps", type=int, default=25, help="frames per simulated second of the animation")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)


def _torques(args, n_a):
    if (args.tau is None) == (args.tau_table is None):
        raise InputError("give exactly one of --tau (constant torques) or --tau-table (a CSV over time)")
    if args.tau is not None:
        return numbers("--tau", args.tau, n_a)
    path = Path(args.tau_table)
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as exc:
        raise InputError(f"--tau-table {str(path)!r}: cannot read a CSV of numbers ({exc})") from None
    if table.shape[1] != 1 + n_a:
        raise InputError(f"--tau-table {str(path)!r} needs {1 + n_a} columns (t, then {n_a} torques), "
                         f"got {table.shape[1]}")
    return table


def _check_outputs(args):
    from ..plotting.canvas import check_figure_path, check_matplotlib
    from ..plotting.simulation import check_animation_path

    if args.out is not None:
        out = check_output_path(args.out, "--out")
        if out.suffix.lower() not in (".parquet", ".csv"):
            raise InputError(f"--out {args.out!r} needs the suffix .parquet or .csv")
        if out.suffix.lower() == ".csv":
            check_output_path(csv_metadata_path(out), "--out (its .json metadata)")
    if args.animate is not None:
        check_output_path(args.animate, "--animate")
        check_animation_path(args.animate)
    if args.plot is not None:
        check_output_path(args.plot, "--plot")
        check_figure_path(args.plot, "--plot")
    if args.animate is not None or args.plot is not None:
        check_matplotlib()


def run(args):
    _check_outputs(args)
    problem = with_mu_object(args, load(args))
    joints, q = configuration(args, problem)
    task = problem.task
    torques = _torques(args, task.snake.n_joints)
    geometry = problem.geometry
    if args.mu_ground is not None:
        from dataclasses import replace

        geometry = replace(geometry, mu_ground=numbers("--mu-ground", args.mu_ground, 1)[0])
    bar = None if args.no_progress else ProgressBar(f"simulate {problem.name}")
    t0 = time.perf_counter()
    traj = simulate(task, q, torques, args.duration, args.dt, scenario=args.scenario, theta=args.theta,
                    restitution=args.restitution, geometry=geometry, record_every=args.record_every,
                    engine=args.engine, progress=bar)
    run_time = time.perf_counter() - t0
    summary = traj.summary()
    summary["joints_deg"] = joints.tolist()
    written = _write(args, problem, traj, summary, run_time)
    if written:
        wrote(*written)
    if args.json:
        return summary
    e = summary["energy"]
    pose = summary["final_object_pose"]
    return "\n".join([
        f"{problem.name}, joints {joints.tolist()} deg, scenario {args.scenario}, {summary['steps']} steps of "
        f"{args.dt:g} s",
        f"  object at t = {summary['final_time']:g} s: x {pose['x']:.6g} m, y {pose['y']:.6g} m, angle "
        f"{pose['angle_deg']:.4g} deg; moved {summary['object_displacement']:.4g} m",
        f"  contact time {summary['contact_time']:.4g} s, largest wheel slip {summary['largest_wheel_slip']:.3g} m/s",
        f"  energy: work {e['work']:.6g} J = kinetic {e['kinetic_final'] - e['kinetic_initial']:.6g} + dissipated "
        f"{e['dissipated']:.6g} + scheme {e['scheme']:.6g} + velocity terms {e['velocity_terms']:.3g} "
        f"(balance error {e['balance_error']:.2e} J)",
        f"  largest rotation of a link in one step {summary['largest_rotation_per_step_deg']:.3g} deg"
        + ("  (large: the explicit velocity terms want a smaller --dt)"
           if summary["largest_rotation_per_step_deg"] > 2 else "")])


def _write(args, problem, traj, summary, run_time):
    written = []
    if args.out is not None:
        options = {k: v for k, v in vars(args).items() if k not in ("func",)}
        meta = run_metadata(problem, options, run_time)
        meta["summary"] = summary
        meta["columns"] = {"lam": traj.lam_names, "states": traj.state_names}
        out = Path(args.out)
        if out.suffix.lower() == ".parquet":
            written.append(write_parquet(out, [traj.columns()], meta))
        else:
            written += list(write_csv(out, [traj.columns()], meta))
    if args.animate is not None:
        from ..plotting.simulation import animate

        written.append(animate(traj, args.animate, fps=args.fps))
    if args.plot is not None:
        from ..plotting.simulation import plot_trajectory

        written.append(plot_trajectory(traj, args.plot))
    return written
