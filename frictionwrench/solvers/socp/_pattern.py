"""One state pattern of a cone program: its factors, its table, and Newton's step on its sliding
balls' multipliers (compiled; see :mod:`._kernel`).

A pattern sorts the rows (in the scaled variables ``x`` of :mod:`._kernel`): fixed ``B`` (box rows
at a bound), free ``F`` (box rows inside their bounds, the rows of sticking balls: ``w_F = 0``) and
sliding ``S`` (the rows of sliding balls: ``w_k = -nu_k x_k``). Eliminating ``x_F`` leaves, on the
sliding rows,

    (T + N(nu)) x_S = b~,   T = D_SS - D_SF D_FF^+ D_FS,   N = blockdiag(nu_k I),

positive definite for ``nu > 0`` whatever the rank of ``D``; ``D_FF`` may be singular (dependent rows:
``lam`` is not unique there) and is applied through its pseudo-inverse in the Jacobi metric
(:mod:`._linalg`). The sliding balls' conditions ``||x_k|| = 1`` are a small nonlinear system in
``nu``; :func:`newton_direction` gives Newton's step on ``psi_k(nu) = 1 - 1 / ||x_k(nu)||``, nearly
linear in ``nu`` (the secular equation of trust-region methods, Moré and Sorensen), or on the dual
itself. The factors of ``D_FF``, ``D_FF^+ D_FS`` and ``T`` depend on the matrix and the pattern
only, and are kept in a table of ``SLOTS`` entries keyed by the pattern, so the problems of a batch
that share ``D`` and a pattern factor nothing.
"""

import numpy as np

from ._linalg import apply_pinv, backward, chol, factor_free, forward, gram, kernel

OK, INCONSISTENT, NEWTON_FAILED, NOT_PSD = range(4)
FREE, LO, HI, FIXED, BALL = 0, -1, 1, 2, 3  #: row states: box row inside, at lo, at hi, lo = hi; row of a ball
SLOTS = 64  #: patterns whose factors are kept per matrix
NEWTON_TOL = 1e-14  #: | ||x_k|| - 1 | at which a sliding ball's Newton iteration stops
EPS_REG = 1e-8  #: the weight of the regularized search (Jacobi-relative) where the exact one fails
REG_FIRST = 8  #: problems that start with the regularized search after the exact one failed (singular D)
REG_TOL = 1e-8  #: the violation at which that search stops: it only starts the exact solve
ROUNDOFF_TOL = 1e-10  #: the same where no step improves beyond round-off (an ill-conditioned pattern)
MAX_NEWTON = 50  #: Newton iterations per pattern
UNLOADED = 1e-8  #: ||x_k|| of a sliding ball below which it carries no force: it sticks
NU_ENTER = 1e-6  #: nu_k, relative to the ball's curvature, of a ball that starts sliding where nu_k = 0 is singular
CONSISTENT_TOL = 1e-10  #: null-space part of the free rows' right-hand side, relative to their terms


@kernel()
def slot_of(fmask, smask, tag_f, tag_s, cached):
    """The table slot of the pattern ``(fmask, smask)`` and whether it holds its factors."""
    if not cached:
        return 0, False
    slot = (fmask ^ (smask << 1) ^ (fmask >> 6) ^ (smask >> 5) ^ (smask >> 58)) % SLOTS   # (masks below 2^62)
    return slot, tag_f[slot] == fmask and tag_s[slot] == smask


@kernel()
def build_entry(Dp, jw, F, mF, S, p, eps, A, V, ivals, K, T, u, t):
    """Factors of a pattern of ``D + eps diag(jw)``: ``D_FF`` (:func:`._linalg.factor_free` into ``V``,
    ``ivals``), ``K = D_FF^+ D_FS`` (mF, p) and ``T = D_SS - D_SF K`` (p, p). Returns ``(kind,
    condition, ok)``."""
    kind, cond, ok = factor_free(Dp, jw, F, mF, eps, A, V, ivals, u)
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
        T[a, a] += eps * jw[S[a]]
    for a in range(p):
        for b in range(a):
            T[a, b] = T[b, a]
    return kind, cond, ok


@kernel()
def slide_theta(T, p, bt, sb_ptr, ms, nu, H, L, y, g):
    """The pattern's dual ``theta(nu) = -b~^T y / 2 - sum(nu) / 2`` with ``y = (T + N)^-1 b~`` into ``y``
    and each sliding ball's ``||y_k||`` into ``g``; -inf where ``T + N`` is not positive definite."""
    for a in range(p):
        for b in range(p):
            H[a, b] = T[a, b]
    for k in range(ms):
        for a in range(sb_ptr[k], sb_ptr[k + 1]):
            H[a, a] += nu[k]
    if not chol(H, p, L):
        return -np.inf
    for a in range(p):
        y[a] = bt[a]
    forward(L, p, y, 0)
    backward(L, p, y)
    theta = 0.0
    for a in range(p):
        theta -= 0.5 * bt[a] * y[a]
    for k in range(ms):
        theta -= 0.5 * nu[k]
        s = 0.0
        for a in range(sb_ptr[k], sb_ptr[k + 1]):
            s += y[a] * y[a]
        g[k] = np.sqrt(s)
    return theta


@kernel()
def newton_direction(L, p, y, sb_ptr, ms, g, Z, G, Lg, d, psi):
    """The Newton step on the sliding balls' ``nu`` at the current point (``L`` the factor of
    ``T + N``, ``g`` the norms ``||y_k||``): ``G d = r`` with ``G = Y^T (T + N)^-1 Y`` (``-G`` the
    dual's Hessian), ``r_k = ||y_k||^2 (||y_k|| - 1)`` (``psi``: Newton on ``1 - 1 / ||y_k||``) or
    ``(||y_k||^2 - 1) / 2`` (Newton on the dual). False where ``G`` is singular."""
    m = ms
    for k in range(ms):  # Z = L^-1 [y_k on the rows of ball k], G = Z^T Z
        for a in range(p):
            Z[a, k] = y[a] if sb_ptr[k] <= a < sb_ptr[k + 1] else 0.0
        forward(L, p, Z[:, k], sb_ptr[k])
    gram(Z, p, m, G)
    if not chol(G, m, Lg):
        return False
    for k in range(ms):
        d[k] = g[k] * g[k] * (g[k] - 1.0) if psi else 0.5 * (g[k] * g[k] - 1.0)
    forward(Lg, ms, d, 0)
    backward(Lg, ms, d)
    return True
