"""``frictionwrench fc2d FILE``: solve one Siconos 2-D friction-contact problem file."""

import numpy as np

from ..errors import InputError

#: the backends of :data:`frictionwrench.solvers.fc2d.BACKENDS` (named here: that package imports
#: scipy.sparse, which every other command would then import at start; a test compares the two)
SOLVERS = ("convex", "enumerate", "lemke", "nsgs")


def add_parser(sub):
    p = sub.add_parser("fc2d", help="solve a 2-D friction-contact problem file (Siconos format)")
    p.add_argument("file", help="Siconos FrictionContactProblem text file (dense, sparse block or CSparse)")
    p.add_argument("--solver", choices=SOLVERS,
                   help="backend (default: the fastest exact one for the size, with fallbacks)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _finite(x):
    return [None if not np.isfinite(v) else float(v) for v in x]


def run(args):
    from ..io.siconos import read_siconos_friction_contact
    from ..solvers.fc2d import solve_friction_contact

    problem = read_siconos_friction_contact(args.file)
    if problem.dimension != 2:
        raise InputError(f"{args.file}: dimension {problem.dimension}; fc2d solves 2-D problems only")
    res = solve_friction_contact(problem.M, problem.q, problem.mu, args.solver)
    args.exit_code = 0 if res.success else 3     # the result is printed either way
    out = {"file": str(problem.path), "n_contacts": problem.n_contacts, "storage": problem.storage,
           "r": _finite(res.r), "u": _finite(res.u), "error": float(res.error) if np.isfinite(res.error) else None,
           "residual": float(res.residual) if np.isfinite(res.residual) else None,
           "success": res.success, "status": res.status, "solver": res.solver, "seconds": res.seconds,
           "unique": res.unique, "states": res.states}
    if args.json:
        return out
    counts = {s: res.states.count(s) for s in dict.fromkeys(res.states)}
    lines = [f"{problem.path.name}: {problem.n_contacts} contacts ({problem.storage} storage)",
             f"  solver {res.solver}: {res.status}, error {res.error:.3g}, residual {res.residual:.3g}, {res.seconds:.4g} s, unique {res.unique}",
             f"  states: {', '.join(f'{v} {k}' for k, v in counts.items())}",
             f"  r = {np.array2string(res.r, precision=6, threshold=12)}",
             f"  u = {np.array2string(res.u, precision=6, threshold=12)}"]
    if problem.n_contacts <= 12:
        lines.insert(3, f"  per contact: {res.states}")
    return "\n".join(lines)
