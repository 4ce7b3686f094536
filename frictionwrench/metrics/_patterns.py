"""Compiled kernel of :mod:`.linear_max`: the maximum of ``v^T lambda(x) + s`` over the unit ball.

``lambda(x)`` solves the box LCP ``w = D lambda + c + CT x``, ``lo <= lambda <= hi``. For each
pattern of active bounds (free rows ``F``, rows ``B`` at ``beta_B``) ``lambda`` is affine,
``lambda_F = -D_FF^-1 (c_F + D_FB beta_B + CT_F x)``, so ``phi = v^T lambda + s = a^T x + b`` on
the pattern's region ``{A x <= d}`` (a polyhedron). Its largest value there over the ball is at
an extreme point: a vertex of the region inside the ball (``m`` constraints active) or a point
of the sphere, where ``phi`` restricted to the sphere of an affine set ``{A_E x = d_E}`` has its
only local maximum ``x0 + rho Pi a / |Pi a|``. The kernel takes the patterns in decreasing order
of ``b + |a|`` (the maximum over the ball without the region) and stops when that cannot beat the
best value; for the others it tries every such candidate (subsets ``E`` of the constraints that
cut the ball) and keeps the feasible ones.
"""

import numpy as np

from ..solvers._jit import njit

#: a candidate lies in a region when it violates no constraint by more than this (unit-ball distance)
FEASIBLE_TOL = 1e-9


@njit()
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
    return True


@njit()
def _cholesky_solve(M, k, R):
    """Solve ``M[:k, :k] Y = R[:k]`` in place (``R`` (k, r)); False when ``M`` is not positive definite."""
    for j in range(k):
        s = M[j, j]
        for p in range(j):
            s -= M[j, p] * M[j, p]
        if not s > 0.0:
            return False
        M[j, j] = np.sqrt(s)
        for i in range(j + 1, k):
            t = M[i, j]
            for p in range(j):
                t -= M[i, p] * M[j, p]
            M[i, j] = t / M[j, j]
    for col in range(R.shape[1]):
        for i in range(k):
            t = R[i, col]
            for p in range(i):
                t -= M[i, p] * R[p, col]
            R[i, col] = t / M[i, i]
        for i in range(k - 1, -1, -1):
            t = R[i, col]
            for p in range(i + 1, k):
                t -= M[p, i] * R[p, col]
            R[i, col] = t / M[i, i]
    return True


@njit()
def _affine_map(D, CT, c, lo, hi, status, P, p):
    """``lambda = P x + p`` (n, m), (n,) of the pattern ``status``; False if ``D_FF`` is singular."""
    n, m = CT.shape
    F = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        if status[i] == 0:
            F[k] = i
            k += 1
    M = np.empty((k, k))
    R = np.empty((k, m + 1))
    for a in range(k):
        i = F[a]
        for b in range(k):
            M[a, b] = D[i, F[b]]
        for j in range(m):
            R[a, j] = -CT[i, j]
        r = -c[i]
        for j in range(n):
            if status[j] != 0:
                r -= D[i, j] * (lo[j] if status[j] < 0 else hi[j])
        R[a, m] = r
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


@njit()
def _region(D, CT, c, lo, hi, status, P, p, A, d):
    """The region's constraints ``A x <= d`` that cut the open unit ball (rows of unit length).

    Returns their number, or -1 when the region misses the ball (a constraint violated on all of it).
    """
    n, m = CT.shape
    r = 0
    for i in range(n):
        for side in range(2):
            scale = 0.0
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
                for j in range(m):
                    t = CT[i, j]
                    for q in range(n):
                        t += D[i, q] * P[q, j]
                    A[r, j] = sg * t
                for q in range(n):
                    wc += D[i, q] * p[q]
                    scale += abs(D[i, q] * p[q])
                d[r] = -sg * wc
            nrm = 0.0
            for j in range(m):
                nrm += A[r, j] ** 2
            nrm = np.sqrt(nrm)
            if nrm <= 1e-13 * scale or nrm == 0.0:         # constant in x
                if d[r] < -1e-12 * scale:
                    return -1
                continue
            for j in range(m):
                A[r, j] /= nrm
            d[r] /= nrm
            if d[r] < -1.0 - FEASIBLE_TOL:
                return -1
            if d[r] < 1.0:                                   # else it holds on the whole ball
                r += 1
    return r


