"""Compiled kernel of :mod:`.linear_max`: the maximum of ``v^T lambda(x) + s`` over the unit ball.

``lambda(x)`` solves the box LCP ``w = D lambda + c + CT x``, ``lo <= lambda <= hi``. For each
pattern of active bounds (free rows ``F``, rows ``B`` at ``beta_B``) ``lambda`` is affine,
``lambda_F = -D_FF^-1 (c_F + D_FB beta_B + CT_F x)``, so ``phi = v^T lambda + s = a^T x + b`` on
the pattern's region ``{A x <= d}`` (a polyhedron). Its largest value there over the ball is at
an extreme point: a vertex of the region inside the ball (``m`` constraints active) or a point
of the sphere, where ``phi`` restricted to the sphere of an affine set ``{A_E x = d_E}`` has its
only local maximum ``x0 + rho Pi a / |Pi a|``. The kernel takes the patterns in decreasing order
of ``b + |a|`` (the maximum over the ball without the region) and stops when that cannot beat the
best value; in each other one it searches these candidates from the relaxed maximizer, adding the
constraints it violates (:func:`_best_in_region`).
"""

from pathlib import Path

import numpy as np

from ..solvers.jit import njit
from ._ball_search import FEASIBLE_TOL, _best_in_region, _cholesky_solve

#: the other source file of the kernels here (their disk cache is stamped with it too)
SOURCES = (str(Path(__file__).with_name("_ball_search.py")),)


@njit(inline="always", depends=SOURCES)
def _statuses(lo, hi, code, status):
    """Decode pattern number ``code`` into ``status`` (-1 lower, 0 free, 1 upper); False if invalid."""
    n = lo.size
    for i in range(n):
        if lo[i] == hi[i]:
            status[i] = -1                                  # a fixed row is always at its bound
            continue
        digit = code % 3
        code //= 3
        if digit == 1 and lo[i] == -np.inf or digit == 2 and hi[i] == np.inf:
            return False
        status[i] = 0 if digit == 0 else (-1 if digit == 1 else 1)
    return code == 0                                        # fixed rows take no digit: one code each


@njit(inline="always", depends=SOURCES)
def _free_rows(status, F):
    k = 0
    for i in range(status.size):
        if status[i] == 0:
            F[k] = i
            k += 1
    return k


@njit(inline="always", depends=SOURCES)
def _beta(lo, hi, status, j):
    return lo[j] if status[j] < 0 else hi[j]


@njit(inline="always", depends=SOURCES)
def _fixed_part(D, c, lo, hi, status, i):
    """``c_i + D_iB beta_B``: row ``i`` of ``w`` at ``lambda_F = 0`` (the rows ``B`` at their bounds)."""
    r = c[i]
    for j in range(c.size):
        if status[j] != 0:
            r += D[i, j] * _beta(lo, hi, status, j)
    return r


@njit(depends=SOURCES)
def _free_set_terms(D, CT, c, v, s, mask, g, terms, F, M, R):
    """The terms of the bound ``b + |a|`` (``phi = a^T x + b``: its largest value over the whole ball)
    shared by every pattern whose free rows ``F`` are the bits of ``mask``, from one solve
    ``y = D_FF^-1 v_F``: ``a = -CT_F^T y`` and ``b = base + sum_{j in B} beta_j g_j`` for the rows ``B``
    at their bounds ``beta``, with ``base = s - y^T c_F`` and ``g_j = v_j - (D_FB^T y)_j``. Writes ``g``
    (n,) and ``terms``: ``|a|``, ``base``, the size of their terms and those of each ``g_j`` (``3 + n``;
    the round-off is about ``eps`` times the size); False if ``D_FF`` is singular. (``3^n`` patterns
    share ``2^n`` free sets: one solve per free set instead of one per pattern.)"""
    n, m = CT.shape
    k = 0
    for i in range(n):
        if mask >> i & 1:
            F[k] = i
            k += 1
    used = False
    for u in range(k):
        used |= v[F[u]] != 0.0
    for u in range(k):
        R[u, 0] = 0.0
    if used:
        for u in range(k):
            for w in range(k):
                M[u, w] = D[F[u], F[w]]
            R[u, 0] = v[F[u]]
        if not _cholesky_solve(M, k, R):
            return False
    an = 0.0
    for j in range(m):
        t = 0.0
        for u in range(k):
            t -= R[u, 0] * CT[F[u], j]
        an += t * t
    an = np.sqrt(an)
    base, size = s, abs(s)
    for u in range(k):
        base -= R[u, 0] * c[F[u]]
        size += abs(R[u, 0] * c[F[u]])
    for j in range(n):
        t, ts = v[j], abs(v[j])
        for u in range(k):
            t -= D[F[u], j] * R[u, 0]
            ts += abs(D[F[u], j] * R[u, 0])
        g[j] = t
        terms[3 + j] = ts
    terms[0], terms[1], terms[2] = an, base, size + an
    return True


