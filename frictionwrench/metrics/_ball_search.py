"""The search of :mod:`._patterns` within one pattern's region: the largest value of an affine
function over the part of the unit ball where the region's constraints hold, by the candidates of
sets of active constraints (:func:`_best_in_region`), and the small Cholesky solve both use."""

import numpy as np

from ..solvers.jit import njit

#: a candidate lies in a region when it violates no constraint by more than this (unit-ball distance)
FEASIBLE_TOL = 1e-9
#: a constraint added to a set counts as independent of the set's rows when its distance from their
#: span is at least this (the Gram matrix then has a condition number below about 1e6); a smaller
#: distance that a failed factorization cannot measure is taken as ``UNMEASURED``
INDEPENDENT = 1e-3
UNMEASURED = 1e-7


@njit(inline="always")
def _cholesky_solve(M, k, R):
    """Solve ``M[:k, :k] Y = R[:k]`` in place; False when ``M`` is not positive definite."""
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
def _best_in_region(a, b, constant, A, d, rows, r, best, xbest, Gm, R, idx, x, sets, sizes, bounds, seen):
    """Largest ``a^T x + b`` over the region ``A[:r] x <= d[:r]`` (unit rows) in the unit ball.

    The candidate of a set ``E`` of constraints held as equalities is the maximizer over the ball
    and ``{A_E x = d_E}``: ``x0 + rho Pi a / |Pi a|`` (or the vertex ``x0`` when ``|E| = m``).
    Where it violates constraints, one of them is active at the maximum over the region (the
    problem is convex and the candidate its unique relaxed maximizer), so the search adds each
    in turn to ``E``; a candidate's value bounds those of every set grown from it, so sets that
    cannot beat ``best`` are not grown. A constraint added at distance ``delta`` from the span of
    the set's rows moves by at most ``2 delta`` over the set within the ball: where its violation
    is larger, the set is infeasible. Updates ``xbest`` when a feasible candidate beats ``best``;
    returns ``(best, degenerate)``, where ``degenerate`` bounds what the sets not searched might
    give (a row nearly dependent yet maybe consistent, or ``phi`` constant on an affine set),
    else -inf. With ``constant`` the value is ``b`` wherever the region meets the ball: ``a`` is
    then any direction, whose search finds a point of it. ``sets`` (rows in the order added),
    ``sizes``, ``bounds`` (the parent's value and the added row's violation), ``seen``: scratch of
    ``2^r`` entries; ``idx`` (m,) the set being tried.
    One compiled function: the search over active sets keeps its stack of sets in scratch arrays
    that a call boundary would copy.
    """
    m = a.size
    degenerate = -np.inf
    for q in range(1 << r):
        seen[q] = False
    sizes[0], bounds[0, 0], seen[0], top = 0, np.inf, True, 1
    while top > 0:
        top -= 1
        e, parent, violation = sizes[top], bounds[top, 0], bounds[top, 1]
        if parent <= best:
            continue
        mask = 0
        for u in range(e):
            idx[u] = sets[top, u]
            mask |= 1 << idx[u]
        # x0 = A_E^T G^-1 d_E, Pi a = a - A_E^T G^-1 A_E a (G = A_E A_E^T)
        for u in range(e):
            for w in range(e):
                t = 0.0
                for j in range(m):
                    t += A[idx[u], j] * A[idx[w], j]
                Gm[u, w] = t
            t = 0.0
            for j in range(m):
                t += A[idx[u], j] * a[j]
            R[u, 0] = d[idx[u]]
            R[u, 1] = t
        ok = _cholesky_solve(Gm, e, R)                      # fails at the added row only (the parent's passed)
        if not ok or e > 0 and not Gm[e - 1, e - 1] >= INDEPENDENT:
            delta = Gm[e - 1, e - 1] if ok else UNMEASURED  # the added row's distance from the others' span
            if violation <= 2.0 * delta + FEASIBLE_TOL:
                degenerate = max(degenerate, parent)
            continue
        x0n = 0.0
        pin = 0.0
        an = 0.0
        for j in range(m):
            t0 = 0.0
            t1 = 0.0
            for u in range(e):
                t0 += A[idx[u], j] * R[u, 0]
                t1 += A[idx[u], j] * R[u, 1]
            x[j] = t0
            x0n += t0 * t0
            pin += (a[j] - t1) ** 2
            an += a[j] * a[j]
        if x0n > 1.0 + FEASIBLE_TOL:                          # the affine set misses the ball
            continue
        pin = np.sqrt(pin)
        if e < m:
            if pin <= 1e-12 * np.sqrt(an):                   # phi constant on the set
                v = b
                if not constant:
                    for j in range(m):
                        v += a[j] * x[j]
                degenerate = max(degenerate, v)
                continue
            rho = np.sqrt(max(1.0 - x0n, 0.0)) / pin
            for j in range(m):
                t1 = 0.0
                for u in range(e):
                    t1 += A[idx[u], j] * R[u, 1]
                x[j] += rho * (a[j] - t1)
        v = b
        if not constant:
            for j in range(m):
                v += a[j] * x[j]
        if v <= best:
            continue
        held = True                                          # the set's own rows, to round-off
        for u in range(e):
            t = -d[idx[u]]
            for j in range(m):
                t += A[idx[u], j] * x[j]
            held &= abs(t) <= FEASIBLE_TOL
        if not held:
            degenerate = max(degenerate, parent)
            continue
        feasible = True
        for q in range(r):
            if mask >> q & 1:
                continue
            twin = False                                     # the other side of a row in E
            for u in range(e):
                twin |= rows[idx[u]] == rows[q]
            t = -d[q]
            for j in range(m):
                t += A[q, j] * x[j]
            if t > FEASIBLE_TOL:
                feasible = False
                child = mask | (1 << q)
                if e < m and not twin and not seen[child]:
                    seen[child] = True
                    for u in range(e):
                        sets[top, u] = idx[u]
                    sets[top, e] = q
                    sizes[top], bounds[top, 0], bounds[top, 1] = e + 1, v, t
                    top += 1
        if feasible:
            best = v
            for j in range(m):
                xbest[j] = x[j]
    return best, degenerate
