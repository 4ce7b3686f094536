"""Cells of the ball and their certified upper bounds (docs/algorithms.md, facts 2 and 3)."""

import numpy as np

from .._trs import dual_bound, sphere_multiplier
from ..quadratic import quad
from ._region import BOUND_SAFETY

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
    qc = quad(H, h, q0, x)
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

