"""``qpsolvers-<name>``: the box QP through qpsolvers' unified API, one call per problem.

``qpsolvers.solve_problem(Problem(D, c, lb=lo, ub=hi), solver=name)``: qpsolvers
converts the box to each backend's own form. ``tol`` is mapped onto the backend's
settings (``TOLERANCES``); ``quadprog`` (a dual active-set method) has none.

HiGHS reads its Hessian as a lower triangle, and qpsolvers 4.11 passes it the full
matrix, which counts every off-diagonal term twice (a wrong answer reported as
found); this module passes ``tril(D)`` to ``highs``. HiGHS's QP solver can also stop
with a variable at 0 strictly inside its bounds although its gradient is not zero
(errors up to 6e-5 in 2 of 5120 benchmark problems); with the variables shifted to
``y = lam - a`` (``a`` a finite bound of each row, so the start 0 is a vertex) the
same problems are exact to 5e-12. What remains is a multiplier tolerance of HiGHS's QP
solver near 1e-5 that no option (optimality, KKT, dual feasibility or residual
tolerances, regularization) nor a scaling of the problem changes: a row a few 1e-6 off
its bound can be returned at it (1 of 4500 benchmark problems at n = 5), which the
residual check reports as inaccurate.
"""

import contextlib

import numpy as np
import qpsolvers
import scipy.sparse as sp

from ._batch import problems, quiet_stdout
from .backend import QPModelBackend


#: qpsolvers backend -> its settings for a tolerance ``tol``
TOLERANCES = {
    "clarabel": lambda t: {"tol_gap_abs": t, "tol_gap_rel": t, "tol_feas": t},
    "osqp": lambda t: {"eps_abs": t, "eps_rel": t, "polishing": True, "max_iter": 100000, "verbose": False},
    "daqp": lambda t: {"primal_tol": t},
    # (with proxqp's default of 10^4 iterations an unbounded problem keeps it busy for a long time)
    "proxqp": lambda t: {"eps_abs": t, "eps_rel": 0.0, "max_iter": 200},
    "piqp": lambda t: {"eps_abs": t, "eps_rel": t, "eps_duality_gap_abs": t, "eps_duality_gap_rel": t},
    # HiGHS regularizes its QP by 1e-7 by default (errors near 1e-5 in lam); 0 fails on singular D
    "highs": lambda t: {"primal_feasibility_tolerance": t, "dual_feasibility_tolerance": t,
                        "qp_regularization_value": 1e-12},
    "quadprog": lambda t: {},
}

#: backends that print although asked not to (OSQP's polishing note, HiGHS's banner)
NOISY = ("osqp", "highs")


def make(name, method):
    return QPModelBackend(name, method, _solve, solve_qp)


def available(method):
    """True when qpsolvers can use the backend ``method``."""
    return method in qpsolvers.available_solvers


def _solve(D, c, lo, hi, method, tol):
    """Batch interface (see registry); ``method`` is the qpsolvers backend name; ``tol``'s
    default per backend is in the tolerance table."""
    N, n = c.shape
    lam = np.full((N, n), np.nan)
    status = np.empty(N, dtype=object)
    settings = TOLERANCES.get(method, lambda t: {})(float(tol))
    with quiet_stdout() if method in NOISY else contextlib.nullcontext():
        for k, Dk, ck, lok, hik, new_D, _ in problems(D, c, lo, hi):
            if new_D:
                P = _hessian(Dk, method)
            a = _shift(lok, hik) if method == "highs" else None
            problem = (qpsolvers.Problem(P, ck, lb=lok, ub=hik) if a is None else
                       qpsolvers.Problem(P, ck + Dk @ a, lb=lok - a, ub=hik - a))
            try:
                sol = qpsolvers.solve_problem(problem, solver=method, **settings)
            except Exception as exc:  # noqa: BLE001 -- qpsolvers re-raises each backend's own errors
                status[k] = f"qpsolvers {method}: {type(exc).__name__}: {exc}"
                continue
            status[k] = "solved" if sol.found else f"qpsolvers {method}: not found"
            if sol.x is not None:
                lam[k] = sol.x if a is None else sol.x + a
    return lam, status, {}


def _sparse(method):
    """True for a backend that takes sparse matrices only (qpsolvers would convert them)."""
    return method in qpsolvers.sparse_solvers and method not in qpsolvers.dense_solvers


def _hessian(D, method):
    """``D`` in the form the backend reads: ``tril`` for HiGHS, CSC for sparse-only backends."""
    if method == "highs":
        return sp.csc_matrix(np.tril(D))
    return sp.csc_matrix(D) if _sparse(method) else D


def _shift(lo, hi):
    """A finite bound of each row (the lower one if finite), 0 for a free row."""
    return np.where(np.isfinite(lo), lo, np.where(np.isfinite(hi), hi, 0.0))


def solve_qp(P, q, G, h, method, tol):
    """``min 0.5 x^T P x + q^T x  s.t.  G x <= h, x >= 0`` (one problem): ``(x, status)``;
    ``tol``'s default is the tolerance table's ``lcp_tol``."""
    n = q.size
    settings = TOLERANCES.get(method, lambda t: {})(float(tol))
    P = _hessian(P, method)
    G = sp.csc_matrix(G) if _sparse(method) else G
    try:
        with quiet_stdout() if method in NOISY else contextlib.nullcontext():
            sol = qpsolvers.solve_problem(qpsolvers.Problem(P, q, G, h, lb=np.zeros(n)), solver=method,
                                          **settings)
    except Exception as exc:  # noqa: BLE001 -- qpsolvers re-raises each backend's own errors
        return np.full(n, np.nan), f"qpsolvers {method}: {type(exc).__name__}: {exc}"
    x = np.full(n, np.nan) if sol.x is None else sol.x
    return x, "solved" if sol.found else f"qpsolvers {method}: not found"
