"""``convex``: the convex relaxation of the 2-D Coulomb problem, a DIFFERENT MODEL.

Dropping De Saxce's term ``mu |u_t|`` from the normal velocity gives the cone complementarity
problem ``C ∋ r  _|_  u = M r + q ∈ C*`` (Anitescu, Math. Program. 105, 2006), with ``C`` the
cones ``|r_t| <= mu r_n``: for symmetric positive semidefinite ``M`` the optimality condition
of the second-order cone program

    min 0.5 r^T M r + q^T r   s.t.  (mu_i r_n,i, r_t,i) in SOC_2,  r_n,i >= 0.

A sliding contact then gets ``u_n = mu |u_t| > 0``: it separates while it slides, which
Coulomb's law forbids, so the answer is a Coulomb solution only where nothing slides. Its
``error`` (the Coulomb natural-map error) is reported like every backend's, and ``success``
only when that error is within ``tol``; ``extras["relaxation_error"]`` is the error in its own
model. Useful for comparison and as a warm start of ``nsgs``. ``M`` must be symmetric up to
``1e-6 max|M|`` (its symmetric part is used: Siconos prints some matrices with 6 digits) and
positive semidefinite. ``engine``: ``"clarabel"`` (its own API, SOC form) or ``"cvxpy"`` (the same
program through cvxpy, solved by Clarabel).
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ...errors import InputError, MissingDependency
from ..cone import project_cone
from ._core import natural_map_error

OPTIONS = {"tol": 1e-10, "engine": "clarabel", "ipm_tol": 1e-10, "max_iter": 200}
ENGINES = ("clarabel", "cvxpy")


def _symmetric_part(M):
    S = (M + M.T) / 2
    asym = abs(M - M.T).max() if sp.issparse(M) else np.abs(M - M.T).max(initial=0.0)
    scale = abs(M).max() if sp.issparse(M) else np.abs(M).max(initial=0.0)
    if asym > 1e-6 * scale:
        raise InputError(f"solver 'convex' needs a symmetric M (the relaxation is a convex program): "
                         f"max|M - M^T| = {asym:.3g} is above 1e-6 max|M| = {1e-6 * scale:.3g}")
    return sp.csc_matrix(S)


def _smallest_eigenvalue(S):
    """Smallest eigenvalue of the symmetric ``S`` (ARPACK above 400 rows; 0 if it does not converge,
    leaving the verdict to the solver)."""
    if S.shape[0] <= 400:
        return np.linalg.eigvalsh(S.toarray()).min()
    try:
        return spla.eigsh(S, k=1, which="SA", return_eigenvectors=False)[0]
    except spla.ArpackNoConvergence:
        return 0.0


def relaxation_error(M, q, mu, r):
    """``||r - P_C(r - u)|| / (1 + ||q||)``: zero at the relaxation's solutions."""
    u = M @ r + q
    p_n, p_t = project_cone(r[0::2] - u[0::2], r[1::2] - u[1::2], mu)
    return float(np.hypot(np.linalg.norm(r[0::2] - p_n), np.linalg.norm(r[1::2] - p_t)) / (1 + np.linalg.norm(q)))


def _clarabel(S, q, mu, ipm_tol, max_iter):
    try:
        import clarabel
    except ImportError:
        raise MissingDependency("solver 'convex' needs clarabel: pip install frictionwrench[solvers]") from None
    n = mu.size
    i = np.arange(n)
    # s = b - A x: s = r_n (>= 0), then (mu r_n, r_t) per contact in SOC_2
    rows = np.concatenate([i, n + 2 * i, n + 2 * i + 1])
    cols = np.concatenate([2 * i, 2 * i, 2 * i + 1])
    vals = np.concatenate([-np.ones(n), -mu, -np.ones(n)])
    A = sp.csc_matrix((vals, (rows, cols)), shape=(3 * n, 2 * n))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = float(ipm_tol)
    settings.max_iter = int(max_iter)
    cones = [clarabel.NonnegativeConeT(n)] + [clarabel.SecondOrderConeT(2)] * n
    sol = clarabel.DefaultSolver(sp.triu(S, format="csc"), q, A, np.zeros(3 * n), cones, settings).solve()
    return np.array(sol.x), str(sol.status), int(sol.iterations)


def _cvxpy(S, q, mu, ipm_tol, max_iter):
    try:
        import cvxpy as cp
    except ImportError:
        raise MissingDependency("solver 'convex' with engine 'cvxpy' needs cvxpy: "
                                "pip install frictionwrench[solvers]") from None
    r = cp.Variable(q.size)
    objective = cp.Minimize(0.5 * cp.quad_form(r, cp.psd_wrap(S)) + q @ r)
    problem = cp.Problem(objective, [r[0::2] >= 0, cp.abs(r[1::2]) <= cp.multiply(mu, r[0::2])])
    try:
        problem.solve(solver=cp.CLARABEL, tol_gap_abs=ipm_tol, tol_gap_rel=ipm_tol, tol_feas=ipm_tol,
                      max_iter=max_iter)
    except cp.error.SolverError as exc:
        return np.full(q.size, np.nan), f"cvxpy: {exc}", 0
    x = r.value if r.value is not None else np.full(q.size, np.nan)
    return np.asarray(x, dtype=float), str(problem.status), int(problem.solver_stats.num_iters or 0)


def solve(M, q, mu, tol=1e-10, engine="clarabel", ipm_tol=1e-10, max_iter=200):
    """``(r, status, extras)``: the relaxation's answer, not polished to a Coulomb pattern."""
    if engine not in ENGINES:
        raise InputError(f"engine must be one of {ENGINES}, got {engine!r}")
    S = _symmetric_part(M)
    lo = _smallest_eigenvalue(S)
    if lo < -1e-10 * abs(S).max():
        raise InputError(f"solver 'convex' needs a positive semidefinite M: its smallest eigenvalue is {lo:.3g}")
    r, raw, iters = (_clarabel if engine == "clarabel" else _cvxpy)(S, q, mu, float(ipm_tol), int(max_iter))
    extras = {"engine": engine, "raw_status": raw, "iterations": iters, "model": "convex relaxation",
              "relaxation_error": relaxation_error(M, q, mu, r) if np.all(np.isfinite(r)) else np.inf}
    if raw.lower() not in ("solved", "optimal"):
        return r, f"convex relaxation: {engine} stopped with {raw}", extras
    if natural_map_error(M, q, mu, r) <= tol:
        return r, "solved (the convex relaxation's answer is a Coulomb solution here)", extras
    return r, ("convex relaxation solved; its answer is not a Coulomb solution (the relaxation lets a "
               "sliding contact separate)"), extras
