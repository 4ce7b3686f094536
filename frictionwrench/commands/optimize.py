"""``frictionwrench optimize``: the posture within the joint range that maximizes Psi_max or Omega_max."""

import time

import numpy as np

from ._common import add_problem_options, load
from ..studies.pool import available_cores
from ._study import add_scheduler_options, check_workers, client_for, guard, non_negative_int, positive_int

#: the run, as the error of a --workers without --scheduler names it
WHAT = "the posture search"


def add_parser(sub):
    p = sub.add_parser("optimize", help="the posture maximizing Psi_max or Omega_max (multi-start local search)")
    add_problem_options(p, scenario_default=2, joints=False)
    p.add_argument("--objective", choices=("psi", "omega"), default="psi", help="the maximum to maximize")
    p.add_argument("--starts", type=positive_int, default=8, help="local searches (default 8)")
    p.add_argument("--design", type=positive_int, help="Sobol samples whose best start the searches "
                                                        "(default max(64, 16 starts))")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the Sobol design (default 0)")
    add_scheduler_options(p)
    p.set_defaults(func=run)


def _estimate(args, problem, workers):
    """Upper estimate (s): the design in one batch plus every search at its evaluation limit."""
    from ..studies.estimate import pilot
    from ..studies.optimize import design_size
    from ..studies.sampling import SampleSource, joint_limits

    n_a = problem.task.snake.n_joints
    design = design_size(args.design, args.starts)
    cost = pilot(problem, args.scenario, source=SampleSource(design, "sobol", args.seed, *joint_limits(problem)))
    searches = -(-args.starts // workers) * 200 * n_a * cost.seconds(1, 1)
    guard(args, f"optimization: {design} design samples, {args.starts} local searches of at most {200 * n_a} "
                f"evaluations on {workers} worker(s) (an upper bound: every search to its limit)",
          cost.seconds(design, design) + searches)


def run(args):
    from ..studies.optimize import optimize_posture

    check_workers(args, WHAT)
    problem = load(args)
    if args.scheduler is None or args.scheduler == "local":
        _estimate(args, problem, (args.workers or available_cores()) if args.scheduler else 1)
    with client_for(args, WHAT) as (client, workers):
        if args.scheduler not in (None, "local"):
            _estimate(args, problem, workers)
        t0 = time.perf_counter()
        result = optimize_posture(problem, args.scenario, args.objective, starts=args.starts, design=args.design,
                                  seed=args.seed, client=client)
        seconds = time.perf_counter() - t0
    if args.json:
        return {**result.to_dict(), "seconds": seconds}
    return (f"{problem.name}, scenario {args.scenario}: {args.objective}_max = {result.value:.6g} W/s at joints "
            f"{np.round(result.joints_deg, 4).tolist()} deg (Psi_max {result.psi_max:.6g}, Omega_max "
            f"{result.omega_max:.6g} W/s; {result.evaluations} evaluations)")
