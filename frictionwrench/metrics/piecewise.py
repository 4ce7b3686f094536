"""Scenario 2 maxima of ``Psi`` and ``Omega`` by branch and bound on the piecewise quadratics.

``Psi(tau) = lambda^T D lambda`` and ``Omega(tau) = a^T I_obj a`` with
``a = I_obj^-1 (G lambda + f_obj)`` (eqs. 32-33, W/s) are maximized over the torque
ellipsoid ``tau^T W tau <= 1`` (eq. 34). With ``W = L L^T`` and ``tau = T x``,
``T = L^-T`` (N m), ``x`` runs over the unit ball ``B`` of ``R^m`` (``m = n_a``) and
``lambda(x)`` solves the box LCP ``w = D lambda + c_ext + C T x``, ``lo <= lambda <= hi``.

Structure used (each fact is checked by ``tests/test_piecewise.py``)
------------------------------------------------------------------
1. *Patterns.* Fixing the active bounds (the pattern: free rows ``F``, rows ``B`` at a
   bound ``beta_B``) makes ``lambda`` affine, ``lambda_F = -D_FF^-1 (c_ext_F + D_FB beta_B
   + C_F T x)``, on a convex polyhedron of ``x`` (the region: ``lo <= lambda_F <= hi``,
   ``w_B`` of the right sign). There ``Psi`` and ``Omega`` equal convex quadratics
   ``q(x) = x^T H x + 2 h^T x + k``. Hence every maximizer lies on the sphere on
   ``0 <= j < m`` region boundaries (kinks: affine hyperplanes), or at a vertex (``m``
   boundaries): the maximum of a convex ``q`` on the ball intersected with an affine
   set ``A x = b`` is on the sphere (an equality-constrained trust-region problem,
   ``x = x0 + z``, ``|z|^2 = 1 - |x0|^2``, solved exactly by the secular equation).
2. *Lipschitz bounds.* ``lambda(x)`` is the D-metric projection onto the box of a point
   affine in ``x``; the projection is nonexpansive, so
   ``||lambda(x1) - lambda(x2)||_D <= sigma |x1 - x2|``, ``sigma = ||D^-1/2 C T||_2 <= 1``
   (``C^T D^-1 C <= W``), and ``||a1 - a2||_I <= sigma_G sigma |x1 - x2|`` with
   ``sigma_G = ||I_obj^-1/2 G D^-1/2||_2 <= 1``. On a cell of radius ``r`` about ``x_c``,
   ``f <= (sqrt(f(x_c)) + s r)^2`` (``s = sigma`` or ``sigma_G sigma``), and each row's
   ``lambda_i`` and ``w_i`` move by at most ``sigma r sqrt(D^-1_ii)`` and
   ``(sigma sqrt(D_ii) + |(C T)_i|) r``: rows farther than that from changing status
   keep it, and when every row does the cell lies in one region.
3. *Cell bounds in one region.* There ``f = q`` and for any ``mu >= 0``,
   ``q(x) <= q(x) - mu (|x|^2 - 1)`` on ``B``; its maximum over the cell's ball is a
   trust-region problem whose Lagrangian dual value is an upper bound (``mu``: the
   stationarity multiplier at ``x_c`` or that of ``q``'s maximum on the sphere, with
   which the bound equals ``max_B q`` near that maximizer). Terms ``- 2 nu_j g_j(x)``,
   ``nu_j >= 0``, for the region's two constraints nearest to ``x_c`` (``g_j <= 0`` on the
   region; ``mu, nu`` fitted to ``grad q(x_c) = mu x_c + sum nu_j a_j``) make the bound
   tight at kink maxima too. A cell whose rows leave at most :data:`MAX_CELL_PATTERNS`
   patterns is bounded by the largest of their bounds (``f`` equals one of their
   quadratics at each point); other cells by the Lipschitz bound, also ``Psi <= sigma^2``
   and ``Omega <= (sigma_G sigma)^2`` without external wrench. The bounds are second
   order where the refinement reaches cells with few patterns, first order elsewhere.
4. *Rays.* Without an external wrench ``lambda(x)`` projects ``-D^-1 C T x`` onto a box
   containing 0, so ``Psi`` does not decrease along rays: ``Psi`` is searched on the
   sphere only; ``Omega`` (and ``Psi`` with an external wrench) in the whole ball.

Algorithm (no setting depends on the number of joints)
------------------------------------------------------
Cells cover the sphere by the ``2 m`` faces of the cube ``[-1, 1]^m`` projected radially
(a face box of half-diagonal ``rho`` maps to a cap of radius ``<= rho``), times radial
intervals ``[r0, r1]`` in the ball (radius ``<= r1 rho + (r1 - r0) / 2``).

* *Start.* All cells are bisected until there are :data:`INITIAL_CELLS` per configuration;
  their centres are evaluated (box LCPs batched over every cell of every configuration).
  Each contact pattern seen, the pattern with every row free and those with one row at a
  bound propose the maximizer of their quadratic on the sphere (1). Local ascents start
  from the best :data:`STARTS` of all these points with distinct patterns (local maxima
  lie in different patterns or kinks; the count adapts: 2 joints show few patterns).
* *Local ascent* (makes found values exact local maxima). From a point with pattern
  ``P`` and kinks ``E`` (constraints of ``P`` holding to :data:`KINK_TOL`) it tries: the
  maximizer of ``q_P`` on ``{g_E = 0}`` (1) and points on the way to it (the first kink
  crossed is added to ``E``, and the crossing point is mapped onto that kink, so the next
  step starts on it); Newton and gradient steps of ``q_P`` on the manifold
  ``{|x| = 1, g_E = 0}`` mapped back onto it exactly (a kink, once reached, is kept); a
  snap onto the nearest other kink. Where none of these gains, each kink of ``E`` is
  released under the quadratic of either side. Every trial is evaluated by the box LCP
  (the trials of a start as one batch sharing ``D``; invalid trials are solved at the start
  point and not counted as evaluations) and the best kept while it gains more than
  :data:`STEP_GAIN` (relative). A configuration's ascents stop as soon as its best value is
  within ``rtol`` of its largest cell bound (the maximum is then certified).
* *Branch and bound.* Each cell's bound (2, 3) is compared with the best value: cells
  within ``rtol`` are dropped, the others bisected along their longest side, best bounds
  first. In every round a local ascent starts from the child with the largest bound (where
  the maximum may be) and from the best child if it beats the best value (a new basin).
* *Stop* when the certified gap is below ``rtol`` or after ``max_evaluations`` box LCPs
  per configuration and metric (ascents included; one budget for every snake). The
  upper bound is the largest bound of any cell not refuted (times ``1 + BOUND_SAFETY``),
  so the reported gap is what is known, not an estimate.

``Omega`` of a rank-one object wrench (one frictionless object contact, the paper's case) is
``c phi(x)^2`` with ``phi`` piecewise *affine*: its maximum is found exactly by enumerating the
contact patterns instead (:mod:`.linear_max`); the search above takes the configurations it
cannot certify.

Accuracy and cost: ``benchmarks/maxima_scaling.py`` (2..5 joints, against a dense
reference and against ``maxima(system, method="sampled")``).
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, SolverError
from ..solvers import solve_box_lcp
from ._trs import dual_bound, sphere_multiplier
from .linear_max import exact_omega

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


@dataclass
class PiecewiseMaxima:
    """Scenario 2 maxima of ``K`` configurations.

    Attributes
    ----------
    psi_max, omega_max : ndarray, (K,)
        Best values found (W/s), attained at ``tau_psi_max``, ``tau_omega_max`` (K, n_a), N m.
    psi_max_upper, omega_max_upper : ndarray, (K,)
        Certified upper bounds of the true maxima (W/s).
    evaluations : ndarray of int, (K,)
        Box LCPs solved per configuration (every metric searched).
    converged : ndarray of bool, (K, 2)
        Whether the relative gap of (psi, omega) reached ``rtol`` within the budget (False for
        a metric not searched, whose values are NaN).
    """

    psi_max: np.ndarray
    omega_max: np.ndarray
    tau_psi_max: np.ndarray
    tau_omega_max: np.ndarray
    psi_max_upper: np.ndarray
    omega_max_upper: np.ndarray
    evaluations: np.ndarray
    converged: np.ndarray


class _Problem:
    """The arrays of ``K`` configurations in ball coordinates ``x = L^T tau``."""

    def __init__(self, D, C, c_ext, lo, hi, G, I_obj, W, f_obj, solver):
        self.D, self.C, self.c_ext, self.lo, self.hi, self.G = D, C, c_ext, lo, hi, G
        self.I_obj, self.f_obj, self.solver, self.W = I_obj, f_obj, solver, W
        self.Ioi = np.linalg.inv(I_obj)
        try:
            L = np.linalg.cholesky(W)
        except np.linalg.LinAlgError:
            raise InputError("W must be symmetric positive definite (the torque metric B^T M_s^-1 B)") from None
        self.T = np.swapaxes(np.linalg.inv(L), 1, 2)                       # tau = T x
        self.CT = C @ self.T                                               # (K, n, m)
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
        """The problem of configurations ``k`` only (its own evaluation counts)."""
        return _Problem(self.D[k], self.C[k], self.c_ext[k], self.lo[k], self.hi[k], self.G[k], self.I_obj,
                        self.W[k], self.f_obj, self.solver)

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
        if which == 0:
            return np.einsum("nqi,nij,nqj->nq", lam, self.D[k], lam)
        y = np.einsum("nri,nqi->nqr", self.G[k], lam) + self.f_obj
        return np.einsum("nqr,rs,nqs->nq", y, self.Ioi, y)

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
        both = free[:, :, None] & free[:, None, :]
        M = np.where(both, D, np.eye(n))
        Minv = np.linalg.inv(M)
        beta = np.where(active < 0, lo, np.where(active > 0, hi, 0.0))
        rhs_P = np.where(free[:, :, None], -CT, 0.0)
        rhs_p = np.where(free, -(ce + np.einsum("nij,nj->ni", D, beta)), beta)
        P = Minv @ rhs_P                                                   # d lambda / d x
        p = np.einsum("nij,nj->ni", Minv, rhs_p)
        if which == 0:
            Y, y, Wm = P, p, D
        else:
            Y = self.G[k] @ P
            y = np.einsum("nri,ni->nr", self.G[k], p) + self.f_obj
            Wm = np.broadcast_to(self.Ioi, (N, 3, 3))
        WY = Wm @ Y
        H = np.swapaxes(Y, 1, 2) @ WY
        H = 0.5 * (H + np.swapaxes(H, 1, 2))
        h = np.einsum("nia,ni->na", WY, y)
        q0 = np.einsum("ni,nij,nj->n", y, Wm, y)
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


def _quad(H, h, q0, x):
    return np.einsum("na,nab,nb->n", x, H, x) + 2 * np.einsum("na,na->n", h, x) + q0


def _sphere_trs(H, h, rho, x_ref, iterations=64):
    """Maximize ``x^T H x + 2 h^T x`` on ``|x| = rho`` (batched); returns ``x`` and the multiplier.

    ``x = V beta / (mu - e)`` with ``mu >= e_max`` solving ``|x| = rho`` by bisection; in the
    hard case (``h`` orthogonal to the top eigenvector) that eigenvector is added, with the
    sign of ``x_ref``.
    """
    e, V = np.linalg.eigh(H)
    beta = np.einsum("nia,ni->na", V, h)
    mu = sphere_multiplier(e, beta, np.ascontiguousarray(rho, dtype=float), iterations)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where((mu[:, None] - e > 0) & (beta != 0), beta / (mu[:, None] - e), 0.0)
    short = np.clip(rho[:, None] ** 2 - np.sum(z ** 2, axis=1, keepdims=True), 0, None)
    top = V[:, :, -1]
    sign = np.where(np.sum(top * x_ref, axis=1, keepdims=True) >= 0, 1.0, -1.0)
    x = np.einsum("nia,na->ni", V, z) + np.sqrt(short) * sign * top
    nrm = np.linalg.norm(x, axis=1, keepdims=True)
    x = np.where(nrm > 0, x * rho[:, None] / np.maximum(nrm, 1e-300), x)
    return x, mu


def _affine(A, g0, mask):
    """The affine set ``{A_j x + g0_j = 0, j in mask}`` (unit rows ``A_j``): its least-norm point
    ``x0`` (N, m), the projector ``Pn`` onto its directions (N, m, m), and ``ok`` where it is
    consistent and meets the unit ball. By the eigenvectors of ``A_E^T A_E``."""
    N, m = A.shape[0], A.shape[2]
    Am = np.where(mask[..., None], A, 0.0)
    bm = np.where(mask, -g0, 0.0)
    e, V = np.linalg.eigh(np.swapaxes(Am, 1, 2) @ Am)
    keep = e > 1e-10 * np.maximum(e[:, -1:], 1.0)
    inv = np.where(keep, 1.0 / np.where(keep, e, 1.0), 0.0)
    x0 = np.einsum("nab,nb,ncb,nc->na", V, inv, V, np.einsum("nja,nj->na", Am, bm))
    Pn = np.einsum("nab,nb,ncb->nac", V, (~keep).astype(float), V)
    resid = np.max(np.abs(np.where(mask, np.einsum("nja,na->nj", Am, x0) - bm, 0.0)), axis=1, initial=0.0)
    ok = (np.sum(x0 ** 2, axis=1) <= 1 + 1e-12) & (resid <= 1e-9)
    return x0, Pn, ok


def _affine_trs(H, h, aff, x_ref):
    """Maximize the convex ``x^T H x + 2 h^T x`` on the unit ball within the affine set ``aff``.

    The maximum lies on the sphere (fact 1): ``x = x0 + z`` with ``x0`` the least-norm point
    of the affine set and ``z`` in its direction space, ``|z|^2 = 1 - |x0|^2`` (a sphere
    trust-region problem after shifting the excluded directions below every eigenvalue).
    Returns ``x`` (N, m) and ``ok`` (the affine set meets the ball).
    """
    x0, Pn, ok = aff
    m = h.shape[1]
    rho = np.sqrt(np.clip(1.0 - np.sum(x0 ** 2, axis=1), 0, None))
    shift = 1.0 + np.trace(H, axis1=1, axis2=2)
    Hr = Pn @ H @ Pn - shift[:, None, None] * (np.eye(m) - Pn)
    hr = np.einsum("nab,nb->na", Pn, np.einsum("nab,nb->na", H, x0) + h)
    z, _ = _sphere_trs(0.5 * (Hr + np.swapaxes(Hr, 1, 2)), hr, rho, x_ref - x0)
    z = np.einsum("nab,nb->na", Pn, z)
    nz = np.linalg.norm(z, axis=1, keepdims=True)
    z = np.where(nz > 0, z * rho[:, None] / np.maximum(nz, 1e-300), z)
    return x0 + z, ok


class _Cells:
    """Cells of the ball: a cube face (axis, sign), a box of face coordinates, a radial interval."""

    def __init__(self, k, axis, sign, ylo, yhi, r0, r1):
        self.k, self.axis, self.sign, self.ylo, self.yhi, self.r0, self.r1 = k, axis, sign, ylo, yhi, r0, r1

    @classmethod
    def initial(cls, K, m, ball):
        faces = [(a, s) for a in range(m) for s in (-1.0, 1.0)]
        k = np.repeat(np.arange(K), len(faces))
        axis = np.tile([a for a, _ in faces], K)
        sign = np.tile([s for _, s in faces], K)
        ones = np.ones((k.size, m - 1))
        r0 = np.zeros(k.size) if ball else np.ones(k.size)
        return cls(k, axis, sign, -ones, ones.copy(), r0, np.ones(k.size))

    def take(self, idx):
        return _Cells(self.k[idx], self.axis[idx], self.sign[idx], self.ylo[idx], self.yhi[idx], self.r0[idx],
                      self.r1[idx])

    def centres(self):
        N, m1 = self.ylo.shape
        u = np.empty((N, m1 + 1))
        others = np.array([[j for j in range(m1 + 1) if j != a] for a in range(m1 + 1)], dtype=int).reshape(m1 + 1, m1)
        np.put_along_axis(u, others[self.axis], 0.5 * (self.ylo + self.yhi), axis=1)
        u[np.arange(N), self.axis] = self.sign
        t = 0.5 * (self.r0 + self.r1)
        return t[:, None] * u / np.linalg.norm(u, axis=1, keepdims=True)

    def radii(self):
        """Radius of a ball about the centre containing the cell (the radial map is 1-Lipschitz off the cube)."""
        rho = 0.5 * np.linalg.norm(self.yhi - self.ylo, axis=1)
        return self.r1 * rho + 0.5 * (self.r1 - self.r0)

    def split(self):
        """Both halves of every cell, bisecting its longest side (angular or radial)."""
        side = self.yhi - self.ylo
        j = np.argmax(side, axis=1) if side.shape[1] else np.zeros(len(self.k), dtype=int)
        ang = side[np.arange(len(self.k)), j] * self.r1 if side.shape[1] else np.zeros(len(self.k))
        radial = ((self.r1 - self.r0) > ang) | (side.shape[1] == 0)           # one joint: only radii
        a, b = self.take(np.arange(len(self.k))), self.take(np.arange(len(self.k)))
        rows = np.flatnonzero(~radial)
        mid = 0.5 * (self.ylo[rows, j[rows]] + self.yhi[rows, j[rows]])
        a.yhi[rows, j[rows]] = mid
        b.ylo[rows, j[rows]] = mid
        rmid = 0.5 * (self.r0 + self.r1)
        a.r1 = np.where(radial, rmid, a.r1)
        b.r0 = np.where(radial, rmid, b.r0)
        return _Cells(*(np.concatenate([getattr(a, f), getattr(b, f)])
                        for f in ("k", "axis", "sign", "ylo", "yhi", "r0", "r1")))


def _row_statuses(prob, k, r, lam, active, w):
    """Statuses (-1, 0, 1) each row may take within cells of radius ``r`` (fact 2): (N, n, 3) bool."""
    dlam = (1 + 1e-9) * prob.sigma[k, None] * r[:, None] * np.sqrt(prob.Dinv_diag[k]) + 1e-12
    dw = (1 + 1e-9) * (prob.sigma[k, None] * np.sqrt(prob.D_diag[k]) + prob.CT_norm[k]) * r[:, None] + 1e-12
    lo, hi = prob.lo[k], prob.hi[k]
    fixed = lo == hi
    at_lo = np.isfinite(lo) & (lam - lo <= dlam) & ((active != 1) | (np.abs(w) <= dw))
    at_hi = np.isfinite(hi) & (hi - lam <= dlam) & ((active != -1) | (np.abs(w) <= dw))
    free = (active == 0) | (np.abs(w) <= dw)
    opts = np.stack([at_lo | fixed, free & ~fixed, at_hi & ~fixed], axis=2)
    opts[..., 0] |= (active == -1)
    opts[..., 2] |= (active == 1) & ~fixed
    opts[..., 1] |= (active == 0) & ~fixed
    return opts


def _lagrangian_bound(prob, which, k, active, x, r, prior):
    """Upper bound of ``q_P`` on ``B`` cut by the region of ``P`` within the balls ``|x' - x| <= r``.

    ``q(x') - mu (|x'|^2 - 1) - 2 sum_j nu_j g_j(x')`` (``mu, nu >= 0``, ``g_j <= 0`` the two
    constraints of ``P`` nearest to ``x``) bounds ``q`` there (fact 3); its maximum over the
    ball is bounded by the trust-region dual. Multipliers tried: the stationarity estimate
    of ``mu`` at ``x``, that of ``q``'s maximum on the sphere, and the least-squares fit of
    ``grad q(x) = mu x + sum_j nu_j a_j`` (negative parts set to 0).
    """
    N, m = x.shape
    H, h, q0, A, g0, _ = prob.model(which, k, active)
    qc = _quad(H, h, q0, x)
    grad = np.einsum("nab,nb->na", H, x) + h
    nx2 = np.sum(x ** 2, axis=1)
    g = np.einsum("nja,na->nj", A, x) + g0
    near = np.argsort(np.where(np.isfinite(g), np.abs(g), np.inf), axis=1)[:, :2]
    An = np.take_along_axis(A, near[..., None], axis=1)                   # (N, 2, m)
    gn = np.take_along_axis(g, near, axis=1)
    usable = np.isfinite(gn)
    An = np.where(usable[..., None], An, 0.0)
    gn = np.where(usable, gn, 0.0)
    e, V = np.linalg.eigh(H)
    mu_sphere = sphere_multiplier(e, np.einsum("nia,ni->na", V, h), np.ones(N), 30)
    mu_local = np.maximum(np.sum(grad * x, axis=1) / np.maximum(nx2, 1e-300), 0)
    basis = np.concatenate([x[:, :, None], np.swapaxes(An, 1, 2)], axis=2)    # (N, m, 3)
    eb, Vb = np.linalg.eigh(np.swapaxes(basis, 1, 2) @ basis)              # least squares, rank-safe
    keep = eb > 1e-10 * np.maximum(eb[:, -1:], 1e-300)
    inv = np.where(keep, 1.0 / np.where(keep, eb, 1.0), 0.0)
    coef = np.einsum("nab,nb,ncb,nc->na", Vb, inv, Vb, np.einsum("nab,na->nb", basis, grad))
    coef = np.maximum(coef, 0.0)
    zero2 = np.zeros((N, 2))
    best = prior.copy()
    for mu, nu in ((mu_local, zero2), (mu_sphere, zero2), (coef[:, 0], coef[:, 1:])):
        gg = grad - mu[:, None] * x - np.einsum("nj,nja->na", nu, An)
        c0 = qc - mu * (nx2 - 1) - 2 * np.sum(nu * gn, axis=1)
        gam = np.ascontiguousarray(np.einsum("nia,ni->na", V, gg))
        best = np.minimum(best, dual_bound(np.ascontiguousarray(e - mu[:, None]), gam, r, c0, 30))
    return best


#: largest number of contact patterns a cell may hold for its bound to be taken pattern by pattern
MAX_CELL_PATTERNS = 4


def _cell_bounds(prob, which, cells, x, f, lam, active, enough):
    """Certified upper bounds of ``f`` on each cell (facts 2 and 3).

    The Lipschitz bound, and where the rows' possible statuses leave at most
    :data:`MAX_CELL_PATTERNS` patterns, the largest of their Lagrangian bounds
    (``f = q_P`` at every point of the cell for one of those patterns ``P``); the latter only
    for cells whose Lipschitz bound exceeds ``enough`` (K,), the value that prunes them.
    """
    k = cells.k
    r = cells.radii()
    s = prob.lipschitz(which)[k]
    ub = (np.sqrt(np.maximum(f, 0)) + s * r) ** 2
    if prob.cap[which] is not None:
        ub = np.minimum(ub, prob.cap[which][k])
    w = np.einsum("nij,nj->ni", prob.D[k], lam) + prob.c_ext[k] + np.einsum("nia,na->ni", prob.CT[k], x)
    opts = _row_statuses(prob, k, r, lam, active, w)
    cnt = opts.sum(axis=2)
    npat = np.prod(cnt, axis=1)
    idx = np.flatnonzero((npat <= MAX_CELL_PATTERNS) & (ub > enough[k]))
    if idx.size:
        o, c = opts[idx], cnt[idx]
        # the statuses of each row in order, e.g. [-1, 1] for a row that is at lo or hi
        order = np.argsort(~o, axis=2, kind="stable")                      # true options first
        status = order.astype(np.int8) - 1
        total = np.full(idx.size, -np.inf)
        for p in range(MAX_CELL_PATTERNS):
            valid = p < npat[idx]
            sel = np.flatnonzero(valid & (total < ub[idx]))   # a pattern at the Lipschitz bound settles it
            rem = np.full(sel.size, p)
            pat = np.empty((sel.size, o.shape[1]), dtype=np.int8)
            for i in range(o.shape[1]):
                d = rem % c[sel, i]
                rem = rem // c[sel, i]
                pat[:, i] = status[sel, i, d]
            if sel.size == 0:
                break
            b = _lagrangian_bound(prob, which, k[idx][sel], pat, x[idx][sel], r[idx][sel], ub[idx][sel])
            total[sel] = np.maximum(total[sel], b)
        ub[idx] = np.minimum(ub[idx], total)
    return ub * (1 + BOUND_SAFETY) + 1e-300


def _rank_within(k, key):
    """Rank of each item among the items of its configuration, by decreasing ``key``."""
    order = np.lexsort((-key, k))
    ks = k[order]
    start = np.r_[0, np.flatnonzero(np.diff(ks)) + 1]
    counts = np.diff(np.r_[start, ks.size])
    ranks = np.empty(k.size, dtype=int)
    ranks[order] = np.arange(k.size) - np.repeat(start, counts)
    return ranks


def _snap(aff, x, ball):
    """Nearest point to ``x`` of the affine set ``aff`` on the sphere (in the ball with ``ball``)."""
    x0, Pn, ok = aff
    v = np.einsum("nab,nb->na", Pn, x)
    r2 = 1.0 - np.sum(x0 ** 2, axis=1)
    vn = np.linalg.norm(v, axis=1, keepdims=True)
    on = x0 + v * np.sqrt(np.clip(r2, 0, None))[:, None] / np.maximum(vn, 1e-300)
    if ball:
        inside = np.sum((x0 + v) ** 2, axis=1) <= 1
        on = np.where(inside[:, None], x0 + v, on)
    return on, ok & (vn[:, 0] > 0)


def _tangent_steps(H, h, aff, x, ball, lengths=(0.5, 0.2, 0.1, 0.03, 1e-2, 1e-3, 1e-4)):
    """Trial points from ``x``: Newton steps ``t = 1, 1/4, 1/16`` and gradient steps of lengths
    ``0.5 .. 10^-4`` of ``q`` on the manifold ``{|x| = 1, g_E = 0}`` (in the ball's interior,
    without the sphere), each mapped back onto it by :func:`_snap` (the kinks are kept exactly)."""
    N, m = x.shape
    Pn = aff[1]
    on_sphere = np.linalg.norm(x, axis=1) > 1 - 1e-12 if ball else np.ones(N, dtype=bool)
    v = np.einsum("nab,nb->na", Pn, x)
    vv = np.sum(v ** 2, axis=1)
    Pt = Pn - np.where((on_sphere & (vv > 1e-24))[:, None, None],
                       v[:, :, None] * v[:, None, :] / np.maximum(vv, 1e-300)[:, None, None], 0.0)
    grad = np.einsum("nab,nb->na", H, x) + h
    mu = np.where(on_sphere, np.sum(grad * x, axis=1), 0.0)
    gt = np.einsum("nab,nb->na", Pt, grad)
    Hs = Pt @ (H - mu[:, None, None] * np.eye(m)) @ Pt
    e, V = np.linalg.eigh(0.5 * (Hs + np.swapaxes(Hs, 1, 2)))
    scale = 1e-12 * (1 + np.abs(e).max(axis=1, keepdims=True))
    gv = np.einsum("nia,ni->na", V, gt)
    # Newton on the directions of negative curvature; a direction of nonnegative curvature
    # with a gradient component makes the model unbounded: then only gradient steps are tried
    neg = e < -scale
    d = np.einsum("nia,na->ni", V, np.where(neg, -gv / np.where(neg, e, -1.0), 0.0))
    ok = ~np.any(~neg & (np.abs(gv) > 1e-12 * (1 + np.abs(gv).max(axis=1, keepdims=True))), axis=1)
    d = np.where(ok[:, None], d, 0.0)
    gn = np.linalg.norm(gt, axis=1, keepdims=True)
    u = gt / np.maximum(gn, 1e-300)
    steps = [x + t * d for t in (1.0, 0.25, 1 / 16)] + [x + s * u for s in lengths]
    return [np.where(ok[:, None], y, x) for y, ok in (_snap(aff, y, ball) for y in steps)]


def _simple_patterns(prob):
    """Per configuration: every row free, and each row alone at each finite bound (rows with
    ``lo == hi`` stay at their bound): configuration indices and patterns."""
    K, n = prob.K, prob.n
    fixed = prob.lo == prob.hi                                             # (K, n)
    base = np.where(fixed, -1, 0).astype(np.int8)
    pats = [base]
    for i in range(n):
        for side, bound in ((-1, prob.lo), (1, prob.hi)):
            p = base.copy()
            p[:, i] = np.where(np.isfinite(bound[:, i]) & ~fixed[:, i], side, p[:, i])
            pats.append(p)
    pats = np.stack(pats, axis=1)                                          # (K, 1 + 2n, n)
    return np.repeat(np.arange(K), pats.shape[1]), pats.reshape(-1, n)


def _distinct_starts(k, f, active, count, fill=False):
    """Indices of the ``count`` best points of each configuration with distinct contact patterns;
    with ``fill``, configurations with fewer patterns get their next best points instead."""
    code = np.sum((active.astype(np.int64) + 1) * 3 ** np.arange(active.shape[1]), axis=1)
    order = np.lexsort((-f, code, k))                                      # best first within (k, pattern)
    first = np.r_[True, (np.diff(k[order]) != 0) | (np.diff(code[order]) != 0)]
    # distinct patterns first (by value), then the other points (by value)
    key = np.where(np.isin(np.arange(k.size), order[first]), f, -np.inf)
    rank_first = _rank_within(k, key)
    n_first = np.bincount(k[order[first]], minlength=k.max() + 1)
    if not fill:
        return np.flatnonzero((rank_first < count) & np.isfinite(key))
    rank_rest = _rank_within(k, np.where(np.isfinite(key), -np.inf, f))
    take = np.where(np.isfinite(key), rank_first < count, rank_rest < count - n_first[k])
    return np.flatnonzero(take)


def _releases(prob, which, kl, act_l, H, h, A, g0, flip, E, xl, ball, cap):
    """Trials releasing each kink of ``E``: the maximizer on the remaining kinks under the
    quadratic of either side, and local steps off the kink on either side (a kink
    intersection that is no maximum). Lists of (N, m) points and (N,) flags."""
    N = xl.shape[0]
    cands, oks = [], []
    e_idx = np.argsort(~E, axis=1, kind="stable")[:, :max(cap, 1)]
    for col in range(e_idx.shape[1]):
        e = e_idx[:, col]
        valid = E[np.arange(N), e]
        if not valid.any():
            continue
        Er = E.copy()
        Er[np.arange(N), e] = False
        aff_r = _affine(A, g0, Er)
        x_r, ok_r = _affine_trs(H, h, aff_r, xl)
        cands.append(x_r)
        oks.append(ok_r & valid)
        other = act_l.copy()
        row = e // 2
        other[np.arange(N), row] = np.where(valid, flip[np.arange(N), e], other[np.arange(N), row])
        H2, h2, *_ = prob.model(which, kl, other)
        # the kinks of E other than e, in the other pattern's constraint numbering: same rows, same sides
        x_o, ok_o = _affine_trs(H2, h2, aff_r, xl)
        cands.append(x_o)
        oks.append(ok_o & valid)
        for Hq, hq in ((H, h), (H2, h2)):
            for step in _tangent_steps(Hq, hq, aff_r, xl, ball, lengths=(1e-2, 1e-3, 1e-4)):
                cands.append(step)
                oks.append(valid)
    return cands, oks


def _best_trial(prob, which, kl, cands, oks, xl, ball):
    """Evaluate the trials (lists of (N, m) points and (N,) flags): each start's best point, its
    value (-inf where no trial is valid), ``lambda`` and active bounds."""
    N, m = xl.shape
    X = np.stack(cands, axis=1)                                            # (N, Q, m)
    OK = np.stack(oks, axis=1)
    nrm = np.linalg.norm(X, axis=2, keepdims=True)
    X = X / np.maximum(nrm, 1.0) if ball else X / np.maximum(nrm, 1e-300)
    OK &= np.all(np.isfinite(X), axis=2)
    X = np.where(OK[..., None], X, xl[:, None])
    vals, lams, acts = prob.evaluate_grouped(which, kl, X, counted=OK)
    b = np.argmax(np.where(OK, vals, -np.inf), axis=1)
    r = np.arange(N)
    return X[r, b], np.where(OK[r, b], vals[r, b], -np.inf), lams[r, b], acts[r, b]


def _ascend(prob, which, k, x, f, lam, active, ball, done_at, max_iter=60):
    """Local ascent by the region quadratics with kink handling (see module doc); batched over starts.

    The starts of configuration ``k`` stop as soon as one of them reaches ``done_at[k]`` (the value
    that certifies the maximum: the largest bound over ``1 + rtol``)."""
    m = x.shape[1]
    cap = m if ball else m - 1
    x, f, lam, active = x.copy(), f.copy(), lam.copy(), active.copy()
    live = np.arange(x.shape[0])
    for _ in range(max_iter):
        top = np.full(prob.K, -np.inf)
        np.maximum.at(top, k, f)
        live = live[top[k[live]] < done_at[k[live]]]
        if live.size == 0 or cap < 0:
            break
        kl, xl = k[live], x[live]
        H, h, q0, A, g0, flip = prob.model(which, kl, active[live])
        N, J = g0.shape
        g = np.einsum("nja,na->nj", A, xl) + g0
        near = np.abs(g) <= KINK_TOL
        order = np.argsort(np.where(near, np.abs(g), np.inf), axis=1)
        rank = np.empty_like(order)
        np.put_along_axis(rank, order, np.arange(J)[None].repeat(N, 0), axis=1)
        E = near & (rank < cap)
        cands, oks = [], []
        aff_E = _affine(A, g0, E)
        x_a, ok_a = _affine_trs(H, h, aff_E, xl)
        cands.append(x_a)
        oks.append(ok_a)
        # first constraint crossed on the way to x_a
        ga = np.einsum("nja,na->nj", A, x_a) + g0
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(~E & (ga > 0) & (g <= 0), -g / (ga - g), np.inf)
        j = np.argmin(t, axis=1)
        tj = t[np.arange(N), j]
        has = np.isfinite(tj) & (np.sum(E, axis=1) < cap + (1 if ball else 0))
        Ej = E.copy()
        Ej[np.arange(N), j] |= has
        aff_Ej = _affine(A, g0, Ej)
        x_b, ok_b = _affine_trs(H, h, aff_Ej, xl)
        cands.append(x_b)
        oks.append(ok_b & has)
        # the way towards x_a: its crossing point (mapped onto the manifold with the kink crossed,
        # so that it lies on that kink) and fractions of the way (mapped onto the manifold)
        x_t, ok_s = _snap(aff_Ej, xl + np.where(has, tj, 0.0)[:, None] * (x_a - xl), ball)
        cands.append(x_t)
        oks.append(has & ok_s)
        for frac in (0.5 ** i for i in range(1, 6)):
            x_t, ok_s = _snap(aff_E, xl + frac * (x_a - xl), ball)
            cands.append(x_t)
            oks.append(ok_a & ok_s)
        # Newton and gradient steps of q_P on the manifold {|x| = 1, g_E = 0} (local maxima of q_P
        # that are not its maximum on the sphere, and slow progress along kinks)
        for step in _tangent_steps(H, h, aff_E, xl, ball):
            cands.append(step)
            oks.append(np.ones(N, dtype=bool))
        # the nearest other kink: snap onto it (nearest point of the manifold) and step along it
        dist = np.where(E | ~np.isfinite(g), np.inf, np.abs(g))
        jn = np.argmin(dist, axis=1)
        has_n = np.isfinite(dist[np.arange(N), jn]) & (np.sum(E, axis=1) < cap)
        En = E.copy()
        En[np.arange(N), jn] |= has_n
        aff_n = _affine(A, g0, En)
        x_s, ok_s = _snap(aff_n, xl, ball)
        ok_s &= has_n
        cands.append(x_s)
        oks.append(ok_s)
        for step in _tangent_steps(H, h, aff_n, np.where(ok_s[:, None], x_s, xl), ball)[:3]:
            cands.append(step)
            oks.append(ok_s)
        xb, fb, lb, ab = _best_trial(prob, which, kl, cands, oks, xl, ball)
        better = fb > f[live] * (1 + STEP_GAIN) + 1e-300
        # releases of the kinks only where the other trials gain nothing (they rarely do better)
        rest = np.flatnonzero(~better & np.any(E, axis=1))
        if rest.size:
            cands, oks = _releases(prob, which, kl[rest], active[live][rest], H[rest], h[rest], A[rest], g0[rest],
                                   flip[rest], E[rest], xl[rest], ball, cap)
            if cands:
                xr, fr, lr, ar = _best_trial(prob, which, kl[rest], cands, oks, xl[rest], ball)
                up = fr > fb[rest]
                xb[rest[up]], fb[rest[up]], lb[rest[up]], ab[rest[up]] = xr[up], fr[up], lr[up], ar[up]
                better = fb > f[live] * (1 + STEP_GAIN) + 1e-300
        idx = live[better]
        x[idx], f[idx], lam[idx], active[idx] = xb[better], fb[better], lb[better], ab[better]
        # starts of one configuration at the same point go on as one (their futures are equal)
        _, first = np.unique(np.column_stack([k[idx], x[idx]]), axis=0, return_index=True)
        live = idx[np.sort(first)]
    return x, f, lam, active


def _check(name, a, shape):
    a = np.asarray(a, dtype=float)
    if a.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {a.shape}")
    if np.any(np.isnan(a)) or (name not in ("lo", "hi") and not np.all(np.isfinite(a))):
        raise InputError(f"{name} must be finite" + (" (no NaN)" if name in ("lo", "hi") else ""))
    return np.ascontiguousarray(a)


def _search(prob, which, ball, rtol, budget):
    """Branch and bound of metric ``which`` (0: Psi, 1: Omega) for every configuration."""
    K, m = prob.K, prob.m
    spent0 = prob.evaluations.copy()
    cells = _Cells.initial(K, m, ball)
    while cells.k.size < INITIAL_CELLS * K and cells.radii().max() > 0:
        cells = cells.split()
    x = cells.centres()
    f, lam, act = prob.evaluate(which, cells.k, x)
    ub = _cell_bounds(prob, which, cells, x, f, lam, act, np.full(K, -np.inf))
    # every pattern seen, the pattern with every row free and its neighbours with one row at a
    # bound propose the maximizer of their quadratic on the sphere (exact where it lies in the
    # pattern's region); the incumbent is the best of the local ascents from the best points
    seen = _distinct_starts(cells.k, f, act, INITIAL_CELLS)
    extra_k, extra_a = _simple_patterns(prob)
    jk = np.concatenate([cells.k[seen], extra_k])
    ja = np.concatenate([act[seen], extra_a])
    H, h, q0, *_ = prob.model(which, jk, ja)
    # both signs of the top eigenvector where the quadratic is (nearly) even: one may lie outside
    xj = np.concatenate([_sphere_trs(H, h, np.ones(jk.size), sgn * np.ones((jk.size, m)))[0] for sgn in (1, -1)])
    jk = np.concatenate([jk, jk])
    fj, lj, aj = prob.evaluate(which, jk, xj)
    pk, px = np.concatenate([cells.k, jk]), np.concatenate([x, xj])
    pf, pl, pa = np.concatenate([f, fj]), np.concatenate([lam, lj]), np.concatenate([act, aj])
    top = _distinct_starts(pk, pf, pa, STARTS, fill=True)
    bound = np.full(K, -np.inf)
    np.maximum.at(bound, cells.k, ub)
    ax, af, _, _ = _ascend(prob, which, pk[top], px[top], pf[top], pl[top], pa[top], ball, bound / (1 + rtol))
    best = np.flatnonzero(_rank_within(pk[top], af) == 0)
    best = best[np.argsort(pk[top][best])]
    bx, bf = ax[best], af[best]
    pruned = np.zeros(K)
    while True:
        thresh = bf * (1 + rtol) + 1e-300
        open_ = ub > thresh[cells.k]
        np.maximum.at(pruned, cells.k[~open_], ub[~open_])
        cells, ub = cells.take(np.flatnonzero(open_)), ub[open_]
        left = budget - (prob.evaluations - spent0)
        if cells.k.size == 0:
            break
        allowed = left[cells.k] // 2
        r = _rank_within(cells.k, ub)
        go = r < allowed
        if not go.any():
            np.maximum.at(pruned, cells.k, ub)                             # budget spent: their bounds stand
            break
        stay_k, stay_ub = cells.k[~go], ub[~go]
        children = cells.take(np.flatnonzero(go)).split()
        xc = children.centres()
        fc, lc, ac = prob.evaluate(which, children.k, xc)
        fc_best = np.full(K, -np.inf)
        np.maximum.at(fc_best, children.k, fc)
        ubc = _cell_bounds(prob, which, children, xc, fc, lc, ac, np.maximum(bf, fc_best) * (1 + rtol))
        # local ascents from the child centre with the largest bound (where the maximum may be) and
        # from the best child centre when it beats the best value (a basin not climbed yet)
        live = ubc > bf[children.k] * (1 + rtol)
        st = np.flatnonzero(live)[_rank_within(children.k[live], ubc[live]) == 0]
        better = np.flatnonzero(fc > bf[children.k])
        st = np.union1d(st, better[_rank_within(children.k[better], fc[better]) == 0])
        if st.size:
            bound = np.full(K, -np.inf)
            np.maximum.at(bound, children.k, ubc)
            np.maximum.at(bound, stay_k, stay_ub)
            ax, af, _, _ = _ascend(prob, which, children.k[st], xc[st], fc[st], lc[st], ac[st], ball,
                                   np.maximum(bound, pruned) / (1 + rtol))
            kk = children.k[st]
            for i in np.argsort(af):     # ascending: the best of a configuration's two is written last
                if af[i] > bf[kk[i]]:
                    bf[kk[i]], bx[kk[i]] = af[i], ax[i]
        cells, ub = children, ubc
        if stay_k.size:
            # cells left unsplit for lack of budget: their bounds stand
            np.maximum.at(pruned, stay_k, stay_ub)
    upper = np.maximum(pruned, bf * (1 + BOUND_SAFETY))     # the value itself carries round-off
    return bf, bx, upper


def _omega(prob, ball, rtol, budget):
    """``Omega_max``: exact by pattern enumeration where the object's wrench has rank one
    (:mod:`.linear_max`), by branch and bound on the other configurations."""
    done, f, x, upper = exact_omega(prob, rtol, BOUND_SAFETY)
    if done.all():
        return f, x, upper
    rest = np.flatnonzero(~done)
    sub = prob.take(rest)
    out = [np.empty(prob.K), np.empty((prob.K, prob.m)), np.empty(prob.K)]
    for o, a, b in zip(out, (f, x, upper), _search(sub, 1, ball, rtol, budget)):
        o[done], o[rest] = a, b
    prob.evaluations[rest] += sub.evaluations
    return tuple(out)


def check_metrics(metrics, name="metrics"):
    """``metrics`` (names of :data:`METRICS`, or one string of them joined by commas) as a tuple
    (at least one, no repeats)."""
    names = [m.strip() for m in metrics.split(",")] if isinstance(metrics, str) else metrics
    try:
        names = tuple(names)
    except TypeError:
        names = None
    if not names or len(set(names)) != len(names) or not set(names) <= set(METRICS):
        raise InputError(f"{name} must name one or both of {list(METRICS)}, got {metrics!r}")
    return names


def piecewise_maxima(D, C, c_ext, lo, hi, G, I_obj, W, f_obj, *, rtol=1e-6, max_evaluations=600, solver="exact",
                     metrics=METRICS):
    """Scenario 2 maxima ``Psi_max``, ``Omega_max`` (eqs. 32-34) with certified upper bounds.

    Parameters
    ----------
    D : array_like, (K, n, n)
        Delassus matrices (eq. 20), symmetric positive definite.
    C : array_like, (K, n, n_a)
        Torque coupling: ``w = D lambda + c_ext + C tau``.
    c_ext : array_like, (K, n)
        External-wrench term of ``w``.
    lo, hi : array_like, (K, n)
        Bounds of ``lambda`` (may hold -inf / inf).
    G : array_like, (K, 3, n)
        Object wrench map: the object's wrench is ``G lambda + f_obj``.
    I_obj : array_like, (3, 3)
        Object inertia matrix (kg, kg m^2).
    W : array_like, (K, n_a, n_a)
        Torque metric ``B^T M_s^-1 B`` of the region ``tau^T W tau <= 1`` (eq. 34).
    f_obj : array_like, (3,)
        External wrench on the object (N, N, N m).
    rtol : float
        Relative gap ``(upper - value) / value`` at which a configuration's search stops.
    max_evaluations : int
        Box LCPs per configuration and metric after which the search stops (the upper
        bound then reports the remaining gap).
    solver : str
        Box-LCP backend (:func:`frictionwrench.solvers.solve_box_lcp`).
    metrics : sequence of {"psi", "omega"}
        The maxima to search (each is a search of its own, ``Psi`` 96% of the cost on the 4-joint
        grid, ``benchmarks/results/one_metric.md``); the others are NaN (values, torques and bounds).

    Returns
    -------
    PiecewiseMaxima
    """
    C = np.asarray(C, dtype=float)
    if C.ndim != 3 or C.shape[0] == 0 or C.shape[2] == 0:
        raise InputError(f"C must have shape (K, n, n_a) with K, n_a >= 1, got {C.shape}")
    K, n, m = C.shape
    C = _check("C", C, (K, n, m))
    D = _check("D", D, (K, n, n))
    c_ext = _check("c_ext", c_ext, (K, n))
    lo, hi = _check("lo", lo, (K, n)), _check("hi", hi, (K, n))
    G = _check("G", G, (K, 3, n))
    I_obj = _check("I_obj", I_obj, (3, 3))
    W = _check("W", W, (K, m, m))
    f_obj = _check("f_obj", f_obj, (3,))
    if np.any(lo > hi) or np.any(lo == np.inf) or np.any(hi == -np.inf):
        raise InputError("lo and hi must satisfy lo <= hi, lo < inf, hi > -inf in every row")
    if not (isinstance(rtol, (int, float)) and rtol >= 0):
        raise InputError(f"rtol must be a number >= 0, got {rtol!r}")
    metrics = check_metrics(metrics)
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, (int, np.integer)) or max_evaluations < 1:
        raise InputError(f"max_evaluations must be an integer >= 1, got {max_evaluations!r}")
    for name, M in (("D", D), ("I_obj", I_obj[None])):
        if not np.all(np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, -1, -2)))[..., 0] > 0):
            raise InputError(f"{name} must be symmetric positive definite")
    prob = _Problem(0.5 * (D + np.swapaxes(D, 1, 2)), C, c_ext, lo, hi, G, I_obj,
                    0.5 * (W + np.swapaxes(W, 1, 2)), f_obj, solver)
    radial = not np.any(c_ext)
    out = {}
    for which, name in enumerate(METRICS):
        ball = which == 1 or not radial
        if name not in metrics:
            out[which] = (np.full(K, np.nan), np.full((K, m), np.nan), np.full(K, np.nan))
        elif which == 1:
            out[which] = _omega(prob, ball, rtol, int(max_evaluations))
        else:
            out[which] = _search(prob, which, ball, rtol, int(max_evaluations))
    tau = {w: np.einsum("kab,kb->ka", prob.T, out[w][1]) for w in (0, 1)}
    conv = np.stack([out[w][2] <= out[w][0] * (1 + rtol) * (1 + 2 * BOUND_SAFETY) + 1e-300 for w in (0, 1)], axis=1)
    return PiecewiseMaxima(out[0][0], out[1][0], tau[0], tau[1], out[0][2], out[1][2], prob.evaluations.copy(),
                           conv)
