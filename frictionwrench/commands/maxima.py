"""``frictionwrench maxima``: Psi_max and Omega_max over the torque ellipsoid."""

import numpy as np

from ..contact import ContactSystem
from ..metrics import maxima
from ..model.ground import ground_json
from ._common import add_mu_object, add_problem_options, configuration, friction_text, load, with_mu_object


def add_parser(sub):
    p = sub.add_parser("maxima", help="Psi_max and Omega_max over the torque ellipsoid")
    add_problem_options(p, scenario_default=None)
    add_mu_object(p)
    p.set_defaults(func=run)


def run(args):
    problem = with_mu_object(args, load(args))
    joints, q = configuration(args, problem)
    scenarios = (1, 2, 3) if args.scenario is None else (args.scenario,)
    results = {s: maxima(ContactSystem.assemble(problem.task, q, s)) for s in scenarios}
    if args.json:   # one shape, with or without --scenario
        wheels = [k + 1 for k in problem.task.wheel_links]
        scaled = wheels or problem.task.ground is not None        # mu: the wheels' mu_s or the ground's scale
        return {"problem": problem.name, "joints_deg": joints.tolist(), "mu": problem.task.mu if scaled else None,
                "wheels": wheels, "ground": ground_json(problem.task),
                "scenarios": {str(s): {k: v for k, v in m.to_dict().items() if k != "evaluations"}
                              for s, m in results.items()}}
    wheels = friction_text(problem.task)
    lines = [f"{problem.name}: maxima over the torque ellipsoid, joints {joints.tolist()} deg, {wheels}",
             f"{'scenario':>9} {'Psi_max [W/s]':>14} {'(upper)':>10} {'Omega_max [W/s]':>16} {'(upper)':>10}  "
             "method     tau at Psi_max [N m]"]
    for s, m in results.items():
        lines.append(f"{s:>9} {m.psi_max:>14.6g} {m.psi_max_upper:>10.4g} {m.omega_max:>16.6g} "
                     f"{m.omega_max_upper:>10.4g}  {m.method:<10} {np.array2string(np.asarray(m.tau_psi_max), precision=4)}")
    lines.append("(upper: a certified upper bound of the true maximum; equal to the value where the method is exact)")
    return "\n".join(lines)
