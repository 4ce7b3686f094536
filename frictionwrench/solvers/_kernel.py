"""Compiled kernel of the ``exact`` box-LCP solver: a primal active-set method.

Solves ``min 0.5 x^T D x + c^T x  s.t.  lo <= x <= hi`` for symmetric positive
(semi)definite ``D``, i.e. the box LCP ``w = D x + c``, ``x_i = lo_i => w_i >= 0``,
``x_i = hi_i => w_i <= 0``, otherwise ``w_i = 0`` (MODEL.md section 3).

The method starts from the projection of 0 onto the box and keeps a working set of
variables held at a bound. Each iteration minimizes over the free variables (a
dense Cholesky solve), steps towards that minimizer until a bound blocks, and,
at a subspace minimizer, frees the bound with the most wrongly signed multiplier
``w_i``. For positive definite ``D`` the objective strictly decreases between
subspace minimizers, so no working set repeats and the method terminates in
finitely many steps; the final ``x`` is the solution of one linear system, exact
to round-off. Singular ``D`` (dependent rows) is handled by the minimum-change
least-squares step on the free set, and by a zero-curvature descent ray when the
free-set system is inconsistent.
"""

import numpy as np
from numba import njit, prange

SOLVED, MAX_ITER, UNBOUNDED, INFEASIBLE, NOT_FINITE, NOT_CONVEX = 0, 1, 2, 3, 4, 5
STATUS_TEXT = {
    SOLVED: "solved",
    MAX_ITER: "iteration limit reached",
    UNBOUNDED: "unbounded: D is singular and c is not in its range on the free set",
    INFEASIBLE: "infeasible bounds: lo > hi",
    NOT_FINITE: "non-finite data",
    NOT_CONVEX: "D is not positive semidefinite",
}


@njit(cache=True)
def _cholesky_solve(M, b, m, rel_tol):
    """Solve ``M y = b`` (m x m SPD, in place); False if a pivot is not positive."""
    dmax = 0.0
    for i in range(m):
        dmax = max(dmax, M[i, i])
    thresh = rel_tol * max(dmax, 1e-300)
    for j in range(m):
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        if s <= thresh:
            return False
        d = np.sqrt(s)
        M[j, j] = d
        for i in range(j + 1, m):
            t = M[i, j]
            for k in range(j):
                t -= M[i, k] * M[j, k]
            M[i, j] = t / d
    for i in range(m):  # forward: L z = b
        t = b[i]
        for k in range(i):
            t -= M[i, k] * b[k]
        b[i] = t / M[i, i]
    for i in range(m - 1, -1, -1):  # backward: L^T y = z
        t = b[i]
        for k in range(i + 1, m):
            t -= M[k, i] * b[k]
        b[i] = t / M[i, i]
    return True


