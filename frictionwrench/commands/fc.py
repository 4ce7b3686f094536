"""``frictionwrench fc FILE``: solve one Siconos friction-contact problem file, 2-D or 3-D (the
dimension is the file's); ``fc2d`` is the same command under its first name."""

import time

import numpy as np

from ..errors import InputError

#: the backends of :data:`frictionwrench.solvers.fc2d.BACKENDS` and of ``fc3d.BACKENDS`` (named
#: here: those packages import scipy.sparse, which every other command would then import at
#: start; a test compares them)
SOLVERS = {2: ("convex", "enumerate", "lemke", "nsgs"), 3: ("convex", "fixed_point", "newton", "nsgs")}


def add_parser(sub):
    p = sub.add_parser("fc", aliases=["fc2d"],
                       help="solve a 2-D or 3-D friction-contact problem file (Siconos format)")
    p.add_argument("file", help="Siconos FrictionContactProblem text file (dense, sparse block or CSparse)")
    p.add_argument("--solver", choices=sorted(set(SOLVERS[2]) | set(SOLVERS[3])),
                   help=f"backend; 2-D: {', '.join(SOLVERS[2])}; 3-D: {', '.join(SOLVERS[3])} "
                        "(default: a chain chosen by measurement)")
    p.add_argument("--tol", type=float, default=1e-10,
                   help="Coulomb residual (row by row, scale-invariant) at which an answer is accepted")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _finite(x):
    return [None if not np.isfinite(v) else float(v) for v in x]


def _start(dimension):
    """Import the solver of ``dimension`` and load its compiled kernels: ``(solve, seconds)``."""
    t0 = time.perf_counter()
    from ..solvers.fc2d import solve_friction_contact
    if dimension == 3:
        from ..solvers.fc3d import warm_up
        warm_up()
    else:   # a one-contact problem through each compiled backend
        for name in ("nsgs", "lemke"):
            solve_friction_contact(np.eye(2), np.array([-1.0, 0.5]), 0.5, name)
    return solve_friction_contact, time.perf_counter() - t0


def run(args):
    from ..io.siconos import read_siconos_friction_contact

    problem = read_siconos_friction_contact(args.file)
    if args.solver is not None and args.solver not in SOLVERS[problem.dimension]:
        raise InputError(f"--solver {args.solver} does not solve {problem.dimension}-D problems; "
                         f"{problem.dimension}-D solvers: {', '.join(SOLVERS[problem.dimension])}")
    if not (args.tol > 0 and np.isfinite(args.tol)):
        raise InputError(f"--tol must be a finite number > 0, got {args.tol}")
    solve, startup = _start(problem.dimension)
    res = solve(problem, solver=args.solver, tol=args.tol)
    args.exit_code = 0 if res.success else 3     # the result is printed either way
    out = {"file": str(problem.path), "dimension": problem.dimension, "n_contacts": problem.n_contacts,
           "storage": problem.storage, "r": _finite(res.r), "u": _finite(res.u),
           "error": float(res.error) if np.isfinite(res.error) else None,
           "residual": float(res.residual) if np.isfinite(res.residual) else None,
           "success": res.success, "status": res.status, "solver": res.solver, "seconds": res.seconds,
           "startup_seconds": startup, "unique": res.unique, "states": res.states}
    if args.json:
        return out
    counts = {s: res.states.count(s) for s in dict.fromkeys(res.states)}
    lines = [f"{problem.path.name}: {problem.dimension}-D, {problem.n_contacts} contacts ({problem.storage} storage)",
             f"  solver {res.solver}: {res.status}, error {res.error:.3g}, residual {res.residual:.3g}, "
             f"unique {res.unique}",
             f"  time: solve {res.seconds:.4g} s, start-up {startup:.4g} s (imports, compiled kernels)",
             f"  states: {', '.join(f'{v} {k}' for k, v in counts.items())}",
             f"  r = {np.array2string(res.r, precision=6, threshold=12)}",
             f"  u = {np.array2string(res.u, precision=6, threshold=12)}"]
    if problem.n_contacts <= 12:
        lines.insert(4, f"  per contact: {res.states}")
    return "\n".join(lines)
