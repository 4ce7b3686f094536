"""``newton``: a semismooth Newton method on De Saxce's natural map, with a line search.

The equation ``F(r) = r - P_K(r - (u + [mu ||u_t||, 0, 0])) = 0`` (``_core.natural_map``) is
piecewise smooth; its generalized Jacobian is ``I - G + G (I + E) M``, with ``G`` the 3x3 blocks
of the Jacobian of the projection on each cone at ``r - u_hat`` and ``E`` the derivative of
``mu ||u_t||`` (``mu u_t^T / ||u_t||`` in the normal row, 0 where ``u_t = 0``). Each step solves
that sparse system (scipy's SuperLU; ``M`` dense is solved densely), regularized by
``1e-10 I`` where ``M`` is singular, and a backtracking (Armijo) line search on ``||F||^2``
decides the step length. Fast near a solution (quadratic convergence where the states are
settled); far from one it may stall on a rank-deficient ``M`` (Acary, Bremond and Huber 2018
found Newton methods divergent on such sets): the status then says so. It ends with the
polish of the identified states (``_polish``). Warm start ``r0``.
"""

import numpy as np
import scipy.sparse as sp

from ..._checks import as_vector
from ._core import DIM, coulomb_residual, natural_map, project_cone
from ._polish import PROXIMAL, _factor, polish

OPTIONS = {"tol": 1e-10, "max_iter": 100, "r0": None}


def projection_jacobian(x, mu):
    """The 3x3 Jacobians (n, 3, 3) of the projection on the cones at the rows of ``x`` (n, 3)
    (an element of the generalized Jacobian on the cones' boundaries)."""
    n = mu.size
    xn, xt = x[:, 0], x[:, 1:]
    s = np.hypot(xt[:, 0], xt[:, 1])
    inside = s <= mu * xn
    polar = (mu * s <= -xn) & ~inside
    e = xt / np.where(s > 0, s, 1.0)[:, None]
    a = (xn + mu * s) / (1 + mu * mu)
    G = np.zeros((n, DIM, DIM))
    w = 1.0 / (1 + mu * mu)
    G[:, 0, 0] = w
    G[:, 0, 1:] = (w * mu)[:, None] * e
    G[:, 1:, 0] = (w * mu)[:, None] * e
    G[:, 1:, 1:] = (w * mu * mu)[:, None, None] * e[:, :, None] * e[:, None, :]
    ratio = np.where(s > 0, mu * a / np.where(s > 0, s, 1.0), 0.0)
    G[:, 1:, 1:] += ratio[:, None, None] * (np.eye(2)[None] - e[:, :, None] * e[:, None, :])
    G[inside] = np.eye(DIM)
    G[polar] = 0.0
    return G


def _blocks(B):
    """The block-diagonal sparse matrix of the 3x3 blocks ``B`` (n, 3, 3)."""
    n = B.shape[0]
    return sp.bsr_matrix((B, np.arange(n), np.arange(n + 1)), shape=(DIM * n, DIM * n)).tocsr()


def jacobian(M, q, mu, r):
    """``(F, J)``: the natural map at ``r`` and an element of its generalized Jacobian."""
    n = mu.size
    u = (M @ r + q).reshape(-1, DIM)
    R = r.reshape(-1, DIM)
    ut = np.hypot(u[:, 1], u[:, 2])
    v = u.copy()
    v[:, 0] += mu * ut
    G = projection_jacobian(R - v, mu)
    H = np.zeros((n, DIM, DIM))
    H[:, 0, 1:] = (mu / np.where(ut > 0, ut, 1.0))[:, None] * u[:, 1:] * (ut > 0)[:, None]
    H[:, [0, 1, 2], [0, 1, 2]] += 1.0
    F = (R - project_cone(R - v, mu)).ravel()
    Gs, Hs = _blocks(G), _blocks(H)
    J = sp.identity(DIM * n, format="csr") - Gs + Gs @ Hs @ sp.csr_matrix(M)
    return F, (J.tocsc() if sp.issparse(M) else J.toarray())


def solve(M, q, mu, tol=1e-10, max_iter=100, r0=None):
    """``(r, status, extras)``; ``extras``: iterations, polished (bool)."""
    n = mu.size
    r = np.zeros(DIM * n) if r0 is None else as_vector("r0", r0, DIM * n).copy()
    F = natural_map(M, q, mu, r)
    phi = F @ F
    ones = np.ones(DIM * n)
    status = "iteration limit reached"
    for it in range(1, max_iter + 1):
        F, J = jacobian(M, q, mu, r)
        solve_ = _factor(J, ones, PROXIMAL)
        step = solve_(-F) if solve_ is not None else None
        if step is None or not np.all(np.isfinite(step)):
            status = "singular Newton system"
            break
        t, phi = 1.0, F @ F
        while t > 1e-10:
            trial = r + t * step
            Ft = natural_map(M, q, mu, trial)
            if Ft @ Ft <= (1 - 1e-4 * t) * phi:
                break
            t /= 2
        if t <= 1e-10:
            status = "line search failed (no descent: a stalled semismooth Newton)"
            break
        r = trial
        if np.sqrt(Ft @ Ft) <= 1e-14 * (1 + np.abs(r).max()) or coulomb_residual(M, q, mu, r) <= tol:
            break
    new, res, ok = polish(M, q, mu, r)
    return new, ("solved" if res <= tol else status), {"iterations": it, "polished": ok}