@njit(depends=SOURCES)
def _affine_map(D, CT, c, lo, hi, status, P, p, F, M, R):
    """``lambda = P x + p`` (n, m), (n,) of the pattern ``status``; False if ``D_FF`` is singular.
    ``F``, ``M``, ``R``: scratch of shapes (n,), (n, n), (n, m + 1)."""
    n, m = CT.shape
    k = _free_rows(status, F)
    for a in range(k):
        i = F[a]
        for b in range(k):
            M[a, b] = D[i, F[b]]
        for j in range(m):
            R[a, j] = -CT[i, j]
        R[a, m] = -_fixed_part(D, c, lo, hi, status, i)
    if not _cholesky_solve(M, k, R):
        return False
    for i in range(n):
        for j in range(m):
            P[i, j] = 0.0
        p[i] = 0.0 if status[i] == 0 else (lo[i] if status[i] < 0 else hi[i])
    for a in range(k):
        for j in range(m):
            P[F[a], j] = R[a, j]
        p[F[a]] = R[a, m]
    return True


@njit(depends=SOURCES)
def _region(D, CT, c, lo, hi, status, P, p, A, d, rows):
    """The region's constraints ``A x <= d`` that cut the open unit ball (rows of unit length),
    ``rows``: the LCP row of each (a free row's two sides are parallel: never both active).

    Returns their number, or -1 when the region misses the ball (a constraint violated on all of it).
    One compiled function: its loops over rows and constraints share the scratch arrays; split,
    each part would need its own.
    """
    n, m = CT.shape
    p_scale = 0.0                                            # size of the terms of lambda's slopes
    for i in range(n):
        for j in range(m):
            p_scale = max(p_scale, abs(P[i, j]))
    r = 0
    for i in range(n):
        for side in range(2):
            scale = 0.0
            slope = p_scale
            if status[i] == 0:                               # free: lo <= lambda_i <= hi
                bound = lo[i] if side == 0 else hi[i]
                if not np.isfinite(bound):
                    continue
                sg = -1.0 if side == 0 else 1.0
                for j in range(m):
                    A[r, j] = sg * P[i, j]
                d[r] = sg * (bound - p[i])
                scale = abs(bound) + abs(p[i])
            else:                                            # at a bound: w_i >= 0 (lower), <= 0 (upper)
                if lo[i] == hi[i] or (side == 0) != (status[i] < 0):
                    continue
                sg = -1.0 if status[i] < 0 else 1.0
                wc = c[i]
                scale = abs(c[i])
                slope = 0.0
                for j in range(m):
                    t = CT[i, j]
                    terms = abs(CT[i, j])
                    for q in range(n):
                        t += D[i, q] * P[q, j]
                        terms += abs(D[i, q] * P[q, j])
                    A[r, j] = sg * t
                    slope = max(slope, terms)
                for q in range(n):
                    wc += D[i, q] * p[q]
                    scale += abs(D[i, q] * p[q])
                d[r] = -sg * wc
            nrm = 0.0
            for j in range(m):
                nrm += A[r, j] ** 2
            nrm = np.sqrt(nrm)
            if nrm <= 1e-13 * slope or nrm == 0.0:         # constant in x (its terms cancel)
                if d[r] < -1e-12 * scale:
                    return -1
                continue
            for j in range(m):
                A[r, j] /= nrm
            d[r] /= nrm
            if d[r] < -1.0 - FEASIBLE_TOL:
                return -1
            if d[r] < 1.0:                                   # else it holds on the whole ball
                rows[r] = i
                r += 1
    return r


def _example():
    """Tiny arguments of :func:`max_linear`, with the types of the real calls (:func:`..solvers.jit.ahead`)."""
    n, m = 2, 2
    return (np.eye(n)[None] * 2.0, np.ones((1, n, m)), np.zeros((1, n)), np.array([[0.0, -1.0]]),
            np.array([[np.inf, 1.0]]), np.ones((1, n)), np.zeros(1), 0, 1, np.empty(1), np.empty(1), np.zeros((1, m)))


