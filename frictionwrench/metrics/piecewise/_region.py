"""The search's view of the configurations (:class:`Region`): box LCPs at ball points, the metrics,
and each pattern's quadratic and region constraints (docs/algorithms.md, facts 1 and 2)."""

import numpy as np

from ...errors import InputError, SolverError
from ...solvers import solve_box_lcp
from ..quadratic import metric_quadratic, pattern_map

#: relative safety added to every upper bound (round-off of the LCP solutions and the bounds)
BOUND_SAFETY = 1e-10

#: cells of the first uniform partition (the first samples) and local ascents from the best of
#: them with distinct contact patterns, per configuration and metric: the same for every snake
INITIAL_CELLS = 64

STARTS = 12

#: distance (in the unit ball of x) within which a region constraint counts as a kink the point lies on
KINK_TOL = 1e-9

#: relative gain below which a step of a local ascent counts as none (the ascent stops): a found
#: maximum is a local maximum to about this relative accuracy (far below the default rtol, 1e-6)
STEP_GAIN = 1e-10

#: names of the two maxima, in the order of the searches (``which`` = 0, 1)
METRICS = ("psi", "omega")



class Region:
    """The ``K`` configurations of a :class:`~..problem.MaximaProblem` in ball coordinates
    ``x = L^T tau``, with the Lipschitz constants of fact 2 and the evaluations counted."""

    def __init__(self, problem, solver):
        self.problem, self.solver = problem, solver
        self.D, self.C, self.c_ext, self.lo, self.hi, self.G = (problem.D, problem.C, problem.c_ext, problem.lo,
                                                                problem.hi, problem.G)
        self.I_obj, self.f_obj, self.W, self.Ioi = problem.I_obj, problem.f_obj, problem.W, problem.Ioi
        try:
            self.T = problem.T                                            # tau = T x
        except np.linalg.LinAlgError:
            raise InputError("W must be symmetric positive definite (the torque metric B^T M_s^-1 B)") from None
        self.CT = problem.CT                                               # (K, n, m)
        C, D, c_ext, f_obj = self.C, self.D, self.c_ext, self.f_obj
        Dinv = np.linalg.inv(D)
        self.sigma = np.sqrt(np.maximum(np.linalg.eigvalsh(np.swapaxes(self.CT, 1, 2) @ Dinv @ self.CT)[:, -1], 0))
        Ld = np.linalg.cholesky(D)
        Ldi = np.linalg.inv(Ld)
        GD = self.G @ np.swapaxes(Ldi, 1, 2)                               # G L_D^-T
        self.sigma_G = np.sqrt(np.maximum(np.linalg.eigvalsh(np.swapaxes(GD, 1, 2) @ self.Ioi @ GD)[:, -1], 0))
        self.Dinv_diag = np.einsum("kii->ki", Dinv)
        self.D_diag = np.einsum("kii->ki", D)
        self.CT_norm = np.linalg.norm(self.CT, axis=2)
        self.evaluations = np.zeros(D.shape[0], dtype=np.int64)
        # a priori bounds over the ball without external wrench (lambda(0) = 0, a(0) = 0): sigma^2, (sigma_G sigma)^2
        homogeneous = not (np.any(c_ext) or np.any(f_obj))
        self.cap = ((self.sigma ** 2, (self.sigma * self.sigma_G) ** 2) if homogeneous else (None, None))
        self.K, self.n, self.m = C.shape[0], C.shape[1], C.shape[2]

    def take(self, k):
        """The configurations ``k`` only (their own evaluation counts)."""
        return Region(self.problem.take(k), self.solver)

    def lipschitz(self, which):
        """Lipschitz constant of ``sqrt(f)`` in ``x`` per configuration (fact 2)."""
        return self.sigma if which == 0 else self.sigma * self.sigma_G

    def evaluate(self, which, k, x):
        """``f``, ``lambda``, active bounds at ball points ``x`` (N, m) of configurations ``k`` (N,)."""
        f, lam, active = self.evaluate_grouped(which, k, x[:, None])
        return f[:, 0], lam[:, 0], active[:, 0]

    def evaluate_grouped(self, which, k, x, counted=None):
        """As :meth:`evaluate` for ``Q`` points per configuration, ``x`` (N, Q, m): (N, Q) values,
        (N, Q, n) ``lambda`` and active bounds. The ``Q`` box LCPs of a configuration share
        ``D`` and the bounds (one equilibration; the kernel reuses its factors). ``counted``
        (N, Q) bool: the points that count as evaluations (default all)."""
        N, Q, m = x.shape
        c = self.c_ext[k][:, None] + np.einsum("nia,nqa->nqi", self.CT[k], x)
        res = solve_box_lcp(self.D[k], c.reshape(N * Q, self.n), self.lo[k], self.hi[k], solver=self.solver)
        if not res.found:
            bad = np.flatnonzero(~res.success)[0]
            raise SolverError(f"box LCP failed during the maxima search: {res.status[bad]}",
                              status=res.status[bad], residual=res.residual[bad])
        np.add.at(self.evaluations, k, Q if counted is None else np.sum(counted, axis=1))
        lam = res.lam.reshape(N, Q, self.n)
        return self.value(which, k, lam), lam, res.active.reshape(N, Q, self.n)

    def value(self, which, k, lam):
        """Metric ``which`` of ``lambda`` (N, Q, n) of configurations ``k`` (N,): (N, Q)."""
        return self.problem.metric(which, lam, k)

    def model(self, which, k, active):
        """Quadratic ``(H, h, q0)`` and region constraints of the patterns ``active`` (N, n).

        Constraints ``g = A x + g0 <= 0`` (N, 2n, m), (N, 2n), rows normalized to unit
        length (``g`` is a distance in x); slot ``2 i`` is row ``i``'s lower side, ``2 i + 1``
        its upper side; absent constraints have ``g0 = -inf``. ``flip`` (N, 2n) is the
        status row ``i`` takes on the other side of each constraint.
        """
        D, CT, lo, hi, ce = self.D[k], self.CT[k], self.lo[k], self.hi[k], self.c_ext[k]
        N, n, m = CT.shape
        free = active == 0
        P, p = pattern_map(D, CT, ce, lo, hi, active)                      # lambda = P x + p
        H, h, q0 = metric_quadratic(which, P, p, D, self.G[k], self.Ioi, self.f_obj)
        # region constraints (fact 1)
        Pw = D @ P + CT
        pw = np.einsum("nij,nj->ni", D, p) + ce
        fixed = lo == hi
        A = np.zeros((N, n, 2, m))
        g0 = np.full((N, n, 2), -np.inf)
        flip = np.zeros((N, n, 2), dtype=np.int8)
        fl = free & np.isfinite(lo)
        fu = free & np.isfinite(hi)
        A[:, :, 0] = np.where(fl[..., None], -P, 0.0)
        g0[:, :, 0] = np.where(fl, lo - p, -np.inf)
        A[:, :, 1] = np.where(fu[..., None], P, 0.0)
        g0[:, :, 1] = np.where(fu, p - hi, -np.inf)
        flip[:, :, 0] = np.where(fl, -1, 0)
        flip[:, :, 1] = np.where(fu, 1, 0)
        al = (active < 0) & ~fixed
        au = (active > 0) & ~fixed
        A[:, :, 0] = np.where(al[..., None], -Pw, A[:, :, 0])
        g0[:, :, 0] = np.where(al, -pw, g0[:, :, 0])
        A[:, :, 1] = np.where(au[..., None], Pw, A[:, :, 1])
        g0[:, :, 1] = np.where(au, pw, g0[:, :, 1])
        A, g0, flip = A.reshape(N, 2 * n, m), g0.reshape(N, 2 * n), flip.reshape(N, 2 * n)
        norm = np.linalg.norm(A, axis=2)
        scale = np.max(np.abs(Pw), axis=(1, 2)) + np.max(np.abs(P), axis=(1, 2))
        flat = norm <= 1e-13 * scale[:, None]                              # constant in x: never a kink
        safe = np.where(flat, 1.0, norm)
        A = np.where(flat[..., None], 0.0, A / safe[..., None])
        g0 = np.where(flat, -np.inf, g0 / safe)
        return H, h, q0, A, g0, flip

