"""``nsgs``: nonsmooth Gauss-Seidel over the contacts, then an active-set polish.

Supports any ``M`` (dense or scipy sparse, stored as CSR), thousands of contacts; warm start
``r0`` (for example the answer of the ``convex`` relaxation). One sweep visits the contacts
in order and solves each local problem ``u_i = W_ii r_i + b_i`` (``b_i`` with the latest
forces of the other contacts) exactly: of the four states of ``_core`` the valid one
(closest to the current ``r_i`` if several are). Convergence is not guaranteed (Coulomb
problems are not monotone); the error is computed every sweep. Once it is below
``polish_below``, the state pattern of the iterate is solved exactly (:func:`_core.polish`)
and kept if its natural-map error is at most ``tol``; else the sweeps go on (polish again
each time the pattern changes). Status: solved, the sweep limit (with the error reached), or
divergence (``r`` NaN).
"""

import numpy as np
import scipy.sparse as sp
from ..jit import njit

from ..._checks import as_vector
from ._core import diagonal_blocks, identify, natural_map_error, polish

OPTIONS = {"tol": 1e-10, "max_sweeps": 2000, "polish_below": 1e-5, "r0": None}
STATUS_TEXT = ("solved", "sweep limit reached", "diverged (forces above 1e100)")


@njit()
def _local(a, b, c, d, bn, bt, mu, rn0, rt0):
    """Exact solution of one contact's problem ``u = [[a, b], [c, d]] r + (bn, bt)``;
    the valid state nearest ``(rn0, rt0)``, or a projected step when none is valid."""
    eps = 1e-14 * (abs(bn) + abs(bt) + 1e-300)
    best_n, best_t, best = 0.0, 0.0, np.inf
    if bn >= -eps:  # separated
        best = rn0 * rn0 + rt0 * rt0
    det = a * d - b * c
    if det != 0.0:  # stick
        rn = -(d * bn - b * bt) / det
        rt = -(a * bt - c * bn) / det
        if rn >= 0.0 and abs(rt) <= mu * rn * (1 + 1e-14) + 1e-300:
            dist = (rn - rn0) ** 2 + (rt - rt0) ** 2
            if dist < best:
                best_n, best_t, best = rn, rt, dist
    for s in (1.0, -1.0):  # slide+ (r_t = mu r_n, u_t <= 0), slide- (r_t = -mu r_n, u_t >= 0)
        den = a + s * mu * b
        if den != 0.0:
            rn = -bn / den
            if rn >= 0.0:
                ut = (c + s * mu * d) * rn + bt
                if -s * ut >= -eps:
                    dist = (rn - rn0) ** 2 + (s * mu * rn - rt0) ** 2
                    if dist < best:
                        best_n, best_t, best = rn, s * mu * rn, dist
    if best == np.inf:  # no valid state: a projected step on the cone
        w = max(abs(a), abs(d), 1e-300)
        un = a * rn0 + b * rt0 + bn
        ut = c * rn0 + d * rt0 + bt
        vn = rn0 - (un + mu * abs(ut)) / w
        vt = rt0 - ut / w
        if abs(vt) <= mu * vn:
            return vn, vt
        if mu * abs(vt) <= -vn:
            return 0.0, 0.0
        al = max(vn + mu * abs(vt), 0.0) / (1 + mu * mu)
        return al, mu * al * np.sign(vt)
    return best_n, best_t


@njit()
def _sweeps(indptr, indices, data, q, mu, W, r, count):
    """``count`` Gauss-Seidel sweeps over the contacts, in place on ``r``."""
    n = mu.size
    for _ in range(count):
        for i in range(n):
            bn, bt = q[2 * i], q[2 * i + 1]
            for k in range(indptr[2 * i], indptr[2 * i + 1]):
                bn += data[k] * r[indices[k]]
            for k in range(indptr[2 * i + 1], indptr[2 * i + 2]):
                bt += data[k] * r[indices[k]]
            a, b, c, d = W[i, 0, 0], W[i, 0, 1], W[i, 1, 0], W[i, 1, 1]
            rn0, rt0 = r[2 * i], r[2 * i + 1]
            bn -= a * rn0 + b * rt0
            bt -= c * rn0 + d * rt0
            r[2 * i], r[2 * i + 1] = _local(a, b, c, d, bn, bt, mu[i], rn0, rt0)


def solve(M, q, mu, tol=1e-10, max_sweeps=2000, polish_below=1e-5, r0=None):
    """``(r, status, extras)``; ``extras``: sweeps, polished (bool), polishes tried."""
    n = mu.size
    A = M if sp.issparse(M) else sp.csr_matrix(M)
    A.sort_indices()
    W = diagonal_blocks(A, n)
    r = np.zeros(2 * n) if r0 is None else as_vector("r0", r0, 2 * n).copy()
    done, chunk, tries, pattern = 0, 1, 0, None
    while done < max_sweeps:
        step = min(chunk, max_sweeps - done)
        _sweeps(A.indptr, A.indices, A.data, q, mu, W, r, step)
        done += step
        chunk = min(2 * chunk, 64)
        err = natural_map_error(A, q, mu, r)
        if err == np.inf or np.abs(r).max() > 1e100:
            return np.full(r.size, np.nan), STATUS_TEXT[2], {"sweeps": done, "polished": False, "polishes": tries}
        if err <= polish_below:
            codes = identify(A, q, mu, r)
            if pattern is None or np.any(codes != pattern):
                pattern, tries = codes, tries + 1
                new, new_err, ok = polish(A, q, mu, r, tol)
                if ok and new_err <= tol:
                    return new, "solved", {"sweeps": done, "polished": True, "polishes": tries}
            if err <= tol * 1e-3:  # converged without an exact pattern (degenerate)
                return r, "solved", {"sweeps": done, "polished": False, "polishes": tries}
    new, new_err, ok = polish(A, q, mu, r, tol)
    status = "solved" if new_err <= tol else STATUS_TEXT[1]
    return new, status, {"sweeps": done, "polished": ok, "polishes": tries + 1}
