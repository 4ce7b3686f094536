"""``frictionwrench continuation``: from scenario 1 (mu_s = 0) to scenario 3, and mu_crit."""

import numpy as np

from ..contact import ContactSystem
from ..errors import InputError
from ..io.output import check_output_path
from ..studies.continuation import friction_curves
from ..studies.friction_path import friction_path
from ..plotting.canvas import check_figure_path
from ._common import MU_HELP, configuration, friction_text, load, numbers, wrote


def add_parser(sub):
    p = sub.add_parser("continuation", help="Psi_max and Omega_max against mu_s, mu_crit, exact paths lambda(mu_s)",
                       description="Psi_max(mu_s) and Omega_max(mu_s) from mu_s = 0 (scenario 1) to mu_crit, "
                                   "where scenario 2 equals scenario 3; with --tau the exact piecewise-affine "
                                   "path lambda(mu_s) of one torque and its breakpoints.")
    p.add_argument("--problem", default="reyes2017", help="problem name or path to a TOML file")
    p.add_argument("--joints", help="joint angles in deg, comma-separated (default: the problem's example)")
    p.add_argument("--base", default="0,0,0", help="base pose x,y,theta_deg (m, m, deg)")
    p.add_argument("--mu", help=MU_HELP + "; marked on the curves and compared with mu_crit")
    p.add_argument("--mu-grid", help="friction coefficients of the curves, comma-separated, >= 0 "
                                     "(default: an adaptive grid from 0 to mu_crit)")
    p.add_argument("--tau", help="joint torques in N m: print the exact path lambda(mu_s) of this torque")
    p.add_argument("--plot", metavar="FILE", help="draw the curves (or, with --tau, the path) into FILE (.png, .pdf)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _path(args, problem, joints, q):
    if args.mu_grid is not None:
        raise InputError("--mu-grid sets the grid of the curves; with --tau the path is exact for every mu_s, "
                         "drop --mu-grid")
    tau = numbers("--tau", args.tau, problem.task.snake.n_joints)
    path = friction_path(ContactSystem.assemble(problem.task, q, 2), tau)
    if args.plot:
        from ..plotting.continuation import plot_friction_path

        plot_friction_path(path, args.plot, title=f"{problem.name}, joints {joints.tolist()} deg, "
                                                  f"tau {tau.tolist()} N m")
        wrote(args.plot)
    if args.json:
        return path.to_dict()
    lines = [f"{problem.name}: exact friction path, joints {joints.tolist()} deg, tau {tau.tolist()} N m",
             "lambda is affine between breakpoints and constant after the last (scenario 3)",
             f"{'mu_s':>12}  lambda [N] ({', '.join(path.row_names)})  pattern from here on"]
    for mu, lam, states in zip(path.breakpoints, path.lam, path.states):
        lines.append(f"{mu:>12.6g}  {np.array2string(lam, precision=6)}  {', '.join(states)}")
    return "\n".join(lines)


def run(args):
    if args.plot:
        check_output_path(check_figure_path(args.plot, "--plot"), "--plot")  # before any computation
    problem = load(args)
    joints, q = configuration(args, problem)
    if args.tau is not None:
        return _path(args, problem, joints, q)
    mu = None
    if args.mu_grid is not None:
        mu = numbers("--mu-grid", args.mu_grid)
        if np.any(mu < 0):
            raise InputError(f"--mu-grid values must be >= 0, got {args.mu_grid!r}")
    curves = friction_curves(problem.task, q, mu)
    if args.plot:
        from ..plotting.continuation import plot_friction_curves

        plot_friction_curves(curves, args.plot, mu_s=problem.task.mu,
                             title=f"{problem.name}, joints {joints.tolist()} deg")
        wrote(args.plot)
    if args.json:
        out = curves.to_dict()
        if out["critical_wheel_link"] is not None:   # the link number as problem files count it
            out["critical_wheel_link"] += 1
        return out
    crit = curves.critical
    ground = problem.task.ground is not None
    name = "mu_lat" if ground else "mu_s"       # a ground's scale: its largest mu_lat, the ratios kept
    where = (f"the ground contact of link {crit.wheel_link + 1}" if ground else
             f"the wheel on link {crit.wheel_link + 1 if crit.wheel_link is not None else '-'}")
    how = " (a search over torque directions, docs/model.md section 10)" if ground else ""
    lines = [f"{problem.name}: friction continuation, joints {joints.tolist()} deg, {friction_text(problem.task)}",
             f"mu_crit = {crit.mu_crit:.6g}{how} (reached by {where}, contact {crit.contact}, tau "
             f"{np.array2string(crit.tau, precision=5)} N m); the problem's {name} = {problem.task.mu:g}",
             f"scenario 1: Psi_max {curves.s1.psi_max:.6g}, Omega_max {curves.s1.omega_max:.6g} W/s; "
             f"scenario 3: Psi_max {curves.s3.psi_max:.6g}, Omega_max {curves.s3.omega_max:.6g} W/s",
             f"{name:>10} {'Psi_max [W/s]':>14} {'Omega_max [W/s]':>16}  method"]
    for m, a, b, how in zip(curves.mu, curves.psi_max, curves.omega_max, curves.method):
        lines.append(f"{m:>10.5g} {a:>14.6g} {b:>16.6g}  {how}")
    return "\n".join(lines)
