"""Newton's method on the optimality conditions of one identified pattern, from an approximate answer.

The ``exact`` kernel's last resort (its barrier method) ends near the solution but not always at
it, typically where ``D`` is singular (more ground rows than the snake has degrees of freedom).
From such an answer the pattern is read off the natural map (box rows at ``lo``, at ``hi`` or free;
balls sticking or sliding), and its conditions

* free box rows ``w_i = 0``, rows at a bound ``lam_i = bound``;
* sticking balls ``w_R = 0``; sliding balls ``s_r^2 w_r + nu lam_r = 0`` (``r`` in ``R``) and
  ``sum (lam_r / s_r)^2 = 1``, ``nu >= 0``,

``w = D lam + c``, are solved by Gauss-Newton steps with least-squares solves (a singular ``D``
leaves ``lam`` free along its null space: the smallest step is taken, ``w`` is unique). The answer is
returned whatever it is: the caller's residual check decides whether it is accepted.
"""

import numpy as np


#: the distances (relative) within which a row counts as on its bound and a ball on its sphere, tried in turn
NEAR = (0.0, 1e-6, 1e-4, 1e-2)


def polish(D, c, lo, hi, scale, balls, lam, near=0.0, iterations=20):
    """``(lam, nu)``: an improved ``lam`` (n,) of one problem and each ball's multiplier (0 where it
    sticks), from the arguments of one problem of a :class:`._layout.Layout` (``scale`` the semi-axis
    of each row of a ball, 0 elsewhere; ``balls`` the row arrays of the balls); None where the start
    or the answer is not finite. ``near``: the rows and balls within this relative distance of their
    bound or sphere are taken on it (a sliding ball may then have ``nu = 0``: the degenerate answers on the
    boundary with zero acceleration, where the natural map of an approximate answer is ambiguous)."""
    if not np.all(np.isfinite(lam)):
        return None
    n = c.size
    at_lo, at_hi, sliding, nu = _pattern(D, c, lo, hi, scale, balls, lam, near)
    box = scale == 0
    free = box & ~at_lo & ~at_hi
    stick = [R for R in balls if not any(R is S for S in sliding)]
    bound = np.where(at_lo, lo, np.where(at_hi, hi, 0.0))
    for _ in range(iterations):
        F, J = _equations(D, c, scale, lam, nu, free, at_lo | at_hi, bound, stick, sliding)
        # each equation against its own terms, so that rows of every unit weigh alike
        size = np.abs(J) @ np.abs(np.concatenate([lam, nu])) + np.abs(F) + np.finfo(float).tiny
        delta = np.linalg.lstsq(J / size[:, None], -F / size, rcond=None)[0]
        lam, nu = lam + delta[:n], nu + delta[n:]
        if np.max(np.abs(delta[:n]), initial=0.0) <= 1e-15 * np.max(np.abs(lam), initial=1e-300):
            break
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(nu))):
        return None
    out = np.zeros(len(balls))
    for j, R in enumerate(sliding):
        out[next(b for b, S in enumerate(balls) if S is R)] = nu[j]
    return np.where(box, np.clip(lam, lo, hi), lam), out


def _pattern(D, c, lo, hi, scale, balls, lam, near):
    """The pattern ``lam`` points to: the box rows at their lower and upper bounds (bool (n,)), the
    sliding balls (their row arrays) and a first estimate of their multipliers."""
    d = np.maximum(np.diagonal(D), np.finfo(float).tiny)
    w = D @ lam + c
    box = scale == 0
    y = lam - w / d
    size = np.max(np.abs(lam), initial=0.0)
    at_lo = box & ((y <= lo) | (lam - lo <= near * size))
    at_hi = box & ((y >= hi) | (hi - lam <= near * size)) & ~at_lo
    sliding = []
    for R in balls:
        s = scale[R]
        x, step = lam[R] / s, s * w[R] / np.max(s ** 2 * d[R])
        if np.linalg.norm(x - step) > 1 or (near > 0 and np.linalg.norm(x) >= 1 - near):
            sliding.append(R)
    nu = np.array([max(0.0, -float(np.mean(scale[R] ** 2 * w[R] / np.where(lam[R] != 0, lam[R], np.inf))))
                   for R in sliding])
    return at_lo, at_hi, sliding, nu


def _equations(D, c, scale, lam, nu, free, fixed, bound, stick, sliding):
    """The pattern's equations ``F = 0`` at ``(lam, nu)`` and their Jacobian ``J``: ``w_i = 0`` on the
    free rows and the sticking balls, ``lam_i = bound_i`` on the fixed rows, and on each sliding ball
    ``s_r^2 w_r + nu lam_r = 0`` with ``sum lam_r^2 / s_r^2 = 1``."""
    n, m = c.size, len(sliding)
    w = D @ lam + c
    F, J = [], []
    for i in np.flatnonzero(free):
        F.append(w[i])
        J.append(np.concatenate([D[i], np.zeros(m)]))
    for i in np.flatnonzero(fixed):
        F.append(lam[i] - bound[i])
        J.append(np.concatenate([np.eye(n)[i], np.zeros(m)]))
    for R in stick:
        for r in R:
            F.append(w[r])
            J.append(np.concatenate([D[r], np.zeros(m)]))
    for j, R in enumerate(sliding):
        s2 = scale[R] ** 2
        for r, sr2 in zip(R, s2):
            e = np.zeros(m)
            e[j] = lam[r]
            row = sr2 * D[r] + nu[j] * np.eye(n)[r]
            F.append(sr2 * w[r] + nu[j] * lam[r])
            J.append(np.concatenate([row, e]))
        g = np.zeros(n)
        g[R] = 2 * lam[R] / s2
        F.append(np.sum(lam[R] ** 2 / s2) - 1)
        J.append(np.concatenate([g, np.zeros(m)]))
    return np.array(F), np.array(J)
