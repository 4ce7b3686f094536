"""The free rows' forces where they are not unique: a feasible point of the affine set of a pattern
(compiled; see :mod:`._balls`).

Where the free block ``D_FF`` of a pattern is singular (dependent rows), its rows' ``x_F`` is known
up to its null space: ``x_F = x0 + N y`` (``x0`` the solution of least Jacobi norm, ``N = J V_0``
the null eigenvectors of the Jacobi-scaled block) all give the same ``w``. When ``x0`` leaves the set
of a sticking ball or the bounds of a free box row, the pattern may still hold at another point of
that affine set: the one of least Jacobi norm,

    minimize 1/2 ||y||^2  s.t.  ||x0_k + N_k y|| <= 1 (sticking balls),  lo_i <= x0_i + N_i y <= hi_i,

a strongly convex program (its Hessian is the identity) solved by Newton's method on its dual,
projected on the multipliers ``>= 0``. Where this set is empty the dual grows without bound and the
pattern fails (a ball must slide or a row leave its bound).
"""

import numpy as np

from ._linalg import backward, chol, forward, gram, kernel
from ._pattern import FREE

NULL_TOL = 1e-13  #: constraint violation (balls: ||x|| - 1, rows: relative) at which the search stops
MAX_NULL = 60
U_MAX = 1e14  #: a multiplier this large (the Hessian being the identity): the set is empty


@kernel()
def _point(q, nk, krow, kptr, kind, x0, Nb, u, H, L, y, g):
    """``y(u)`` (the dual's minimizer) into ``y``, ``H(u) = I + sum nu_k N_k^T N_k`` factored in ``L``."""
    for a in range(q):
        g[a] = 0.0
        for b in range(q):
            H[a, b] = 1.0 if a == b else 0.0
    for k in range(nk):
        if u[k] == 0.0:
            continue
        for p in range(kptr[k], kptr[k + 1]):
            i = krow[p]
            if kind[k] == 0:  # ball: nu (N_i^T N_i), nu N_i^T x0_i
                for a in range(q):
                    g[a] += u[k] * Nb[i, a] * x0[i]
                    for b in range(q):
                        H[a, b] += u[k] * Nb[i, a] * Nb[i, b]
            else:             # box row: -u N_i for its lower bound (kind 1), +u N_i for its upper one
                sgn = -1.0 if kind[k] == 1 else 1.0
                for a in range(q):
                    g[a] += sgn * u[k] * Nb[i, a]
    chol(H, q, L)
    for a in range(q):
        y[a] = -g[a]
    forward(L, q, y, 0)
    backward(L, q, y)


@kernel()
def _values(q, nk, krow, kptr, kind, klo, khi, x0, Nb, y, h, xv):
    """Each constraint's value ``h_k`` at ``y`` (balls ``(||x||^2 - 1) / 2``, rows ``lo - x`` or
    ``x - hi``); ``xv`` the rows' ``x0 + N y``."""
    for k in range(nk):
        s = 0.0
        for p in range(kptr[k], kptr[k + 1]):
            i = krow[p]
            t = x0[i]
            for a in range(q):
                t += Nb[i, a] * y[a]
            xv[p] = t
            s += t * t
        if kind[k] == 0:
            h[k] = 0.5 * (s - 1.0)
        elif kind[k] == 1:
            h[k] = klo[k] - xv[kptr[k]]
        else:
            h[k] = xv[kptr[k]] - khi[k]


