"""``cvxpy-<name>``: the cone program through cvxpy, compiled once per structure and re-solved (DPP).

In the variables ``x = lam / sig`` (:meth:`._layout.Layout.problems`), per size and structure (which
bounds are finite, which rows form balls) the problem

    minimize 0.5 ||F^T x||^2 + c^T x   s.t.  x_i = lo_i (lo_i = hi_i), lo_i <= x_i, x_j <= hi_j,  ||x_k|| <= 1

is built once with Parameters ``F`` (a factor of ``sig D sig = F F^T``: a parameter times the variable
is DPP, a quadratic form with a parameter matrix is not), ``c`` and the finite bounds, so cvxpy
canonicalizes it once; each problem sets the values and calls the solver (``CLARABEL`` or ``SCS``,
``tol`` mapped onto its settings).
"""

import cvxpy as cp
import numpy as np

from ..backend import BackendOutput, Capabilities
from ..cvxpy_ import solve_compiled

#: cvxpy solver name -> its settings for a tolerance ``tol``
SETTINGS = {
    "CLARABEL": lambda t: {"tol_gap_abs": t, "tol_gap_rel": t, "tol_feas": t, "max_iter": 500},
    "SCS": lambda t: {"eps_abs": t, "eps_rel": t, "max_iters": 200000},
}

_compiled = {}


class CvxpySOCP:
    """A ``cvxpy-<method>`` cone-program backend (see the module docstring)."""

    capabilities = Capabilities()
    options = {"tol": None}

    def __init__(self, name, method):
        self.name, self.method = name, method

    def solve(self, L, tol=1e-10):
        return BackendOutput.from_strings(*_solve(L, self.method, tol))


def make(name, method):
    return CvxpySOCP(name, method)


def available(method):
    """True when cvxpy has the solver ``method`` installed."""
    return method in cp.installed_solvers()


def _problem(n, fixed, low, up, balls):
    key = (n, fixed, low, up, balls)
    if key not in _compiled:
        x = cp.Variable(n)
        F, c = cp.Parameter((n, n)), cp.Parameter(n)
        fx, lo, hi = cp.Parameter(len(fixed)), cp.Parameter(len(low)), cp.Parameter(len(up))
        cons = (([x[list(fixed)] == fx] if fixed else []) + ([x[list(low)] >= lo] if low else [])
                + ([x[list(up)] <= hi] if up else []) + [cp.norm(x[list(b)], 2) <= 1 for b in balls])
        prob = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(F.T @ x) + c @ x), cons)  # DPP
        _compiled[key] = (prob, x, F, c, fx, lo, hi)
    return _compiled[key]


def _solve(L, method, tol):
    N, n = L.c.shape
    lam = np.full((N, n), np.nan)
    status = np.empty(N, dtype=object)
    settings = SETTINGS[method](float(tol))
    for k, Dk, ck, lok, hik, sig, balls, new_D, new_b in L.problems():
        if new_b:
            fixed = tuple(int(i) for i in np.flatnonzero(lok == hik))
            low = tuple(int(i) for i in np.flatnonzero(np.isfinite(lok) & (lok != hik)))
            up = tuple(int(i) for i in np.flatnonzero(np.isfinite(hik) & (lok != hik)))
            prob, x, Fp, cp_, fx, lo_p, hi_p = _problem(n, fixed, low, up,
                                                        tuple(tuple(int(i) for i in b) for b in balls))
            fx.value, lo_p.value, hi_p.value = lok[list(fixed)], lok[list(low)], hik[list(up)]
        if new_D or new_b:
            vals, vecs = np.linalg.eigh(sig[:, None] * Dk * sig[None, :])
            Fp.value = vecs * np.sqrt(np.maximum(vals, 0.0))
        cp_.value = sig * ck
        value, status[k] = solve_compiled(prob, x, method, settings)
        if value is not None:
            lam[k] = sig * value
    return lam, status, {}
