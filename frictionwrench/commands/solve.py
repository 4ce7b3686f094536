"""``frictionwrench solve``: contact forces for one torque."""

import numpy as np

from ..contact import ContactSystem, solve_contact
from ._common import add_mu_object, add_problem_options, configuration, friction_text, load, numbers, with_mu_object


def add_parser(sub):
    p = sub.add_parser("solve", help="contact forces for one torque")
    add_problem_options(p, scenario_default=2)
    p.add_argument("--tau", required=True, help="joint torques in N m, comma-separated")
    p.add_argument("--solver", default="exact", help="box-LCP backend (see available_solvers()); with friction "
                   "at a contact: exact (Lemke and the exact pattern solve), lemke or enumerate; with a coulomb or "
                   "limit-surface ground: a cone-program backend (available_socp_solvers())")
    add_mu_object(p, "; lambda then lists each contact's normal and tangential force before the wheels")
    p.set_defaults(func=run)


def run(args):
    problem = with_mu_object(args, load(args))
    joints, q = configuration(args, problem)
    tau = numbers("--tau", args.tau, problem.task.snake.n_joints)
    system = ContactSystem.assemble(problem.task, q, args.scenario)
    sol = solve_contact(system, tau, solver=args.solver)
    if args.json:
        return {**sol.to_dict(), "rows": system.row_names}
    task = problem.task
    if task.ground is not None:
        links = task.ground_contacts().links
        states = "ground " + (", ".join(f"link {k + 1} {s}" for k, s in zip(links, sol.ground)) or "(no friction)")
    else:
        states = "wheels " + (", ".join(f"link {k + 1} {w}" for k, w in zip(task.wheel_links, sol.wheels)) or "(none)")
    units = " (N m at the ground's m rows)" if task.ground is not None and task.ground.model == "limit-surface" else ""
    return "\n".join([
        f"{problem.name}, joints {joints.tolist()} deg, scenario {args.scenario}, tau {tau.tolist()} N m, "
        f"{friction_text(task)}",
        f"  contact {sol.contact if isinstance(sol.contact, str) else ', '.join(sol.contact)}, {states}",
        f"  lambda = {np.array2string(sol.lam, precision=6)} N{units}",
        f"  a_obj  = {np.array2string(sol.a_obj, precision=6)} (m/s^2, m/s^2, rad/s^2)",
        f"  ||lambda||^2 = {sol.lambda_norm2:.6g}, ||a_obj||^2 = {sol.a_obj_norm2:.6g}, "
        f"||f||^2 = {sol.f_norm2:.6g} W/s",
        f"  natural-map residual {sol.kkt_residual:.2e} ({sol.solver})"])

