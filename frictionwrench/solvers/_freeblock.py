"""The free blocks of the ``exact`` box-LCP kernel (:mod:`._kernel`): their Cholesky factors and
condition bounds, the solves on them, iterative refinement in double-double arithmetic, and the
step on a singular block from the eigendecomposition of its Jacobi-scaled form (the module
docstring of :mod:`._kernel` says when each is used)."""

from pathlib import Path

import numpy as np

from ._codes import NOT_CONVEX, SOLVED, UNBOUNDED
from .jit import njit

PIVOT_TOL = 1e-14  #: Cholesky pivot, relative to its own diagonal, below which a free block is singular
EIG_CUT = 1e-14  #: eigenvalue of the Jacobi-scaled free block, relative to its largest, counted as zero
REFINE_COND = 1e6  #: condition bound above which the solves on a free block are refined
MAX_REFINE = 8  #: most refinement steps per solve
EPS = 2.220446049250313e-16
#: the source file of the codes it returns
SOURCES = (str(Path(__file__).with_name("_codes.py")),)


@njit(inline="always")
def _two_prod(a, b):
    """``a * b`` as ``p + e`` exactly (Dekker's splitting)."""
    p = a * b
    t = 134217729.0 * a
    ah = t - (t - a)
    al = a - ah
    t = 134217729.0 * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(inline="always")
def _two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@njit()
def _residual_dd(Dk, ck, z, free, m, r):
    """``r_a = -(c_i + sum_j D_ij z_j)`` for the rows ``i = free[a]``, summed in double-double."""
    n = z.size
    for a in range(m):
        i = free[a]
        s, comp = -ck[i], 0.0
        for j in range(n):
            p, e = _two_prod(Dk[i, j], z[j])
            s, e2 = _two_sum(s, -p)
            comp += e2 - e
        r[a] = s + comp


@njit(inline="always")
def _chol_solve(L, rd, s, y, m):
    """``y[:m] <- (L_s L_s^T)^-1 y[:m]`` for the Cholesky factor ``L[s]`` with reciprocal diagonal ``rd[s]``
    (slot ``s`` of a factor cache; a single factor is its slot 0 of one)."""
    for i in range(m):
        t = y[i]
        for q in range(i):
            t -= L[s, i, q] * y[q]
        y[i] = t * rd[s, i]
    for i in range(m - 1, -1, -1):
        t = y[i]
        for q in range(i + 1, m):
            t -= L[s, q, i] * y[q]
        y[i] = t * rd[s, i]


@njit()
def _refine_chol(Dk, ck, x, free, m, y, L, rd):
    """Iterative refinement of ``D_FF y = -(c_F + D_FB x_B)`` with the Cholesky factor
    ``L`` (reciprocal diagonal ``rd``); returns the last relative correction in the
    Jacobi-scaled norm (the forward-error estimate), 1 if it diverges."""
    z = x.copy()
    r = np.empty(m)
    prev = np.inf
    for it in range(MAX_REFINE):
        for a in range(m):
            z[free[a]] = y[a]
        _residual_dd(Dk, ck, z, free, m, r)
        _chol_solve(L[None], rd[None], 0, r, m)
        num, den = 0.0, 0.0
        for a in range(m):
            sd = np.sqrt(Dk[free[a], free[a]])
            num = max(num, abs(r[a]) * sd)
            y[a] += r[a]
            den = max(den, abs(y[a]) * sd)
        delta = num / den if den > 0.0 else num
        if delta <= 2.0 * EPS:
            return delta
        if delta > 0.5 * prev:
            return delta if delta < 1.0 else 1.0
        prev = delta
    return prev


@njit()
def _condition_bound(Dk, free, m, L, rd):
    """``m sum_a D_aa (D_FF^-1)_aa`` from the Cholesky factor: an upper bound of the
    condition number of the Jacobi-scaled block, at most ``m^2`` times the true one."""
    u = np.empty(m)
    total = 0.0
    for a in range(m):
        ss = 0.0
        for k in range(a, m):  # u = L^-1 e_a
            t = 1.0 if k == a else 0.0
            for q in range(a, k):
                t -= L[k, q] * u[q]
            u[k] = t * rd[k]
            ss += u[k] * u[k]
        total += Dk[free[a], free[a]] * ss
    return m * total