@njit(cache=True)
def _solve_one(D, c, lo, hi, x, state, tol, max_iter):
    """Solve one box LCP; ``x`` and ``state`` (-1 lower, 0 free, 1 upper, 2 fixed) are outputs.

    Returns ``(status, iterations)``.
    """
    n = c.shape[0]
    dscale = 0.0
    cscale = 0.0
    for i in range(n):
        if not (np.isfinite(c[i]) and not np.isnan(lo[i]) and not np.isnan(hi[i])):
            return NOT_FINITE, 0
        if lo[i] > hi[i]:
            return INFEASIBLE, 0
        cscale = max(cscale, abs(c[i]))
        for j in range(n):
            if not np.isfinite(D[i, j]):
                return NOT_FINITE, 0
            dscale = max(dscale, abs(D[i, j]))
    for i in range(n):
        x[i] = min(max(0.0, lo[i]), hi[i])
        if lo[i] == hi[i]:
            state[i] = 2
        elif x[i] == lo[i]:
            state[i] = -1
        elif x[i] == hi[i]:
            state[i] = 1
        else:
            state[i] = 0
    free = np.empty(n, dtype=np.int64)
    M = np.empty((n, n))
    y = np.empty(n)
    for it in range(max_iter):
        m = 0
        for i in range(n):
            if state[i] == 0:
                free[m] = i
                m += 1
        # subspace minimizer: D_FF y = -(c_F + D_F,B x_B)
        for a in range(m):
            i = free[a]
            t = -c[i]
            for j in range(n):
                if state[j] != 0:
                    t -= D[i, j] * x[j]
            y[a] = t
            for b in range(m):
                M[a, b] = D[i, free[b]]
        unbounded_ray = False
        if m > 0 and not _cholesky_solve(M, y, m, 1e-13):
            status = _singular_step(D, c, x, free, m, y, dscale)
            if status == NOT_CONVEX:
                return NOT_CONVEX, it
            unbounded_ray = status == UNBOUNDED
        # ratio test along y - x_F
        alpha = np.inf if unbounded_ray else 1.0
        block = -1
        side = 0
        for a in range(m):
            i = free[a]
            p = y[a] - x[i]
            if p < 0.0 and lo[i] > -np.inf:
                r = (lo[i] - x[i]) / p
                if r < alpha:
                    alpha, block, side = r, i, -1
            elif p > 0.0 and hi[i] < np.inf:
                r = (hi[i] - x[i]) / p
                if r < alpha:
                    alpha, block, side = r, i, 1
        if block >= 0:
            for a in range(m):
                i = free[a]
                x[i] += alpha * (y[a] - x[i])
            x[block] = lo[block] if side < 0 else hi[block]
            state[block] = side
            continue
        if unbounded_ray:
            return UNBOUNDED, it
        for a in range(m):
            x[free[a]] = y[a]
        # at a subspace minimizer: free the bound whose multiplier is most wrongly signed
        xscale = 0.0
        for i in range(n):
            xscale = max(xscale, abs(x[i]))
        thresh = tol * (cscale + dscale * xscale)
        worst = -1
        worst_v = thresh
        for i in range(n):
            if state[i] == -1 or state[i] == 1:
                w = c[i]
                for j in range(n):
                    w += D[i, j] * x[j]
                v = -w if state[i] == -1 else w
                if v > worst_v:
                    worst, worst_v = i, v
        if worst < 0:
            return SOLVED, it + 1
        state[worst] = 0
    return MAX_ITER, max_iter


@njit(cache=True)
def _singular_step(D, c, x, free, m, y, dscale):
    """Step on a singular free set: least-change minimizer, or a descent ray.

    On return ``y[:m]`` holds the target point (or a point along the ray) for the
    free variables. Returns SOLVED, UNBOUNDED (``y - x_F`` is a zero-curvature
    descent ray) or NOT_CONVEX.
    """
    M = np.empty((m, m))
    g = np.empty(m)  # gradient of the subspace objective at the current x
    for a in range(m):
        i = free[a]
        t = c[i]
        for j in range(D.shape[0]):
            t += D[i, j] * x[j]
        g[a] = t
        for b in range(m):
            M[a, b] = D[i, free[b]]
    evals, evecs = np.linalg.eigh(M)
    cut = 1e-11 * max(dscale, 1e-300)
    if evals[0] < -cut:
        return NOT_CONVEX
    step = np.zeros(m)
    null_part = np.zeros(m)
    gscale = 0.0
    for a in range(m):
        gscale = max(gscale, abs(g[a]))
    for k in range(m):
        proj = 0.0
        for a in range(m):
            proj += evecs[a, k] * g[a]
        if evals[k] > cut:
            for a in range(m):
                step[a] -= evecs[a, k] * proj / evals[k]
        else:
            for a in range(m):
                null_part[a] -= evecs[a, k] * proj
    nn = 0.0
    for a in range(m):
        nn = max(nn, abs(null_part[a]))
    if nn > 1e-10 * max(gscale, 1e-300) and nn > 0.0:
        for a in range(m):
            y[a] = x[free[a]] + null_part[a]
        return UNBOUNDED
    for a in range(m):
        y[a] = x[free[a]] + step[a]
    return SOLVED


@njit(cache=True, parallel=True)
def solve_batch(D, c, lo, hi, tol, max_iter):
    """Solve N box LCPs. ``c`` is (N, n); ``D`` is (M, n, n) and ``lo``, ``hi`` (M', n), where
    M and M' divide N: consecutive blocks of N / M problems share one ``D`` (likewise bounds).

    Returns ``(x (N, n), state (N, n) int8, status (N,) int8, iterations (N,) int32)``.
    """
    N, n = c.shape
    x = np.empty((N, n))
    state = np.empty((N, n), dtype=np.int8)
    status = np.empty(N, dtype=np.int8)
    iters = np.empty(N, dtype=np.int32)
    gd = N // D.shape[0]
    gb = N // lo.shape[0]
    for k in prange(N):
        st, its = _solve_one(D[k // gd], c[k], lo[k // gb], hi[k // gb], x[k], state[k], tol, max_iter)
        status[k] = st
        iters[k] = its
    return x, state, status, iters
