"""Exact scenario 2 ``Omega_max`` when the object's wrench has rank one (the paper's case).

With one frictionless object contact, ``G lambda + f_obj = g (v^T lambda + s)`` for a unit
3-vector ``g``, so ``Omega = c phi^2`` (eq. 33) with ``c = g^T I_obj^-1 g`` and
``phi(x) = v^T lambda(x) + s`` piecewise affine in the ball coordinates ``x``:
``Omega_max = c max(max phi, max -phi)^2`` over the unit ball. A linear function's maximum
over a pattern's region (a polyhedron) within the ball lies at one of finitely many candidates
(:mod:`._patterns`), so enumerating the contact patterns gives the maximum itself, not a bound.

The answer is checked as in the branch and bound: the value is the metric of the box LCP solved
at the maximizer; the upper bound is the largest candidate (times ``1 + BOUND_SAFETY``);
configurations where they differ by more than ``rtol`` (round-off in a degenerate pattern) are
left to the branch and bound of :mod:`.piecewise`, which the caller runs on them.
"""

import numpy as np

from ..solvers.kernels import call_range
from ._patterns import max_linear

#: the enumeration is used up to this many LCP rows (3^n patterns: 729 at n = 6, a 5-joint snake)
MAX_ROWS = 6
#: configurations per block of a compiled call on threads
BLOCK = 64
#: relative size of the second singular value of ``G`` below which it counts as rank one
RANK_TOL = 1e-12


def _work(n):
    """Work of one configuration in the units of the solvers' interpreted budget
    (:mod:`frictionwrench.solvers.kernels`): one unit per pattern bound and squared row
    (``benchmarks/results/kernel_paths.md`` gives the time of a unit)."""
    return 3 ** n * (n + 2) ** 2 // 3


def rank_one(G, f_obj):
    """``(ok, g, v, s)``: per configuration whether ``G lambda + f_obj = g (v^T lambda + s)``;
    ``g`` (K, 3) unit vectors, ``v`` (K, n) with its largest entry (in magnitude) positive, ``s`` (K,)."""
    U, S, Vt = np.linalg.svd(G)
    g, v = U[:, :, 0], S[:, :1] * Vt[:, 0, :]
    flip = np.where(np.take_along_axis(v, np.argmax(np.abs(v), axis=1)[:, None], axis=1) < 0, -1.0, 1.0)
    g, v = g * flip, v * flip                                # the sign LAPACK picks: largest |v_i| positive
    s = g @ f_obj
    rest = np.linalg.norm(f_obj[None, :] - s[:, None] * g, axis=1)
    second = S[:, 1] if S.shape[1] > 1 else np.zeros(len(S))
    ok = (S[:, 0] > 0) & (second <= RANK_TOL * S[:, 0]) & (rest <= RANK_TOL * max(np.linalg.norm(f_obj), 1e-300))
    return ok, g, v, s


def _signs(v, lo, s):
    """Which of ``max phi`` and ``max -phi`` are needed: ``phi >= 0`` (or ``<= 0``) everywhere
    when ``v`` has one sign on rows with ``lo >= 0`` and no others, and ``s`` that sign too."""
    used = v != 0
    nonneg = np.all(~used | ((v > 0) & (lo >= 0)), axis=1) & (s >= 0)
    nonpos = np.all(~used | ((v < 0) & (lo >= 0)), axis=1) & (s <= 0)
    return ~nonpos, ~nonneg


def exact_omega(prob, rtol, safety):
    """``Omega_max`` of the rank-one configurations of ``prob`` (a :class:`.piecewise._Problem`).

    Returns ``done`` (K,) bool and, for those configurations, the value, its ``x`` and the upper
    bound (arrays of length ``done.sum()``); the others need the branch and bound.
    """
    K, n, m = prob.CT.shape
    done = np.zeros(K, dtype=bool)
    if n > MAX_ROWS:
        return done, np.empty(0), np.empty((0, m)), np.empty(0)
    ok, g, v, s = rank_one(prob.G, prob.f_obj)
    k = np.flatnonzero(ok)
    best, best_up = np.full(k.size, -np.inf), np.full(k.size, -np.inf)
    best_x = np.zeros((k.size, m))
    for sign, need in zip((1.0, -1.0), _signs(v[k], prob.lo[k], s[k])):
        j = np.flatnonzero(need)
        if j.size == 0:
            continue
        kj = k[j]
        value, upper, x = np.full(j.size, -np.inf), np.empty(j.size), np.zeros((j.size, m))
        # interpreted while small (a first maxima call compiles nothing), like the solvers' kernels
        call_range(max_linear, j.size * _work(n), j.size, (prob.D[kj], np.ascontiguousarray(prob.CT[kj]),
                   prob.c_ext[kj], prob.lo[kj], prob.hi[kj], sign * v[kj], sign * s[kj]), (value, upper, x),
                   chunk=BLOCK, parallel_min=BLOCK + 1, own_budget=True)
        gain = value > best[j]
        best[j[gain]], best_x[j[gain]] = value[gain], x[gain]
        best_up[j] = np.maximum(best_up[j], upper)
    found = np.isfinite(best)
    c = np.einsum("ka,ab,kb->k", g[k], prob.Ioi, g[k])
    f = np.full(k.size, -np.inf)
    if found.any():
        f[found] = prob.evaluate(1, k[found], best_x[found])[0]
    up = c * np.maximum(best_up, 0.0) ** 2 * (1 + safety)
    good = found & np.isfinite(up) & (up <= f * (1 + rtol) * (1 + 2 * safety) + 1e-300)
    done[k[good]] = True
    return done, f[good], best_x[good], np.maximum(up[good], f[good])
