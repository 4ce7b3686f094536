"""The ``frictionwrench`` command line. JSON keys and option names are a fixed contract."""

import argparse
import json
import sys

import numpy as np

from . import __version__
from .contact import ContactSystem, solve_contact
from .errors import FrictionWrenchError, InputError, SolverError
from .io import load_problem
from .metrics import maxima

#: options whose value may start with a minus sign (``--tau -0.05,0.01``)
VALUE_OPTIONS = {"--joints", "--tau", "--base", "--mu", "--tau-max", "--tau-min"}


def _numbers(name, text, count=None):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise InputError(f"{name} needs {count} comma-separated values, got {len(values)}: {text!r}")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{name} must be finite, got {text!r}")
    return np.array(values)


def _setup(args):
    """Problem, task and configuration from the common options."""
    problem = load_problem(args.problem)
    task = problem.task
    if args.mu is not None:
        mu = _numbers("--mu", args.mu, 1)[0]
        if mu < 0:
            raise InputError(f"--mu must be >= 0, got {mu}")
        task = task.with_(mu=mu)
    n_a = task.snake.n_joints
    joints = problem.example_deg if args.joints is None else _numbers("--joints", args.joints, n_a)
    base = _numbers("--base", args.base, 3)
    q = task.snake.configuration(np.radians(joints), [base[0], base[1], np.radians(base[2])])
    return problem, task, joints, q


def _cmd_solve(args):
    problem, task, joints, q = _setup(args)
    system = ContactSystem.assemble(task, q, args.scenario)
    tau = _numbers("--tau", args.tau, task.snake.n_joints)
    sol = solve_contact(system, tau, solver=args.solver)
    if args.json:
        return sol.to_dict()
    lines = [f"{problem.name}, joints {joints.tolist()} deg, scenario {args.scenario}, tau {tau.tolist()} N m",
             f"  contact {sol.contact}, wheels {', '.join(sol.wheels) or '(none)'}",
             f"  lambda = {np.array2string(sol.lam, precision=6)} N",
             f"  a_obj  = {np.array2string(sol.a_obj, precision=6)} (m/s^2, m/s^2, rad/s^2)",
             f"  ||lambda||^2 = {sol.lambda_norm2:.6g}, ||a_obj||^2 = {sol.a_obj_norm2:.6g}, "
             f"||f||^2 = {sol.f_norm2:.6g} W/s",
             f"  natural-map residual {sol.kkt_residual:.2e} ({sol.solver})"]
    return "\n".join(lines)


def _cmd_maxima(args):
    problem, task, joints, q = _setup(args)
    scenarios = (1, 2, 3) if args.scenario is None else (args.scenario,)
    results = {s: maxima(ContactSystem.assemble(task, q, s)) for s in scenarios}
    if args.json:
        out = {s: {k: v for k, v in m.to_dict().items() if k != "evaluations"} for s, m in results.items()}
        return out[args.scenario] if args.scenario is not None else {"scenarios": {str(s): v for s, v in out.items()}}
    lines = [f"{problem.name}: maxima over the torque ellipsoid, joints {joints.tolist()} deg, mu_s = {task.mu}",
             f"{'scenario':>9} {'Psi_max [W/s]':>14} {'Omega_max [W/s]':>16}  method   tau at Psi_max [N m]"]
    for s, m in results.items():
        lines.append(f"{s:>9} {m.psi_max:>14.6g} {m.omega_max:>16.6g}  {m.method:<8} "
                     f"{np.array2string(np.asarray(m.tau_psi_max), precision=4)}")
    return "\n".join(lines)


def _scenario(text):
    if text not in ("1", "2", "3"):
        raise argparse.ArgumentTypeError(f"must be 1, 2 or 3, got {text!r}")
    return int(text)


def build_parser():
    parser = argparse.ArgumentParser(prog="frictionwrench", description=__doc__)
    parser.add_argument("--version", action="version", version=f"frictionwrench {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def common(p, scenario_default):
        p.add_argument("--problem", default="reyes2017", help="problem name or path to a TOML file")
        p.add_argument("--joints", help="joint angles in deg, comma-separated (default: the problem's example)")
        p.add_argument("--base", default="0,0,0", help="base pose x,y,theta_deg (m, m, deg)")
        p.add_argument("--scenario", type=_scenario, default=scenario_default,
                       help="1 no friction, 2 bounded wheels, 3 ideal wheels")
        p.add_argument("--mu", help="friction coefficient, overrides the problem's mu_s")
        p.add_argument("--json", action="store_true", help="print JSON")

    p = sub.add_parser("solve", help="contact forces for one torque")
    common(p, 2)
    p.add_argument("--tau", required=True, help="joint torques in N m, comma-separated")
    p.add_argument("--solver", default="exact", help="box-LCP backend (see available_solvers())")
    p.set_defaults(func=_cmd_solve)
    p = sub.add_parser("maxima", help="Psi_max and Omega_max over the torque ellipsoid")
    common(p, None)
    p.set_defaults(func=_cmd_maxima)
    return parser


def _join_negative_values(argv):
    """``--tau -0.05,0.01`` -> ``--tau=-0.05,0.01`` so argparse does not read an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in VALUE_OPTIONS and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else list(argv)))
    try:
        out = args.func(args)
    except SolverError as exc:
        print(f"frictionwrench: solver failure: {exc}", file=sys.stderr)
        return 3
    except FrictionWrenchError as exc:
        print(f"frictionwrench: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(out, indent=2) if args.json else out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
