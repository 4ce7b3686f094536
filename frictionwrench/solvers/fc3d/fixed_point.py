"""``fixed_point``: the fixed point on De Saxce's cone (Acary, Cadoux, Lemarechal, Malick,
"A formulation of the linear discrete Coulomb friction problem via convex optimization", ZAMM
91, 2011): each step is the second-order-cone program

    min 0.5 r^T S r + (q + s)^T r   s.t.  r_i in K_i = {||r_t|| <= mu_i r_n}

with ``s_i = [mu_i ||u_t,i||, 0, 0]`` from the previous iterate (``S`` the symmetric part of
``M``; a small asymmetry ``M - S``, as in Siconos' printed matrices, is added to ``s`` as
``(M - S) r`` of the previous iterate). A fixed point ``s = s(r)`` is a Coulomb solution, which
the relaxation (``convex``, ``s = 0``) is only where nothing slides. The program is set up once
and only ``q + s`` changes between steps (``engine="clarabel"``: Clarabel's own API and its
``update``; ``engine="cvxpy"``: a cvxpy problem with ``s`` a parameter, solved by Clarabel).
``M`` must be positive semidefinite and symmetric up to ``1e-2 max|M|``. Each step's answer is
polished (``_polish``) once its natural-map error (``_core.abh_error``) is below
``polish_below``. Status: solved, the step
limit, or the conic solver's failure.
"""

import warnings

import numpy as np
import scipy.sparse as sp

from ...errors import InputError, MissingDependency, install_hint
from ._core import DIM, abh_error, coulomb_residual
from ._polish import polish

OPTIONS = {"tol": 1e-10, "engine": "clarabel", "max_iter": 100, "ipm_tol": 1e-12, "polish_below": 1e-6,
           "r0": None}
ENGINES = ("clarabel", "cvxpy")
#: the asymmetry ``max|M - M^T| / max|M|`` the fixed point takes (in ``s``); Siconos' printed
#: Delassus matrices of the 3-D collection reach 2.5e-3
MAX_ASYMMETRY = 1e-2


def split(M, limit=MAX_ASYMMETRY):
    """``(S, A)``: the symmetric part ``S`` (CSC) and the rest ``A = M - S`` of ``M``, or an
    InputError where ``M`` is further than ``limit`` from symmetric or not semidefinite."""
    Ms = sp.csr_matrix(M)
    S = sp.csc_matrix((Ms + Ms.T) / 2)
    A = sp.csr_matrix(Ms - S)
    scale = abs(Ms).max() if Ms.nnz else 0.0
    asym = abs(A).max() if A.nnz else 0.0
    if asym > limit * scale:
        raise InputError(f"this solver needs a symmetric M (a convex program): max|M - M^T| / 2 = {asym:.3g} "
                         f"is above {limit:g} max|M| = {limit * scale:.3g}")
    return S, A


