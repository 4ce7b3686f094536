"""``clarabel``: the interior-point solver Clarabel through its own Python API.

Supports: dense PSD ``D``, finite bounds as a nonnegative cone (infinite ones are
dropped). The solver is set up once per bound pattern and updated in place with
new ``P``, ``q`` and ``b`` (presolve off, structural zeros kept); an interior-point
method is not warm-started. ``tol`` sets ``tol_gap_abs``, ``tol_gap_rel`` and
``tol_feas``: Clarabel's defaults (1e-8) leave errors above 1e-6 in ``lam``, and so
does 1e-10 on a few of 10^4 benchmark problems; 1e-12 none (benchmarks/solvers.py).
"""

import clarabel
import numpy as np
import scipy.sparse as sp

from ._batch import bound_rows, problems, triu_csc, triu_values
from .backend import BackendOutput, Capabilities


class Clarabel:
    """The ``clarabel`` backend (see the module docstring)."""

    capabilities = Capabilities(monotone_lcp=True, sparse=True)
    options = {"tol": None, "max_iter": 200}

    def __init__(self, name="clarabel"):
        self.name = name

    def solve(self, D, c, lo, hi, tol=1e-12, max_iter=200):
        return BackendOutput.from_strings(*_solve(D, c, lo, hi, tol, max_iter))

    def solve_qp(self, P, q, G, h, tol=1e-10, max_iter=200):
        return solve_qp(P, q, G, h, tol, max_iter)


def make(name="clarabel"):
    return Clarabel(name)


def updatable_settings(tol, max_iter):
    """Clarabel's settings for a solver whose data are updated in place (presolve off, structural
    zeros kept), ``tol`` on the gaps and the feasibility."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.presolve_enable = False
    settings.input_sparse_dropzeros = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = float(tol)
    settings.max_iter = int(max_iter)
    return settings


def _solve(D, c, lo, hi, tol, max_iter):
    N, n = c.shape
    lam = np.full((N, n), np.nan)
    status = np.empty(N, dtype=object)
    iters = np.zeros(N, dtype=np.int64)
    settings = updatable_settings(tol, max_iter)
    solver, key = None, None
    for k, Dk, ck, lok, hik, new_D, new_b in problems(D, c, lo, hi):
        if new_b:
            key_k, A, b = bound_rows(lok, hik)
        if solver is None or key_k != key:
            key = key_k
            cones = [clarabel.NonnegativeConeT(A.shape[0])] if A.shape[0] else []
            solver = clarabel.DefaultSolver(triu_csc(Dk), ck, A, b, cones, settings)
        else:
            solver.update(q=ck, **({"P": triu_values(Dk)} if new_D else {}), **({"b": b} if new_b else {}))
        x, status[k], iters[k] = run(solver)
        if x is None:
            solver = None
            continue
        lam[k] = x
    return lam, status, {"iterations": iters}


def run(solver):
    """``solver.solve()``: ``(x or None where Clarabel raised, status, iterations)``, ``"solved"``
    where Clarabel says so (a solver that raised is not to be updated again)."""
    try:
        sol = solver.solve()
    except Exception as exc:  # noqa: BLE001 -- Clarabel's own errors
        return None, f"clarabel: {type(exc).__name__}: {exc}", 0
    raw = str(sol.status)
    return np.array(sol.x), ("solved" if raw == "Solved" else f"clarabel: {raw}"), sol.iterations


def solve_qp(P, q, G, h, tol=1e-10, max_iter=200):
    """``min 0.5 x^T P x + q^T x  s.t.  G x <= h, x >= 0`` (one problem): ``(x, status)``; its
    default ``tol`` is in the tolerance table (``lcp_tol``)."""
    n = q.size
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = float(tol)
    settings.max_iter = int(max_iter)
    A = sp.vstack([sp.csc_matrix(G), -sp.eye(n)], format="csc")
    sol = clarabel.DefaultSolver(sp.csc_matrix(np.triu(P)), q, A, np.concatenate([h, np.zeros(n)]),
                                 [clarabel.NonnegativeConeT(A.shape[0])], settings).solve()
    return np.array(sol.x), "solved" if str(sol.status) == "Solved" else f"clarabel: {sol.status}"
