"""Options and parsing shared by the subcommands."""

import re

import numpy as np

from ..errors import InputError
from ..io import load_problem
from ..io.schema import LIMITS

#: a decimal number as written on a command line: no ``1_0``, hexadecimal, ``nan`` or ``inf``
NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")

#: ``--mu`` in every subcommand
MU_HELP = ("friction coefficient mu_s of the wheels, >= 0 (default: the problem's [wheels] mu); with a coulomb or "
           "limit-surface [ground]: its largest mu_lat, every mu_long / mu_lat kept")


def friction_text(task):
    """The ground's friction as the outputs name it: the wheels' ``mu_s``, the ground model's
    coefficients, or that there are none (scenario 2 is then scenario 1)."""
    if task.ground is not None:
        g = task.ground_contacts()
        values = lambda a: f"{a[0]:g}" if np.all(a == a[0]) else "[" + ", ".join(f"{v:g}" for v in a) + "]"  # noqa: E731
        return f"{task.ground.model} ground, mu_long = {values(g.mu_long)}, mu_lat = {values(g.mu_lat)}"
    return f"mu_s = {task.mu}" if task.wheel_links else "no wheels (scenario 2 is scenario 1)"


def numbers(name, text, count=None):
    """Comma-separated finite decimal numbers, ``count`` of them if given."""
    parts = [v.strip() for v in text.split(",")]
    bad = [v for v in parts if not NUMBER.fullmatch(v)]
    if bad:
        raise InputError(f"{name} must be comma-separated finite decimal numbers, got {text!r} ({bad[0]!r} is not one)")
    values = np.array([float(v) for v in parts])
    if count is not None and len(values) != count:
        raise InputError(f"{name} needs " + ("one value" if count == 1 else f"{count} comma-separated values")
                         + f", got {len(values)}: {text!r}")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{name} must be finite, got {text!r}")
    return values


def angles(name, text, count=None):
    """Comma-separated joint angles (deg) within the range of problem files' ``example.joints``."""
    values = numbers(name, text, count)
    lo, hi, _ = LIMITS["example.joints"]
    if np.any(values < lo) or np.any(values > hi):
        raise InputError(f"{name} joint angles must lie in {lo:g} .. {hi:g} deg, got {text!r}")
    return values


def scenario(text):
    import argparse

    if text not in ("1", "2", "3"):
        raise argparse.ArgumentTypeError(f"must be 1, 2 or 3, got {text!r}")
    return int(text)


def add_problem_options(p, scenario_default=2, joints=True):
    """``--problem``, ``--mu``, ``--json``, ``--scenario`` and, with ``joints``, ``--joints``, ``--base``."""
    p.add_argument("--problem", default="reyes2017", help="problem name or path to a TOML file "
                   "(default: %(default)s)")
    if joints:
        p.add_argument("--joints", help="joint angles in deg, comma-separated (default: the problem's example)")
        p.add_argument("--base", default="0,0,0", help="base pose x,y,theta_deg (m, m, deg; default: %(default)s)")
    p.add_argument("--scenario", type=scenario, default=scenario_default,
                   help="1 no friction, 2 bounded wheels, 3 ideal wheels (default: "
                        + ("all three" if scenario_default is None else "%(default)s") + ")")
    p.add_argument("--mu", help=MU_HELP)
    p.add_argument("--json", action="store_true", help="print JSON")


def load(args):
    """The problem, with ``--mu`` applied to its task."""
    problem = load_problem(args.problem)
    if args.mu is not None:
        problem = problem.with_task(problem.task.with_(mu=friction(args.mu)))
    return problem


def friction(text):
    """The value of ``--mu``: one friction coefficient in the range of problem files' ``wheels.mu``."""
    mu = numbers("--mu", text, 1)[0]
    lo, hi, _ = LIMITS["wheels.mu"]
    if not lo <= mu <= hi:
        raise InputError(f"--mu must be >= 0 (at most {hi:g}), got {text!r}")
    return mu


def configuration(args, problem):
    """Joint angles (deg) and ``q`` from ``--joints`` and ``--base``."""
    snake = problem.task.snake
    joints = problem.example_deg if args.joints is None else angles("--joints", args.joints, snake.n_joints)
    base = numbers("--base", args.base, 3)
    return joints, snake.configuration(np.radians(joints), [base[0], base[1], np.radians(base[2])])


def wrote(*paths):
    """Say on stderr which files a command wrote."""
    import sys

    print("frictionwrench: wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)


#: ``--mu-object`` of ``solve`` and ``maxima`` (docs/model.md section 9)
MU_OBJECT_HELP = ("friction coefficient at every contact with the object, >= 0 (default: the problem's; 0: "
                  "frictionless, the paper's model)")


def add_mu_object(p, extra=""):
    p.add_argument("--mu-object", help=MU_OBJECT_HELP + extra)


def with_mu_object(args, problem):
    """The problem with ``--mu-object`` applied to its task (unchanged without it)."""
    if args.mu_object is None:
        return problem
    mu = numbers("--mu-object", args.mu_object, 1)[0]
    if not 0 <= mu <= 1e6:
        raise InputError(f"--mu-object must be >= 0 (at most 1e6), got {args.mu_object!r}")
    return problem.with_task(problem.task.with_mu_object(mu))
