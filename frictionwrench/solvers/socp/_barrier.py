"""The globally convergent path of the cone-program kernel: a barrier (interior-point) method
(compiled; see :mod:`._kernel`).

``minimize t q(x) - sum log(slacks)`` for growing ``t`` (Boyd and Vandenberghe, ch. 11): the slacks of
the finite bounds of the box rows, ``x_i - lo_i`` and ``hi_i - x_i``, and of the unit balls,
``1 - ||x_k||^2``; each centering by Newton's method with a line search that keeps the slacks
positive, ``t`` multiplied by ``T_FACTOR`` until the duality gap ``m / t`` (``m`` slacks) falls below
``GAP_TOL`` times the objective's terms. Whatever the rank of ``D`` the barrier makes every Newton
system positive definite on the rows it bounds (rows without bounds get a relative ``1e-12``),
and the central point it ends at lies in the relative interior of the optimal set: where ``lam`` is
not unique (dependent rows, balls sticking on their boundary) it keeps every ball and bound strictly
satisfied, so the exact solve of its pattern that follows (its free rows changing least from it,
:mod:`._balls`) stays in the sets. The multipliers are ``nu_k = 2 / (t (1 - ||x_k||^2))`` and
``1 / (t s_i)``.
"""

import numpy as np

from ._linalg import backward, chol, forward, kernel

T_FACTOR = 50.0  #: the growth of t per centering
GAP_TOL = 1e-13  #: duality gap, relative to the objective's terms, at which the method stops
GAP_OK = 1e-8  #: the same below which a Newton system that fails to factor ends the method (its answer is kept)
MAX_CENTER = 60  #: Newton steps per centering
MAX_OUTER = 40
BARRIER_OK, BARRIER_FAILED = 0, 1


@kernel()
def _phi(x, U, nU, lo, hi, nb, bst, brow, t, Dp, cp, fixed, xf):
    """``t q(x) - sum log(slacks)`` (inf outside the domain), with the fixed rows' ``x`` in ``xf``."""
    n = Dp.shape[0]
    val = 0.0
    for a in range(nU):
        i = U[a]
        if lo[a] > -np.inf:
            s = x[a] - lo[a]
            if not s > 0.0:
                return np.inf
            val -= np.log(s)
        if hi[a] < np.inf:
            s = hi[a] - x[a]
            if not s > 0.0:
                return np.inf
            val -= np.log(s)
    for k in range(nb):
        s = 1.0
        for q in range(bst[k], bst[k + 1]):
            s -= x[_at(U, nU, brow[q])] ** 2
        if not s > 0.0:
            return np.inf
        val -= np.log(s)
    q = 0.0
    for a in range(nU):
        i = U[a]
        wi = cp[i]
        for j in range(n):
            if fixed[j]:
                wi += Dp[i, j] * xf[j]
        for b in range(nU):
            wi += 0.5 * Dp[i, U[b]] * x[b]
        q += wi * x[a]
    return t * q + val


@kernel()
def _at(U, nU, row):
    """The position of ``row`` among U (U is increasing)."""
    lo_, hi_ = 0, nU - 1
    while lo_ < hi_:
        mid = (lo_ + hi_) // 2
        if U[mid] < row:
            lo_ = mid + 1
        else:
            hi_ = mid
    return lo_