@njit(nogil=True, example=_example, depends=SOURCES)
def max_linear(D, CT, c, lo, hi, v, s, start, stop, value, upper, xbest):
    """For every configuration ``k`` of ``start:stop``: ``value[k]`` the largest candidate
    ``v^T lambda(x) + s`` on the unit ball, attained at ``xbest[k]``; ``upper[k]`` an upper bound of
    the maximum: ``value[k]``, or larger where a set was not searched (``phi`` constant on it, rows
    nearly dependent, ``D_FF`` singular).

    One compiled function that releases the GIL over a range of configurations (threads): its
    scratch is allocated once per range.
    """
    n, m = CT.shape[1:]
    total = 1
    for i in range(n):
        total *= 3
    status = np.empty(n, np.int8)
    P, p = np.empty((n, m)), np.empty(n)
    A, d, rows = np.empty((2 * n, m)), np.empty(2 * n), np.empty(2 * n, np.int64)
    a = np.empty(m)
    F, M, R, R1 = np.empty(n, np.int64), np.empty((n, n)), np.empty((n, m + 1)), np.empty((n, 1))
    Gm, R2, idx, x = np.empty((m, m)), np.empty((m, 2)), np.empty(m, np.int64), np.empty(m)
    sets, sizes = np.empty((1 << 2 * n, m), np.int64), np.empty(1 << 2 * n, np.int64)
    bounds, seen = np.empty((1 << 2 * n, 2)), np.empty(1 << 2 * n, np.bool_)
    Ub = np.empty(total)
    codes = np.empty(total, np.int64)
    g, terms, ok = np.empty((1 << n, n)), np.empty((1 << n, 3 + n)), np.empty(1 << n, np.bool_)
    for k in range(start, stop):
        Dk, CTk, ck, lok, hik, vk = D[k], CT[k], c[k], lo[k], hi[k], v[k]
        fixed = 0                                           # rows with lo = hi: never free
        for i in range(n):
            if lok[i] == hik[i]:
                fixed |= 1 << i
        vn2 = 0.0
        for i in range(n):
            vn2 += vk[i] ** 2
        # pass 1: the bound b + |a| of every pattern (its largest value over the whole ball), from
        # the terms of its free rows
        for mask in range(1 << n):
            ok[mask] = mask & fixed == 0 and _free_set_terms(Dk, CTk, ck, vk, s[k], mask, g[mask], terms[mask],
                                                             F, M, R1)
        count = 0
        bad = -np.inf
        for code in range(total):
            if not _statuses(lok, hik, code, status):
                continue
            mask = 0
            for i in range(n):
                if status[i] == 0:
                    mask |= 1 << i
            if not ok[mask]:
                bad = np.inf
                continue
            U, size = terms[mask, 1] + terms[mask, 0], terms[mask, 2]
            for j in range(n):
                if status[j] != 0:
                    beta = _beta(lok, hik, status, j)
                    U += beta * g[mask, j]
                    size += abs(beta) * terms[mask, 3 + j]
            if np.isnan(U):                                 # (terms that overflow): no bound
                bad = np.inf
                continue
            Ub[count] = U + 1e-12 * size                    # above the value, whatever the round-off
            codes[count] = code
            count += 1
        best = -np.inf
        degenerate = bad
        for _ in range(count):                              # patterns by decreasing bound
            o = 0
            for i in range(1, count):
                if Ub[i] > Ub[o]:
                    o = i
            if Ub[o] <= best:
                break
            Ub[o] = -np.inf
            _statuses(lok, hik, codes[o], status)
            if not _affine_map(Dk, CTk, ck, lok, hik, status, P, p, F, M, R):
                degenerate = np.inf
                continue
            r = _region(Dk, CTk, ck, lok, hik, status, P, p, A, d, rows)
            if r < 0:
                continue
            bb = s[k]
            for i in range(n):
                bb += vk[i] * p[i]
            an = 0.0
            scale = 0.0
            for j in range(m):
                t = 0.0
                for i in range(n):
                    t += vk[i] * P[i, j]
                    scale += P[i, j] ** 2
                a[j] = t
                an += t * t
            constant = an <= 1e-26 * scale * vn2
            if constant:                                     # phi = b: any point of the region will do
                for j in range(m):
                    a[j] = np.sqrt(j + 2.0)
            best, deg = _best_in_region(a, bb, constant, A, d, rows, r, best, xbest[k], Gm, R2, idx, x, sets, sizes,
                                        bounds, seen)
            degenerate = max(degenerate, deg)
        value[k] = best
        upper[k] = max(best, degenerate)