@kernel()
def null_search(q, nk, krow, kptr, kind, klo, khi, kscale, x0, Nb, y, u):
    """The program of the module docstring: ``nk`` constraints, constraint ``k`` on the rows
    ``krow[kptr[k]:kptr[k + 1]]`` of ``x0`` and ``Nb`` (m, q), ``kind`` 0 ball, 1 lower bound ``klo``,
    2 upper bound ``khi``, ``kscale`` the size a violation is measured against. Returns True with
    ``y`` where it is solved, False where the set is empty or the search fails; ``u`` the multipliers
    (where the set is empty, growing along a certificate: the constraints that cannot hold together).
    (One long function: the dual Newton step and its projection share their scratch.)"""
    for k in range(nk):
        u[k] = 0.0
    h, xv = np.empty(nk), np.empty(kptr[nk])
    H, L, Lg = np.empty((q, q)), np.empty((q, q)), np.empty((nk, nk))
    g, col, d = np.empty(q), np.empty(q), np.empty(nk)
    Z = np.empty((q, nk))
    free = np.empty(nk, dtype=np.int64)
    for it in range(MAX_NULL):
        _point(q, nk, krow, kptr, kind, x0, Nb, u, H, L, y, g)
        _values(q, nk, krow, kptr, kind, klo, khi, x0, Nb, y, h, xv)
        worst, m = 0.0, 0
        for k in range(nk):
            v = abs(h[k]) if u[k] > 0.0 else max(h[k], 0.0)
            worst = max(worst, v / kscale[k])
            if u[k] > 0.0 or h[k] > NULL_TOL * kscale[k]:
                free[m] = k
                m += 1
        if worst <= NULL_TOL:
            return True
        for c in range(m):  # Z = L^-1 grad h_k, G = Z^T Z: the dual's Hessian is -G
            k = free[c]
            for a in range(q):
                col[a] = 0.0
            for p in range(kptr[k], kptr[k + 1]):
                wgt = xv[p] if kind[k] == 0 else (-1.0 if kind[k] == 1 else 1.0)
                for a in range(q):
                    col[a] += wgt * Nb[krow[p], a]
            forward(L, q, col, 0)
            for a in range(q):
                Z[a, c] = col[a]
        G = np.empty((m, m))
        top = gram(Z, q, m, G)
        for c in range(m):
            G[c, c] += 1e-14 * top + 1e-300
        if not chol(G, m, Lg):
            return False
        for c in range(m):  # psi-Newton on the balls (nearly linear in nu), Newton on the rows
            k = free[c]
            if kind[k] == 0:
                nrm = np.sqrt(2.0 * h[k] + 1.0)
                d[c] = nrm * nrm * (nrm - 1.0)
            else:
                d[c] = h[k]
        forward(Lg, m, d, 0)
        backward(Lg, m, d)
        for c in range(m):
            u[free[c]] = max(0.0, u[free[c]] + d[c])
            if u[free[c]] > U_MAX:
                return False
    return False


@kernel()
def null_fix(x, rs, nu, lo_s, hi_s, jw, nb, bst, brow, F, mF, V, ivals, tr, tol):
    """Where the free rows' least-norm ``x`` leaves a sticking ball (``nu_k = 0``) or a free row's
    bounds, move it within the null space of the free block onto a point that keeps them all
    (module docstring), if there is one. (One long function: it gathers the program of the module
    docstring from the pattern's arrays.)"""
    bad = False
    for a in range(mF):
        i = F[a]
        if rs[i] == FREE:
            slack = tol * (tr[i] / jw[i] + abs(x[i]))
            bad = bad or x[i] < lo_s[i] - slack or x[i] > hi_s[i] + slack
    for k in range(nb):
        if nu[k] == 0.0:
            s = 0.0
            for q in range(bst[k], bst[k + 1]):
                s += x[brow[q]] ** 2
            bad = bad or s > (1.0 + tol) ** 2
    if not bad:
        return
    q = 0
    for e in range(mF):
        if ivals[e] == 0.0:
            q += 1
    Nb = np.empty((mF, q))
    x0 = np.empty(mF)
    at = np.full(x.shape[0], -1, dtype=np.int64)
    for a in range(mF):
        x0[a] = x[F[a]]
        at[F[a]] = a
        c = 0
        for e in range(mF):
            if ivals[e] == 0.0:
                Nb[a, c] = V[a, e] / np.sqrt(jw[F[a]])
                c += 1
    nk = 0
    krow, kptr = np.empty(2 * mF, dtype=np.int64), np.zeros(2 * mF + 1, dtype=np.int64)
    kind, klo, khi, kscale = (np.empty(2 * mF, dtype=np.int64), np.empty(2 * mF), np.empty(2 * mF),
                              np.empty(2 * mF))
    for k in range(nb):
        if nu[k] == 0.0:
            for p in range(bst[k], bst[k + 1]):
                krow[kptr[nk] + p - bst[k]] = at[brow[p]]
            kptr[nk + 1] = kptr[nk] + bst[k + 1] - bst[k]
            kind[nk], kscale[nk] = 0, 1.0
            nk += 1
    for a in range(mF):
        i = F[a]
        for side in (1, 2):
            bound = lo_s[i] if side == 1 else hi_s[i]
            if rs[i] == FREE and np.isfinite(bound):
                krow[kptr[nk]] = a
                kptr[nk + 1] = kptr[nk] + 1
                kind[nk], klo[nk], khi[nk] = side, lo_s[i], hi_s[i]
                kscale[nk] = tr[i] / jw[i] + abs(x[i]) + abs(bound)
                nk += 1
    y, u = np.empty(q), np.empty(nk)
    if q > 0 and nk > 0 and null_search(q, nk, krow, kptr, kind, klo, khi, kscale, x0, Nb, y, u):
        for a in range(mF):
            s = x0[a]
            for c in range(q):
                s += Nb[a, c] * y[c]
            x[F[a]] = s