@kernel()
def barrier_solve(Dp, cp, lo_s, hi_s, fixed, jw, inball, nb, bst, brow, xf, U, H, L, xu, g, dx, xt, lo, hi, nu, dlo,
                  dhi):
    """Solve the program (module docstring) in the rows that are not fixed; ``xf`` holds the fixed rows'
    values and gets the answer in the others. ``nu`` (nb,), ``dlo``, ``dhi`` (n,) get the multipliers.
    Returns ``(code, Newton steps)``. (One long function: the start, the centerings and the end share
    their locals.)"""
    n = Dp.shape[0]
    nU, m = 0, nb
    for i in range(n):
        if not fixed[i]:
            U[nU] = i
            nU += 1
    for a in range(nU):  # a start strictly inside: rows off their bounds by their scale, balls at 0
        i = U[a]
        lo[a], hi[a] = lo_s[i], hi_s[i]
        scale = abs(cp[i])
        for j in range(n):
            if fixed[j]:
                scale += abs(Dp[i, j] * xf[j])
        scale = max(scale / jw[i], 1e-300)
        if lo[a] > -np.inf and hi[a] < np.inf:
            xu[a] = 0.5 * (lo[a] + hi[a])
        elif lo[a] > -np.inf:
            xu[a] = lo[a] + max(scale, abs(lo[a]))
        elif hi[a] < np.inf:
            xu[a] = hi[a] - max(scale, abs(hi[a]))
        else:
            xu[a] = 0.0
        m += (lo[a] > -np.inf) + (hi[a] < np.inf)
    for k in range(nb):
        for q in range(bst[k], bst[k + 1]):
            xu[_at(U, nU, brow[q])] = 0.0
    gq, gb = 0.0, 0.0  # t0 balances the objective's gradient against the barrier's
    _gradients(xu, U, nU, lo, hi, nb, bst, brow, 1.0, Dp, cp, fixed, xf, g, H, True, jw, inball)
    for a in range(nU):
        gb += g[a] * g[a]
    _gradients(xu, U, nU, lo, hi, nb, bst, brow, 1.0, Dp, cp, fixed, xf, g, H, False, jw, inball)
    for a in range(nU):
        gq += g[a] * g[a]
    t = np.sqrt(gb / gq) if gq > 0.0 and gb > 0.0 else 1.0
    steps = 0
    for outer in range(MAX_OUTER):
        for it in range(MAX_CENTER):
            steps += 1
            _gradients(xu, U, nU, lo, hi, nb, bst, brow, t, Dp, cp, fixed, xf, g, H, False, jw, inball)
            if not chol(H, nU, L):
                if outer > 0 and m / (t / T_FACTOR) <= GAP_OK * max(_qscale(Dp, cp, U, nU, xu), 1e-300):
                    t /= T_FACTOR  # (the previous centering's point, in xu)
                    return _finish(Dp, U, nU, xu, lo, hi, nb, bst, brow, t, xf, nu, dlo, dhi), steps
                return BARRIER_FAILED, steps
            dec = 0.0
            for a in range(nU):
                dx[a] = -g[a]
            forward(L, nU, dx, 0)
            backward(L, nU, dx)
            for a in range(nU):
                dec -= g[a] * dx[a]
            if dec <= 1e-20 * m or (dec <= 1e-6 and outer < MAX_OUTER - 1):
                break
            f0 = _phi(xu, U, nU, lo, hi, nb, bst, brow, t, Dp, cp, fixed, xf)
            step = 1.0
            for ls in range(60):
                for a in range(nU):
                    xt[a] = xu[a] + step * dx[a]
                f1 = _phi(xt, U, nU, lo, hi, nb, bst, brow, t, Dp, cp, fixed, xf)
                if f1 <= f0 - 0.25 * step * dec or (f1 < np.inf and abs(f1 - f0) <= 1e-15 * abs(f0)):
                    break
                step *= 0.5
            for a in range(nU):
                xu[a] = xt[a]
        if m / t <= GAP_TOL * max(_qscale(Dp, cp, U, nU, xu), 1e-300) or m == 0:
            break
        t *= T_FACTOR
    return _finish(Dp, U, nU, xu, lo, hi, nb, bst, brow, t, xf, nu, dlo, dhi), steps


@kernel()
def _qscale(Dp, cp, U, nU, xu):
    """The size of the objective's terms ``sum |c_i x_i| + sum |D_ij x_i x_j|`` (the free rows)."""
    qscale = 0.0
    for a in range(nU):
        i = U[a]
        s = abs(cp[i] * xu[a])
        for b in range(nU):
            s += abs(Dp[i, U[b]] * xu[a] * xu[b])
        qscale += s
    return qscale


@kernel()
def _finish(Dp, U, nU, xu, lo, hi, nb, bst, brow, t, xf, nu, dlo, dhi):
    """The answer into ``xf`` and the multipliers of the central point at ``t``; returns BARRIER_OK."""
    for a in range(nU):
        i = U[a]
        xf[i] = xu[a]
        dlo[i] = 1.0 / (t * (xu[a] - lo[a])) if lo[a] > -np.inf else 0.0
        dhi[i] = 1.0 / (t * (hi[a] - xu[a])) if hi[a] < np.inf else 0.0
    for k in range(nb):
        s = 1.0
        for q in range(bst[k], bst[k + 1]):
            s -= xf[brow[q]] ** 2
        nu[k] = 2.0 / (t * s)
    return BARRIER_OK


@kernel()
def _gradients(x, U, nU, lo, hi, nb, bst, brow, t, Dp, cp, fixed, xf, g, H, barrier_only, jw, inball):
    """The gradient ``g`` and Hessian ``H`` of ``t q - sum log(slacks)`` at ``x`` (only the barrier's
    gradient with ``barrier_only``)."""
    n = Dp.shape[0]
    for a in range(nU):
        i = U[a]
        s = 0.0 if barrier_only else cp[i]
        if not barrier_only:
            for j in range(n):
                if fixed[j]:
                    s += Dp[i, j] * xf[j]
            for b in range(nU):
                s += Dp[i, U[b]] * x[b]
        g[a] = t * s
        for b in range(nU):
            H[a, b] = t * Dp[i, U[b]]
        bounded = False
        if lo[a] > -np.inf:
            sl = x[a] - lo[a]
            g[a] -= 1.0 / sl
            H[a, a] += 1.0 / (sl * sl)
            bounded = True
        if hi[a] < np.inf:
            sl = hi[a] - x[a]
            g[a] += 1.0 / sl
            H[a, a] += 1.0 / (sl * sl)
            bounded = True
        if not bounded and inball[i] < 0:
            H[a, a] += 1e-12 * t * jw[i]
    for k in range(nb):
        s = 1.0
        for q in range(bst[k], bst[k + 1]):
            s -= x[_at(U, nU, brow[q])] ** 2
        for q in range(bst[k], bst[k + 1]):
            a = _at(U, nU, brow[q])
            g[a] += 2.0 * x[a] / s
            for q2 in range(bst[k], bst[k + 1]):
                b = _at(U, nU, brow[q2])
                H[a, b] += 4.0 * x[a] * x[b] / (s * s) + (2.0 / s if a == b else 0.0)
