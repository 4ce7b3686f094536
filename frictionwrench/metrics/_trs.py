"""Compiled secular-equation kernels of the trust-region problems of :mod:`.piecewise`.

In the eigenbasis of a symmetric matrix with eigenvalues ``e`` (ascending) and a linear
term with coordinates ``b``, both kernels bisect ``sum_i b_i^2 / (nu - e_i)^2 = r^2``
for ``nu`` above ``e_max`` and return values at the upper bracket, where the norm is
at most ``r`` (so the bound of :func:`dual_bound` is valid at every iteration).
"""

import numpy as np
from ..solvers.jit import njit


@njit()
def _norm2(e, b, nu):
    s = 0.0
    for i in range(e.size):
        if b[i] != 0.0:
            s += (b[i] / (nu - e[i])) ** 2
    return s


def _example():
    """Tiny arguments of the two kernels below, with the types of the real calls (:func:`..solvers.jit.ahead`)."""
    e, b, r = np.zeros((1, 2)), np.ones((1, 2)), np.ones(1)
    return (e, b, r, 30), (e, b, r, np.zeros(1), 30)


@njit(example=lambda: _example()[0])
def sphere_multiplier(e, b, rho, iterations):
    """``nu >= e_max`` with ``|b / (nu - e)| = rho`` (upper bracket), per row: the multiplier of
    ``max x^T H x + 2 h^T x`` on ``|x| = rho`` (N,)."""
    N, m = e.shape
    out = np.empty(N)
    for n in range(N):
        emax = e[n, m - 1]
        bn = np.sqrt(np.sum(b[n] ** 2))
        lo = emax
        hi = emax + bn / max(rho[n], 1e-300) + 1e-300
        for _ in range(iterations):
            nu = 0.5 * (lo + hi)
            if nu <= lo or nu >= hi:
                break
            if _norm2(e[n], b[n], nu) > rho[n] ** 2:
                lo = nu
            else:
                hi = nu
        out[n] = hi
    return out


@njit(example=lambda: _example()[1])
def dual_bound(e, g, r, c0, iterations):
    """Upper bound of ``max_{|y| <= r} y^T M y + 2 g^T y + c0`` (``M`` with eigenvalues ``e``, ``g``
    in its eigenbasis): ``c0 + sum g_i^2 / (nu - e_i) + nu r^2`` at ``nu >= 0`` above ``e_max``
    near the minimizing root, and at ``nu = 0`` when ``M`` is negative definite (N,)."""
    N, m = e.shape
    out = np.empty(N)
    for n in range(N):
        emax = e[n, m - 1]
        gn = np.sqrt(np.sum(g[n] ** 2))
        lo = max(emax, 0.0)
        hi = lo + gn / max(r[n], 1e-300) + 1e-12 * (1.0 + abs(lo))
        for _ in range(iterations):
            nu = 0.5 * (lo + hi)
            if nu <= lo or nu >= hi:
                break
            if _norm2(e[n], g[n], nu) > r[n] ** 2:
                lo = nu
            else:
                hi = nu
        val = c0[n] + hi * r[n] ** 2
        for i in range(m):
            if g[n, i] != 0.0:
                val += g[n, i] ** 2 / (hi - e[n, i])
        if emax < 0.0:
            at0 = c0[n]
            for i in range(m):
                at0 += g[n, i] ** 2 / (-e[n, i])
            val = min(val, at0)
        out[n] = val
    return out