@njit()
def _best_in_region(a, b, constant, A, d, r, best, xbest):
    """Largest ``a^T x + b`` over the candidates of the region ``A[:r] x <= d[:r]`` in the ball.

    Updates ``xbest`` when a candidate beats ``best``; returns ``(best, degenerate)``, where
    ``degenerate`` is the largest value of an affine set on which ``phi`` is constant (its points
    were not tried; an upper bound of what they may give), else -inf. With ``constant`` the value
    is ``b`` wherever the region meets the ball: ``a`` is then any direction whose candidates
    find a point of it (the maximizer of a linear function over a compact set is among them).
    """
    m = a.size
    degenerate = -np.inf
    Gm = np.empty((m, m))
    R = np.empty((m, 2))
    idx = np.empty(m, np.int64)
    x = np.empty(m)
    for mask in range(1 << r):
        e = 0
        for j in range(r):
            if mask >> j & 1:
                if e == m:
                    e = m + 1
                    break
                idx[e] = j
                e += 1
        if e > m:
            continue
        # x0 = A_E^T G^-1 d_E, Pi a = a - A_E^T G^-1 A_E a (G = A_E A_E^T)
        for u in range(e):
            for w in range(e):
                s = 0.0
                for j in range(m):
                    s += A[idx[u], j] * A[idx[w], j]
                Gm[u, w] = s
            s = 0.0
            for j in range(m):
                s += A[idx[u], j] * a[j]
            R[u, 0] = d[idx[u]]
            R[u, 1] = s
        ok = _cholesky_solve(Gm, e, R[:e])
        if not ok:
            continue
        for u in range(e):                                   # rows nearly dependent: skip (a subset covers it)
            if not Gm[u, u] > 1e-6:
                ok = False
        if not ok:
            continue
        x0n = 0.0
        pin = 0.0
        an = 0.0
        for j in range(m):
            s0 = 0.0
            s1 = 0.0
            for u in range(e):
                s0 += A[idx[u], j] * R[u, 0]
                s1 += A[idx[u], j] * R[u, 1]
            x[j] = s0
            R_j = a[j] - s1
            x0n += s0 * s0
            pin += R_j * R_j
            an += a[j] * a[j]
        if x0n > 1.0 + FEASIBLE_TOL:
            continue
        pin = np.sqrt(pin)
        if e < m:
            if pin <= 1e-12 * np.sqrt(an):
                v = b
                if not constant:
                    for j in range(m):
                        v += a[j] * x[j]
                degenerate = max(degenerate, v)
                continue
            rho = np.sqrt(max(1.0 - x0n, 0.0)) / pin
            for j in range(m):
                s1 = 0.0
                for u in range(e):
                    s1 += A[idx[u], j] * R[u, 1]
                x[j] += rho * (a[j] - s1)
        v = b
        if not constant:
            for j in range(m):
                v += a[j] * x[j]
        if v <= best:
            continue
        feasible = True
        for q in range(r):
            s = -d[q]
            for j in range(m):
                s += A[q, j] * x[j]
            if s > FEASIBLE_TOL:
                feasible = False
                break
        if feasible:
            best = v
            xbest[:] = x
    return best, degenerate


@njit()
def max_linear(D, CT, c, lo, hi, v, s, value, upper, xbest):
    """For every configuration ``k``: ``value[k]`` the largest candidate ``v^T lambda(x) + s`` on the
    unit ball, attained at ``xbest[k]``; ``upper[k]`` an upper bound of the maximum (``value[k]``,
    or larger where ``phi`` is constant on an affine set that was not tried, or ``D_FF`` singular)."""
    K, n, m = CT.shape
    total = 1
    for i in range(n):
        total *= 3
    status = np.empty(n, np.int8)
    P = np.empty((n, m))
    p = np.empty(n)
    A = np.empty((2 * n, m))
    d = np.empty(2 * n)
    a = np.empty(m)
    Ub = np.empty(total)
    codes = np.empty(total, np.int64)
    for k in range(K):
        Dk, CTk, ck, lok, hik, vk = D[k], CT[k], c[k], lo[k], hi[k], v[k]
        vn2 = np.sum(vk ** 2)
        # pass 1: the bound b + |a| of every pattern (its largest value over the whole ball)
        count = 0
        bad = -np.inf
        for code in range(total):
            if not _statuses(lok, hik, code, status):
                continue
            if not _affine_map(Dk, CTk, ck, lok, hik, status, P, p):
                bad = np.inf
                continue
            bb = s[k]
            an = 0.0
            for j in range(m):
                t = 0.0
                for i in range(n):
                    t += vk[i] * P[i, j]
                an += t * t
            for i in range(n):
                bb += vk[i] * p[i]
            Ub[count] = bb + np.sqrt(an)
            codes[count] = code
            count += 1
        order = np.argsort(-Ub[:count])
        best = -np.inf
        degenerate = bad
        for o in range(count):
            if Ub[order[o]] <= best:
                break
            _statuses(lok, hik, codes[order[o]], status)
            _affine_map(Dk, CTk, ck, lok, hik, status, P, p)
            r = _region(Dk, CTk, ck, lok, hik, status, P, p, A, d)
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
            best, deg = _best_in_region(a, bb, constant, A, d, r, best, xbest[k])
            degenerate = max(degenerate, deg)
        value[k] = best
        upper[k] = max(best, degenerate)
