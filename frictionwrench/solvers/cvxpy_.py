"""``cvxpy-<name>``: the box QP through cvxpy, compiled once and re-solved (DPP).

Per size ``n`` and pattern of finite bounds, the problem

    minimize 0.5 ||F^T lam||^2 + c^T lam   s.t.  lam_i >= lo_i, lam_j <= hi_j (finite ones)

is built once with Parameters ``F`` (a factor of ``D = F F^T``: quadratic forms with
a parameter matrix are not DPP, a parameter times the variable is), ``c`` and the
finite bounds, so cvxpy canonicalizes it once; each problem only sets the parameter
values and calls the solver. ``F = V sqrt(max(Lambda, 0))`` from ``eigh(D)`` is exact
for PSD ``D``, singular included. ``tol`` is mapped onto the solver's own settings
(``TOLERANCES``); cvxpy's per-solve overhead makes this the slowest way in.
"""

import contextlib
import warnings

import cvxpy as cp

import numpy as np

from ._batch import problems, quiet_stdout
from .backend import QPModelBackend


#: cvxpy solver name -> its settings for a tolerance ``tol``
TOLERANCES = {
    "CLARABEL": lambda t: {"tol_gap_abs": t, "tol_gap_rel": t, "tol_feas": t},
    "OSQP": lambda t: {"eps_abs": t, "eps_rel": t, "polishing": True, "max_iter": 100000},
    "SCS": lambda t: {"eps_abs": t, "eps_rel": t, "max_iters": 100000},
    "PIQP": lambda t: {"eps_abs": t, "eps_rel": t, "eps_duality_gap_abs": t, "eps_duality_gap_rel": t},
    # cvxpy 1.9's warm re-solve through PROXQP calls proxsuite 0.8's update() with a wrong keyword
    "PROXQP": lambda t: {"eps_abs": t, "eps_rel": 0.0, "warm_start": False},
    "DAQP": lambda t: {"primal_tol": t, "dual_tol": t},
}


_compiled = {}


def make(name, method):
    return QPModelBackend(name, method, _solve, solve_qp)


def available(method):
    """True when cvxpy has the solver ``method`` installed."""
    return method in cp.installed_solvers()


def _problem(n, low, up):
    key = (n, low, up)
    if key not in _compiled:
        x = cp.Variable(n)
        F = cp.Parameter((n, n))
        c = cp.Parameter(n)
        lo = cp.Parameter(len(low))
        hi = cp.Parameter(len(up))
        cons = ([x[list(low)] >= lo] if low else []) + ([x[list(up)] <= hi] if up else [])
        prob = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(F.T @ x) + c @ x), cons)  # DPP
        _compiled[key] = (prob, x, F, c, lo, hi)
    return _compiled[key]


def _solve(D, c, lo, hi, method, tol):
    """Batch interface (see registry); ``method`` is the cvxpy solver name; ``tol``'s default
    per backend is in the tolerance table."""
    N, n = c.shape
    lam = np.full((N, n), np.nan)
    status = np.empty(N, dtype=object)
    settings = TOLERANCES.get(method, lambda t: {})(float(tol))
    with quiet_stdout() if method == "OSQP" else contextlib.nullcontext():  # OSQP prints regardless
        for k, Dk, ck, lok, hik, new_D, new_b in problems(D, c, lo, hi):
            if new_b:
                low = tuple(np.flatnonzero(np.isfinite(lok)))
                up = tuple(np.flatnonzero(np.isfinite(hik)))
                prob, x, Fp, cp_, lo_p, hi_p = _problem(n, low, up)
                lo_p.value, hi_p.value = lok[list(low)], hik[list(up)]
            if new_D or new_b:
                vals, vecs = np.linalg.eigh(Dk)
                Fp.value = vecs * np.sqrt(np.maximum(vals, 0.0))
            cp_.value = ck
            value, status[k] = solve_compiled(prob, x, method, settings)
            if value is not None:
                lam[k] = value
    return lam, status, {}


def solve_compiled(prob, x, method, settings):
    """``prob.solve`` through ``method``: ``(x's value or None, status)``, ``"solved"`` where cvxpy says
    optimal (its warnings silenced: frictionwrench's residual judges the answer)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=method, **settings)
    except cp.error.SolverError as exc:
        return None, f"cvxpy {method}: {exc}"
    return x.value, "solved" if prob.status == cp.OPTIMAL else f"cvxpy {method}: {prob.status}"


def solve_qp(P, q, G, h, method, tol):
    """``min 0.5 x^T P x + q^T x  s.t.  G x <= h, x >= 0`` (one problem): ``(x, status)``;
    ``tol``'s default is the tolerance table's ``lcp_tol``."""
    x = cp.Variable(q.size)
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(P)) + q @ x), [G @ x <= h, x >= 0])
    try:
        with quiet_stdout() if method == "OSQP" else contextlib.nullcontext():
            prob.solve(solver=method, **TOLERANCES.get(method, lambda t: {})(float(tol)))
    except cp.error.SolverError as exc:
        return np.full(q.size, np.nan), f"cvxpy {method}: {exc}"
    status = "solved" if prob.status == cp.OPTIMAL else f"cvxpy {method}: {prob.status}"
    return (np.full(q.size, np.nan) if x.value is None else x.value), status