class SOCP:
    """``min 0.5 r^T S r + c^T r`` over the cones, set up once, solved for several ``c``."""

    def __init__(self, S, mu, engine, ipm_tol):
        self.engine, self.n = engine, mu.size
        if engine not in ENGINES:
            raise InputError(f"engine must be one of {ENGINES}, got {engine!r}")
        (self._clarabel if engine == "clarabel" else self._cvxpy)(S, mu, float(ipm_tol))

    def _clarabel(self, S, mu, ipm_tol):
        try:
            import clarabel
        except ImportError:
            raise MissingDependency(f"engine 'clarabel' needs clarabel: {install_hint('solvers')}") from None
        n, i = self.n, np.arange(self.n)
        # s = b - A x: r_n >= 0 (n rows), then (mu r_n, r_t) in SOC_3, or r_t = 0 where mu = 0
        fric, still = i[mu > 0], i[mu == 0]
        rows = [i, n + 3 * np.arange(fric.size), n + 3 * np.arange(fric.size) + 1, n + 3 * np.arange(fric.size) + 2]
        cols = [DIM * i, DIM * fric, DIM * fric + 1, DIM * fric + 2]
        vals = [-np.ones(n), -mu[fric], -np.ones(fric.size), -np.ones(fric.size)]
        base = n + 3 * fric.size
        rows += [base + 2 * np.arange(still.size), base + 2 * np.arange(still.size) + 1]
        cols += [DIM * still + 1, DIM * still + 2]
        vals += [-np.ones(still.size), -np.ones(still.size)]
        m = base + 2 * still.size
        A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, DIM * n))
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = ipm_tol
        settings.presolve_enable = False   # the data update needs the problem's shape kept
        cones = [clarabel.NonnegativeConeT(n)] + [clarabel.SecondOrderConeT(3)] * fric.size
        cones += [clarabel.ZeroConeT(2 * still.size)] if still.size else []
        self._solver = clarabel.DefaultSolver(sp.triu(S, format="csc"), np.zeros(DIM * n), A, np.zeros(m),
                                              cones, settings)

    def _cvxpy(self, S, mu, ipm_tol):
        try:
            import cvxpy as cp
        except ImportError:
            raise MissingDependency(f"engine 'cvxpy' needs cvxpy: {install_hint('solvers')}") from None
        self._r, self._c = cp.Variable(DIM * self.n), cp.Parameter(DIM * self.n)
        R = cp.reshape(self._r, (self.n, DIM), order="C")
        objective = cp.Minimize(0.5 * cp.quad_form(self._r, cp.psd_wrap(S)) + self._c @ self._r)
        self._problem = cp.Problem(objective, [R[:, 0] >= 0, cp.SOC(cp.multiply(mu, R[:, 0]), R[:, 1:], axis=1)])
        self._ipm_tol = ipm_tol

    def solve(self, c):
        """``(r, status)`` for the linear term ``c``; status ``"solved"`` or the solver's."""
        if self.engine == "clarabel":
            self._solver.update(q=np.ascontiguousarray(c, dtype=float))
            sol = self._solver.solve()
            status = str(sol.status)
            return np.array(sol.x), ("solved" if status in ("Solved", "AlmostSolved") else status)
        import cvxpy as cp
        self._c.value = c
        try:
            with warnings.catch_warnings():   # "may be inaccurate": the status says it, the residual decides
                warnings.simplefilter("ignore", UserWarning)
                self._problem.solve(solver=cp.CLARABEL, tol_gap_abs=self._ipm_tol, tol_gap_rel=self._ipm_tol,
                                    tol_feas=self._ipm_tol)
        except cp.error.SolverError as exc:
            return np.full(c.size, np.nan), f"cvxpy: {exc}"
        x = self._r.value
        ok = self._problem.status in ("optimal", "optimal_inaccurate") and x is not None
        return (np.asarray(x, float) if ok else np.full(c.size, np.nan)), ("solved" if ok else self._problem.status)


def de_saxce_shift(M, q, mu, r):
    """``s = [mu ||u_t||, 0, 0]`` per contact at ``r``."""
    u = (M @ r + q).reshape(-1, DIM)
    s = np.zeros_like(u)
    s[:, 0] = mu * np.hypot(u[:, 1], u[:, 2])
    return s.ravel()


def solve(M, q, mu, tol=1e-10, engine="clarabel", max_iter=100, ipm_tol=1e-12, polish_below=1e-6, r0=None):
    """``(r, status, extras)``; ``extras``: iterations (SOCPs solved), polished, engine."""
    S, A = split(M)
    socp = SOCP(S, mu, engine, ipm_tol)
    r = np.zeros(q.size) if r0 is None else np.asarray(r0, float)
    best, best_res, status = r, coulomb_residual(M, q, mu, r), "iteration limit reached"
    extras = {"engine": engine, "iterations": 0, "polished": False}
    for it in range(1, int(max_iter) + 1):
        x, raw = socp.solve(q + de_saxce_shift(M, q, mu, r) + A @ r)
        extras["iterations"] = it
        if raw != "solved" or not np.all(np.isfinite(x)):
            status = f"the cone program failed: {engine} says {raw}"
            break
        step = np.abs(x - r).max()
        r = x
        res = coulomb_residual(M, q, mu, r)
        if abh_error(M, q, mu, r) <= polish_below:   # an interior point's tiny forces: not the residual
            r_p, res_p, ok = polish(M, q, mu, r)
            if res_p < res:
                r, res = r_p, res_p
                extras["polished"] = True
        if res < best_res:
            best, best_res = r, res
        if best_res <= tol:
            return best, "solved", extras
        if step <= 1e-14 * (1 + np.abs(r).max()):
            status = "fixed point reached at the cone program's accuracy"
            break
    return best, status, extras
