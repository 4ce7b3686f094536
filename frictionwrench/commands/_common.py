"""Options and parsing shared by the subcommands."""

import numpy as np

from ..errors import InputError
from ..io import load_problem


def numbers(name, text, count=None):
    """Comma-separated finite numbers, ``count`` of them if given."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise InputError(f"{name} needs {count} comma-separated values, got {len(values)}: {text!r}")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{name} must be finite, got {text!r}")
    return np.array(values)


def scenario(text):
    import argparse

    if text not in ("1", "2", "3"):
        raise argparse.ArgumentTypeError(f"must be 1, 2 or 3, got {text!r}")
    return int(text)


def add_problem_options(p, scenario_default=2, joints=True):
    """``--problem``, ``--mu``, ``--json``, ``--scenario`` and, with ``joints``, ``--joints``, ``--base``."""
    p.add_argument("--problem", default="reyes2017", help="problem name or path to a TOML file")
    if joints:
        p.add_argument("--joints", help="joint angles in deg, comma-separated (default: the problem's example)")
        p.add_argument("--base", default="0,0,0", help="base pose x,y,theta_deg (m, m, deg)")
    p.add_argument("--scenario", type=scenario, default=scenario_default,
                   help="1 no friction, 2 bounded wheels, 3 ideal wheels")
    p.add_argument("--mu", help="friction coefficient, overrides the problem's mu_s")
    p.add_argument("--json", action="store_true", help="print JSON")


def load(args):
    """The problem, with ``--mu`` applied to its task."""
    problem = load_problem(args.problem)
    if args.mu is not None:
        mu = numbers("--mu", args.mu, 1)[0]
        if mu < 0:
            raise InputError(f"--mu must be >= 0, got {mu}")
        problem = problem.with_task(problem.task.with_(mu=mu))
    return problem


def configuration(args, problem):
    """Joint angles (deg) and ``q`` from ``--joints`` and ``--base``."""
    snake = problem.task.snake
    joints = problem.example_deg if args.joints is None else numbers("--joints", args.joints, snake.n_joints)
    base = numbers("--base", args.base, 3)
    return joints, snake.configuration(np.radians(joints), [base[0], base[1], np.radians(base[2])])