@njit(depends=SOURCES)
def _singular_step(D, c, x, free, m, y):
    """Step on a singular free set: least-change minimizer, or a descent ray, from the
    eigendecomposition of the Jacobi-scaled block.

    On return ``y[:m]`` holds the target point (or a point along the ray) for the
    free variables. Returns ``(status, forward-error estimate)``: SOLVED, UNBOUNDED
    (``y - x_F`` is a zero-curvature descent ray) or NOT_CONVEX.
    """
    n = D.shape[0]
    M = np.empty((m, m))
    sc = np.empty(m)
    g = np.empty(m)  # the gradient of the Jacobi-scaled subspace objective at x
    gscale = 0.0  # the size of its terms: its round-off scale
    for a in range(m):
        i = free[a]
        if D[i, i] < 0.0:
            return NOT_CONVEX, 1.0
        sc[a] = 1.0 / np.sqrt(D[i, i]) if D[i, i] > 0.0 else 1.0
    for a in range(m):
        i = free[a]
        t = c[i]
        s = abs(c[i])
        for j in range(n):
            t += D[i, j] * x[j]
            s += abs(D[i, j] * x[j])
        g[a] = sc[a] * t
        gscale = max(gscale, sc[a] * s)
        for b in range(m):
            M[a, b] = sc[a] * D[i, free[b]] * sc[b]
    evals, evecs = np.linalg.eigh(M)
    top = max(evals[m - 1], 0.0)
    if evals[0] < -1e-11 * top or (top == 0.0 and evals[0] < 0.0):
        return NOT_CONVEX, 1.0
    cut = EIG_CUT * top  # eigenvalues at round-off level count as zero
    low = np.inf
    step = np.zeros(m)
    null_part = np.zeros(m)
    for k in range(m):
        proj = 0.0
        for a in range(m):
            proj += evecs[a, k] * g[a]
        if evals[k] > cut:
            low = min(low, evals[k])
            for a in range(m):
                step[a] -= evecs[a, k] * proj / evals[k]
        else:
            for a in range(m):
                null_part[a] -= evecs[a, k] * proj
    nn = 0.0
    for a in range(m):
        nn = max(nn, abs(null_part[a]))
    if nn > 1e-10 * gscale and nn > 0.0:  # a null-space gradient above round-off: a descent ray
        for a in range(m):  # without the eigenvectors' round-off, which would meet far bounds
            y[a] = x[free[a]] + sc[a] * (null_part[a] if abs(null_part[a]) > 1e-10 * nn else 0.0)
        return UNBOUNDED, 0.0
    for a in range(m):
        y[a] = x[free[a]] + sc[a] * step[a]
    kappa = top / low if low < np.inf else 1.0
    if kappa <= REFINE_COND:
        return SOLVED, kappa * EPS
    return SOLVED, _refine_eig(D, c, x, free, m, y, sc, evals, evecs, cut, step)


@njit(inline="always")
def _factor_free(Dk, free, m, L, rd, flag, kappa, slot):
    """Cholesky factor ``L`` (reciprocal diagonal ``rd``) of the block of ``Dk`` on the rows
    ``free[:m]``; ``flag[slot]`` becomes 1, or 2 if a pivot is below ``PIVOT_TOL`` times its
    own diagonal; ``kappa[slot]`` the condition bound of the factored block."""
    flag[slot] = 1
    for j in range(m):
        djj = Dk[free[j], free[j]]
        s = djj
        for q in range(j):
            s -= L[j, q] * L[j, q]
        if not s > PIVOT_TOL * djj or djj <= 0.0:
            flag[slot] = 2
            return
        d = np.sqrt(s)
        L[j, j] = d
        rd[j] = 1.0 / d
        for i in range(j + 1, m):
            t = Dk[free[i], free[j]]
            for q in range(j):
                t -= L[i, q] * L[j, q]
            L[i, j] = t * rd[j]
    kappa[slot] = _condition_bound(Dk, free, m, L, rd)


@njit()
def _refine_eig(D, c, x, free, m, y, sc, evals, evecs, cut, step):
    """Iterative refinement of the singular step ``y[:m]`` on the range of the Jacobi-scaled block
    (eigenvalues ``evals`` above ``cut``, eigenvectors ``evecs``, scaling ``sc``), residuals in
    double-double; ``step`` is scratch. Returns the last relative correction (the forward-error estimate)."""
    z = x.copy()  # refine on the range of the block: residuals in double-double
    r = np.empty(m)
    prev = np.inf
    delta = 1.0
    for it in range(MAX_REFINE):
        for a in range(m):
            z[free[a]] = y[a]
        _residual_dd(D, c, z, free, m, r)
        num, den = 0.0, 0.0
        for a in range(m):
            step[a] = 0.0
        for k in range(m):
            if evals[k] > cut:
                proj = 0.0
                for a in range(m):
                    proj += evecs[a, k] * sc[a] * r[a]
                for a in range(m):
                    step[a] += evecs[a, k] * proj / evals[k]
        for a in range(m):
            num = max(num, abs(step[a]))
            y[a] += sc[a] * step[a]
            den = max(den, abs(y[a]) / sc[a])
        delta = num / den if den > 0.0 else num
        if delta <= 2.0 * EPS or delta > 0.5 * prev:
            break
        prev = delta
    return min(delta, 1.0)
