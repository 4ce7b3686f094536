"""The exact solve of one state pattern of a cone program (compiled; see :mod:`._kernel`).

A pattern sorts the rows (in the scaled variables ``x`` of :mod:`._kernel`): fixed ``B`` (box rows
at a bound), free ``F`` (box rows inside their bounds, the rows of sticking balls: ``w_F = 0``) and
sliding ``S`` (the rows of sliding balls: ``w_k = -nu_k x_k``, ``||x_k|| = 1``, ``nu_k > 0``).
Eliminating ``x_F`` leaves, on the sliding rows,

    (T + N(nu)) x_S = b~,   T = D_SS - D_SF D_FF^+ D_FS,   N = blockdiag(nu_k I),

and one equation ``||x_k|| = 1`` per sliding ball: a small nonlinear system in ``nu``, solved by
Newton's method on ``psi_k(nu) = 1 - 1 / ||x_k(nu)||`` (nearly linear in ``nu``: the secular equation
of trust-region methods, Moré and Sorensen) to round-off. ``T + N`` is positive definite for
``nu > 0`` whatever the rank of ``D``; ``D_FF`` may be singular (dependent rows: ``lam`` is not
unique there) and is applied through its pseudo-inverse (:mod:`._linalg`): the free rows get the
solution of least Jacobi norm (:mod:`._null` then looks for a point of the same affine set that
keeps the sticking balls and free rows in their sets, where that one does not). The factors of ``D_FF``,
``D_FF^+ D_FS`` and ``T`` depend on the matrix and the pattern only, and are kept in a table of
``SLOTS`` entries keyed by the pattern, so the problems of a batch that share ``D`` and a pattern
factor nothing.
"""

import numpy as np

from .._jit import njit
from ._linalg import apply_pinv, backward, chol, factor_free, forward, null_part

OK, INCONSISTENT, WANTS_STICK, NEWTON_FAILED, SINGULAR, NOT_PSD = range(6)
SLOTS = 64  #: patterns whose factors are kept per matrix
NEWTON_TOL = 1e-14  #: | ||x_k|| - 1 | at which a sliding ball's Newton iteration stops
MAX_NEWTON = 50  #: Newton iterations per pattern
CONSISTENT_TOL = 1e-10  #: null-space part of the free rows' right-hand side, relative to their terms
NU_FLOOR = 1e-13  #: nu_k below this times the ball's curvature counts as 0 (the ball sticks)


@njit()
def slot_of(fmask, smask, tag_f, tag_s, cached):
    """The table slot of the pattern ``(fmask, smask)`` and whether it holds its factors."""
    if not cached:
        return 0, False
    slot = (fmask ^ (smask << 1) ^ (fmask >> 6) ^ (smask >> 5)) % SLOTS   # (masks below 2^60)
    return slot, tag_f[slot] == fmask and tag_s[slot] == smask


@njit()
def build_entry(Dp, jw, F, mF, S, p, A, V, ivals, K, T, u, t):
    """Factors of a pattern: ``D_FF`` (:func:`._linalg.factor_free` into ``V``, ``ivals``),
    ``K = D_FF^+ D_FS`` (mF, p) and ``T = D_SS - D_SF K`` (p, p). Returns ``(kind, condition, ok)``."""
    kind, cond, ok = factor_free(Dp, jw, F, mF, A, V, ivals, u)
    if not ok:
        return kind, cond, ok
    for b in range(p):
        for a in range(mF):
            u[a] = Dp[F[a], S[b]]
        apply_pinv(kind, V, ivals, jw, F, mF, u, t)
        for a in range(mF):
            K[a, b] = u[a]
    for a in range(p):
        for b in range(a, p):
            s = Dp[S[a], S[b]]
            for f in range(mF):
                s -= Dp[S[a], F[f]] * K[f, b]
            T[a, b] = s
    for a in range(p):
        for b in range(a):
            T[a, b] = T[b, a]
    return kind, cond, ok


