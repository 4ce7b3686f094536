"""``solve_friction_contact_3d``: the 3-D friction-contact problem in Siconos' form.

Find ``r`` with ``u = M r + q`` and, per contact ``i`` (rows ``3i`` normal, ``3i + 1``,
``3i + 2`` tangential), De Saxce's complementarity ``K_i ∋ r_i _|_ u_i + [mu_i ||u_t,i||, 0, 0]
∈ K_i*`` over the Coulomb cone ``K_i = {||r_t|| <= mu_i r_n}``: separation, sticking, or sliding
with the friction force against the sliding velocity (``_core``). Units are the caller's
(forces or impulses ``r``, velocities ``u``), frames those of the rows. Backends (one module
each): ``nsgs``, ``fixed_point``, ``newton`` (Coulomb solvers) and ``convex`` (the relaxation: a
different model). The public entry point is ``frictionwrench.solve_friction_contact(...,
dimension=3)``; the results are :class:`~frictionwrench.solvers.fc2d.FrictionContactResult`.
Measurements: ``benchmarks/results/friction_contact.md``.
"""

import time

import numpy as np

from ...errors import InputError, MissingDependency
from ..fc2d import FrictionContactResult
from .._inputs import friction_prepared
from ..registry import Entry, friction_backend, load_backend
from . import _certify
from ._core import STATE_NAMES, abh_error, check_problem, coulomb_residual, equilibrate, states

#: one module per backend (``solve(M, q, mu, tol, **options)`` and its ``OPTIONS``), imported when first used
BACKENDS = {
    "nsgs": Entry("frictionwrench.solvers.fc3d.nsgs", "numba"),
    "fixed_point": Entry("frictionwrench.solvers.fc3d.fixed_point", "clarabel", "solvers"),
    "newton": Entry("frictionwrench.solvers.fc3d.newton"),
    "convex": Entry("frictionwrench.solvers.fc3d.convex", "clarabel", "solvers"),
}
_loaded = {}
#: the default's chain (benchmarks/results/friction_contact.md): nsgs with a short sweep budget
#: (it solves the small and most of the medium problems of the collection in a few sweeps and a
#: polish), semismooth Newton from its iterate (it ends the stalled sweeps on rank-deficient
#: stacks), the fixed point on De Saxce's cone from the best answer so far (it solves the
#: capsule sets where both stall), then long nsgs and Newton again from the best.
DEFAULT_CHAIN = (("nsgs", {"max_sweeps": 300}), ("newton", {"max_iter": 50}),
                 ("fixed_point", {"max_iter": 60}), ("nsgs", {"max_sweeps": 5000}), ("newton", {"max_iter": 100}))


def _run(name, P, mu, tol, options):
    """Backend ``name`` on the equilibrated problem ``P``: ``(r, status, extras, residual)``,
    ``r`` in the caller's units, its residual on the caller's problem."""
    backend, options = friction_backend(name, BACKENDS, _loaded, P, options)
    r, status, extras = backend.solve(P.Ms, P.qs, mu, tol=tol, **options)
    r = r * P.scale
    return r, status, extras, coulomb_residual(P.M, P.q, mu, r)


def _default(P, mu, tol):
    """The chain of :data:`DEFAULT_CHAIN`, each warm-started from the best answer so far; the
    best answer found (smallest residual), never a worse later one."""
    best, tried = None, []
    for name, opts in DEFAULT_CHAIN:
        t0 = time.perf_counter()
        warm = {"r0": best[0]} if best is not None and name != "convex" else {}
        try:
            out = _run(name, P, mu, tol, {**opts, **warm})
        except (InputError, MissingDependency) as exc:   # fixed_point: a nonsymmetric M, or no clarabel
            tried.append({"solver": name, "status": str(exc), "residual": np.inf,
                          "seconds": time.perf_counter() - t0})
            continue
        tried.append({"solver": name, "status": out[1], "residual": out[3], "seconds": time.perf_counter() - t0})
        if best is None or out[3] < best[3]:
            best = (*out, name)
        if best[3] <= tol:
            break
    r, status, extras, res, name = best
    return r, status, {**extras, "tried": tried}, name, res


def solve_friction_contact_3d(M, q, mu, solver=None, *, tol=1e-10, **options):
    """Solve the 3-D friction-contact problem ``u = M r + q`` with Coulomb's law per contact.

    Parameters
    ----------
    M : array_like or scipy.sparse matrix, (3n, 3n)
        Delassus matrix in the contact frames (rows/columns ``3i`` normal, ``3i+1``, ``3i+2``
        tangential).
    q : array_like, (3n,)
        Free velocities.
    mu : float or array_like, (n,)
        Friction coefficients, ``>= 0``.
    solver : {None, "nsgs", "fixed_point", "newton", "convex"}
        None: the chain :data:`DEFAULT_CHAIN` (``extras["tried"]``), returning the best answer.
    tol : float
        Coulomb residual (``FrictionContactResult.residual``) at or below which an answer counts
        as a solution (default 1e-10).
    **options
        Options of the named backend (each module's ``OPTIONS``); not with ``solver=None``.

    Returns
    -------
    FrictionContactResult
        As in 2-D, with ``error`` Acary-Bremond-Huber's ``||F(r)|| / ||q||`` (``_core.abh_error``),
        ``states`` ``"separated"``, ``"stick"`` or ``"slide"``, ``unique`` from ``_certify``.
    """
    t0 = time.perf_counter()
    P, mu, tol = friction_prepared(M, q, mu, tol, solver, options, check_problem, equilibrate)
    M, q, Ms, qs, scale = P.M, P.q, P.Ms, P.qs, P.scale
    if solver is None:
        r, status, extras, solver, residual = _default(P, mu, tol)
    elif solver not in BACKENDS:
        raise InputError(f"solver must be None or one of {sorted(BACKENDS)}, got {solver!r}")
    else:
        r, status, extras, residual = _run(solver, P, mu, tol, options)
    ok = status.startswith("solved") and residual <= tol
    if status.startswith("solved") and not ok:
        status = f"inaccurate: Coulomb residual {residual:.3g} above tol {tol:.3g}"
    unique = _certify.unique(Ms, qs, mu) if ok else None
    return FrictionContactResult(r, M @ r + q, bool(ok), status, abh_error(M, q, mu, r), states(Ms, qs, mu, r / scale),
                                 solver, unique, time.perf_counter() - t0, extras, residual)


def warm_up():
    """Load the compiled kernels (from the disk cache, or compile them), so that the time of a
    later solve is the solve's own."""
    load_backend("nsgs", BACKENDS, _loaded).warm_up()
    _certify.unique(np.eye(3), np.array([-1.0, 0.5, 0.0]), np.array([0.5]))


__all__ = ["solve_friction_contact_3d", "BACKENDS", "STATE_NAMES", "DEFAULT_CHAIN", "warm_up"]