@njit()
def slide_newton(T, p, bt, sb_ptr, ms, curv, nu, y, H, L, Z, G, Lg, g):
    """Newton's method on ``psi(nu) = 0`` for the sliding balls (module docstring): ``nu`` (ms,)
    the start and the answer, ``y`` (p,) the sliding rows' ``x``, normalized onto the spheres.
    ``curv`` (ms,) the balls' curvatures (their largest diagonal entry of ``D``).
    Returns ``(code, ball, iterations, pivot growth)``: ``WANTS_STICK`` names a ball whose ``nu``
    falls to 0 (or whose ``x`` vanishes), ``SINGULAR`` a ``T + N`` that is not positive definite."""
    prev = np.inf
    for it in range(MAX_NEWTON):
        for a in range(p):
            for b in range(p):
                H[a, b] = T[a, b]
        for k in range(ms):
            for a in range(sb_ptr[k], sb_ptr[k + 1]):
                H[a, a] += nu[k]
        if not chol(H, p, L):
            return SINGULAR, -1, it, np.inf
        for a in range(p):
            y[a] = bt[a]
        forward(L, p, y, 0)
        backward(L, p, y)
        err = 0.0
        for k in range(ms):
            s = 0.0
            for a in range(sb_ptr[k], sb_ptr[k + 1]):
                s += y[a] * y[a]
            nrm = np.sqrt(s)
            if nrm == 0.0:
                return WANTS_STICK, k, it, np.inf
            g[k] = nrm
            err = max(err, abs(nrm - 1.0))
        if err <= NEWTON_TOL or (err <= 1e-10 and err > 0.5 * prev):  # converged, or at round-off
            growth = 1.0
            for a in range(p):
                growth = max(growth, H[a, a] / (L[a, a] * L[a, a]))
            for k in range(ms):
                for a in range(sb_ptr[k], sb_ptr[k + 1]):
                    y[a] /= g[k]
            return OK, -1, it + 1, growth
        prev = err
        for k in range(ms):  # Z = L^-1 [y_k on the rows of ball k], G = Z^T Z
            for a in range(p):
                Z[a, k] = y[a] if sb_ptr[k] <= a < sb_ptr[k + 1] else 0.0
            _forward_col(L, p, Z, k, sb_ptr[k])
        for k in range(ms):
            for j in range(k + 1):
                s = 0.0
                for a in range(max(sb_ptr[k], sb_ptr[j]), p):
                    s += Z[a, k] * Z[a, j]
                G[k, j] = s
                G[j, k] = s
        if not chol(G, ms, Lg):
            return SINGULAR, -1, it, np.inf
        for k in range(ms):  # psi-Newton: G d = ||y_k||^2 (||y_k|| - 1)
            Z[k, 0] = g[k] * g[k] * (g[k] - 1.0)
        _solve_col(Lg, ms, Z, 0)
        for k in range(ms):
            new = nu[k] + Z[k, 0]
            if new < nu[k] / 16.0:
                new = nu[k] / 16.0
                if new < NU_FLOOR * curv[k] and g[k] < 1.0:
                    return WANTS_STICK, k, it + 1, np.inf
            nu[k] = new
    return NEWTON_FAILED, -1, MAX_NEWTON, np.inf


@njit()
def _forward_col(L, m, Z, col, first):
    for i in range(first, m):
        t = Z[i, col]
        for q in range(first, i):
            t -= L[i, q] * Z[q, col]
        Z[i, col] = t / L[i, i]


@njit()
def _solve_col(L, m, Z, col):
    """``Z[:m, col] <- (L L^T)^-1 Z[:m, col]``."""
    for i in range(m):
        t = Z[i, col]
        for q in range(i):
            t -= L[i, q] * Z[q, col]
        Z[i, col] = t / L[i, i]
    for i in range(m - 1, -1, -1):
        t = Z[i, col]
        for q in range(i + 1, m):
            t -= L[q, i] * Z[q, col]
        Z[i, col] = t / L[i, i]


@njit()
def pattern_solve(Dp, jw, F, mF, S, p, sb_ptr, ms, curv, kind, V, ivals, K, T, r, tr, nu, x,
                  u, t, bt, y, H, L, Z, G, Lg, g):
    """Solve one pattern (module docstring). ``r`` (n,): ``-(c + D_:B x_B)`` at every row, ``tr``
    its terms ``|c| + |D_:B| |x_B|``; ``nu`` (ms,) the sliding balls' start and answer; ``x`` gets
    the free rows (of least Jacobi norm) and the sliding rows.
    Returns ``(code, ball, iterations, pivot growth)`` as :func:`slide_newton`."""
    for a in range(mF):
        u[a] = r[F[a]]
        t[a] = tr[F[a]]
    if null_part(kind, V, ivals, jw, F, mF, u, t) > CONSISTENT_TOL:
        return INCONSISTENT, -1, 0, np.inf
    code, ball, iters, growth = OK, -1, 0, 1.0
    if p > 0:  # b~ = r_S - D_SF D_FF^+ r_F: the sliding rows' x is unique, whatever the reference
        for b in range(p):
            s = r[S[b]]
            for a in range(mF):
                s -= K[a, b] * u[a]
            bt[b] = s
        code, ball, iters, growth = slide_newton(T, p, bt, sb_ptr, ms, curv, nu, y, H, L, Z, G, Lg, g)
        if code != OK:
            return code, ball, iters, growth
        for b in range(p):
            x[S[b]] = y[b]
            for a in range(mF):
                u[a] -= Dp[F[a], S[b]] * y[b]
    apply_pinv(kind, V, ivals, jw, F, mF, u, t)
    for a in range(mF):
        x[F[a]] = u[a]
    return code, ball, iters, growth
