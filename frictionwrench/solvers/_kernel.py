"""Compiled kernel of the ``exact`` box-LCP solver: a primal active-set method.

Solves ``min 0.5 x^T D x + c^T x  s.t.  lo <= x <= hi`` for symmetric positive
(semi)definite ``D``, i.e. the box LCP ``w = D x + c``, ``x_i = lo_i => w_i >= 0``,
``x_i = hi_i => w_i <= 0``, otherwise ``w_i = 0`` (MODEL.md section 3).

The method first tries every row free (``x = -D^-1 c``: the answer when it lies in the
box), otherwise starts from that point clipped to the box (the projection of 0 when the
full block is singular or ``n > CACHE_N``) and keeps a working set of variables held at
a bound. Each iteration minimizes over the
free variables (a dense Cholesky solve), steps towards that minimizer until a bound
blocks, and, at a subspace minimizer, frees the bound with the most wrongly signed
multiplier ``w_i``. For positive definite ``D`` the objective strictly decreases
between subspace minimizers, so no working set repeats and the method terminates in
finitely many steps; the final ``x`` is the solution of one linear system, exact to
round-off. Singular ``D`` (dependent rows) is handled by the
minimum-change least-squares step on the free set, and by a zero-curvature descent
ray when the free-set system is inconsistent. Numerical rank: a free block whose
Cholesky pivot falls below ``PIVOT_TOL`` times its largest diagonal goes to an
eigendecomposition, whose eigenvalues below ``1e-13 max|D|`` count as zero (so a
positive definite ``D`` with condition number above about 1e13 is treated as singular).

Speed: a large batch is cut into chunks of ``CHUNK`` problems solved in parallel (a
small one is solved serially); each chunk is one serial loop with its scratch
allocated once, which computes the residual check as well, and keeps the
Cholesky factors of the free blocks ``D_FF`` it has met (keyed by the free set, for
``n <= CACHE_N``) until ``D`` changes, so problems that share ``D`` refactor nothing.
Everything per problem is inlined: no call, allocation or reference count in the
inner loop. For ``n <= UNROLL_N`` the kernel is compiled for that ``n`` (selected by
the type of the ``unroll`` argument, a tuple of ``n`` zeros, so each version is cached
on disk like the generic one): the compiler then unrolls the loops over rows.
"""

import numpy as np
from numba import njit, prange

SOLVED, MAX_ITER, UNBOUNDED, INFEASIBLE, NOT_FINITE, NOT_CONVEX = 0, 1, 2, 3, 4, 5
#: message of each status code (index = code)
STATUS_TEXT = (
    "solved",
    "iteration limit reached",
    "unbounded: D is (numerically) singular and c is not in its range on the free set",
    "infeasible bounds: lo > hi",
    "non-finite data",
    "D is not positive semidefinite",
)
CHUNK = 1024  #: problems per serial chunk (the unit of parallel work)
PARALLEL_MIN = 8192  #: smallest batch solved in parallel
CACHE_N = 9   #: largest n whose free-block factors are kept (2^n slots of n x n)
UNROLL_N = 9  #: largest n with a kernel compiled for its value (n = 3: 1.7x faster, n = 9: 1.3x)
PIVOT_TOL = 1e-10  #: relative Cholesky pivot below which a free block counts as singular (eigh instead)


@njit(cache=True)
def _singular_step(D, c, x, free, m, y, dscale):
    """Step on a singular free set: least-change minimizer, or a descent ray.

    On return ``y[:m]`` holds the target point (or a point along the ray) for the
    free variables. Returns SOLVED, UNBOUNDED (``y - x_F`` is a zero-curvature
    descent ray) or NOT_CONVEX.
    """
    M = np.empty((m, m))
    g = np.empty(m)  # gradient of the subspace objective at the current x
    gscale = 0.0  # the size of its terms, max_a |c_i| + sum_j |D_ij x_j|: its round-off scale
    for a in range(m):
        i = free[a]
        t = c[i]
        s = abs(c[i])
        for j in range(D.shape[0]):
            t += D[i, j] * x[j]
            s += abs(D[i, j] * x[j])
        g[a] = t
        gscale = max(gscale, s)
        for b in range(m):
            M[a, b] = D[i, free[b]]
    evals, evecs = np.linalg.eigh(M)
    if evals[0] < -1e-11 * max(dscale, 1e-300):
        return NOT_CONVEX
    cut = 1e-13 * max(dscale, 1e-300)  # eigenvalues at round-off level count as zero
    step = np.zeros(m)
    null_part = np.zeros(m)
    for k in range(m):
        proj = 0.0
        for a in range(m):
            proj += evecs[a, k] * g[a]
        if evals[k] > cut:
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
            y[a] = x[free[a]] + (null_part[a] if abs(null_part[a]) > 1e-10 * nn else 0.0)
        return UNBOUNDED
    for a in range(m):
        y[a] = x[free[a]] + step[a]
    return SOLVED


@njit(cache=True)
def _matrix_scales(D):
    """``max |D_ij|`` of each matrix of the stack, -1 where one is not finite."""
    out = np.empty(D.shape[0])
    for m in range(D.shape[0]):
        s = 0.0
        for i in range(D.shape[1]):
            for j in range(D.shape[2]):
                v = D[m, i, j]
                if not np.isfinite(v):
                    s = -1.0
                    break
                s = max(s, abs(v))
            if s < 0.0:
                break
        out[m] = s
    return out


@njit(cache=True, inline="always")
def _factor_free(Dk, free, m, L, rd, flag, slot):
    """Cholesky factor ``L`` (reciprocal diagonal ``rd``) of the block of ``Dk`` on the rows
    ``free[:m]``; ``flag[slot]`` becomes 1, or 2 if a pivot is below ``PIVOT_TOL`` times max D_ii."""
    dmax = 0.0
    for a in range(m):
        dmax = max(dmax, Dk[free[a], free[a]])
    thresh = PIVOT_TOL * max(dmax, 1e-300)
    flag[slot] = 1
    for j in range(m):
        s = Dk[free[j], free[j]]
        for q in range(j):
            s -= L[j, q] * L[j, q]
        if s <= thresh:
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


@njit(cache=True)
def _solve_range(D, c, lo, hi, dscale, tol, max_iter, start, stop, x, w, active, residual, rel,
                 status, iters, unroll):
    """Solve and check problems ``start:stop`` of a batch (see :func:`solve_batch`).

    One serial loop with everything inlined (a call with array arguments costs
    reference counting per problem), the check of :func:`_check_range` included. ``state``: -1 lower, 0 free, 1 upper, 2 fixed.
    ``Lc``, ``rdc`` hold Cholesky factors (and reciprocal diagonals) of free blocks
    ``D_FF`` keyed by the free set, ``flag`` 0 unknown, 1 factored, 2 singular; they are
    reset when the matrix changes. ``unroll`` is a tuple of ``n`` zeros for a kernel
    compiled for that ``n`` (a constant, so the compiler unrolls the loops), ``()`` for any ``n``.
    """
    n = len(unroll) if len(unroll) > 0 else c.shape[1]
    gd = c.shape[0] // D.shape[0]
    gb = c.shape[0] // lo.shape[0]
    cached = n <= CACHE_N
    slots = 1 << n if cached else 1
    Lc = np.empty((slots, n, n))
    rdc = np.empty((slots, n))
    flag = np.zeros(slots, dtype=np.int8)
    state = np.empty(n, dtype=np.int8)
    free = np.empty(n, dtype=np.int64)
    bound = np.empty(n, dtype=np.int64)
    rows = np.arange(n)
    y = np.empty(n)
    kd = start // gd
    kb = start // gb
    new_bounds = True
    bstatus = MAX_ITER
    for k in range(start, stop):
        if k == (kd + 1) * gd:  # the next matrix: its free blocks are not factored yet
            kd += 1
            flag[:] = 0
        if k == (kb + 1) * gb:
            kb += 1
            new_bounds = True
        if new_bounds:  # checked once for the problems that share them
            new_bounds = False
            bstatus = MAX_ITER
            for i in range(n):
                if np.isnan(lo[kb, i]) or np.isnan(hi[kb, i]):
                    bstatus = NOT_FINITE
                elif lo[kb, i] > hi[kb, i] and bstatus == MAX_ITER:
                    bstatus = INFEASIBLE
        iters[k] = 0
        status[k] = NOT_FINITE if dscale[kd] < 0.0 else bstatus
        cscale = 0.0
        for i in range(n):
            if not np.isfinite(c[k, i]):
                status[k] = NOT_FINITE
            cscale = max(cscale, abs(c[k, i]))
        valid = status[k] == MAX_ITER
        for i in range(n):  # start at the projection of 0 onto the box
            t = min(max(0.0, lo[kb, i]), hi[kb, i])
            x[k, i] = t
            if lo[kb, i] == hi[kb, i]:
                state[i] = 2
            else:
                state[i] = -1 if t == lo[kb, i] else (1 if t == hi[kb, i] else 0)
        if valid and cached:
            # first guess: every row free. If -D^-1 c lies in the box it is the solution (w = 0);
            # the factor of the full block is cached per matrix like the others.
            full = (1 << n) - 1
            if flag[full] == 0:
                _factor_free(D[kd], rows, n, Lc[full], rdc[full], flag, full)
            if flag[full] == 1:
                inside = True
                for i in range(n):
                    t = -c[k, i]
                    for q in range(i):
                        t -= Lc[full, i, q] * y[q]
                    y[i] = t * rdc[full, i]
                for i in range(n - 1, -1, -1):
                    t = y[i]
                    for q in range(i + 1, n):
                        t -= Lc[full, q, i] * y[q]
                    y[i] = t * rdc[full, i]
                    inside = inside and lo[kb, i] <= y[i] <= hi[kb, i] and state[i] != 2
                if inside:
                    for i in range(n):
                        x[k, i] = y[i]
                    status[k] = SOLVED
                    iters[k] = 1
                    valid = False
                else:  # start from its projection onto the box, the clipped rows held at their bound
                    for i in range(n):
                        if state[i] != 2:
                            if y[i] <= lo[kb, i]:
                                x[k, i], state[i] = lo[kb, i], -1
                            elif y[i] >= hi[kb, i]:
                                x[k, i], state[i] = hi[kb, i], 1
                            else:
                                x[k, i], state[i] = y[i], 0
        for it in range(max_iter if valid else 0):
            m = 0
            nb = 0
            mask = 0
            for i in range(n):
                if state[i] == 0:
                    free[m] = i
                    m += 1
                    mask |= 1 << i
                else:
                    bound[nb] = i
                    nb += 1
            slot = mask if cached else 0
            if not cached:
                flag[0] = 0
            # subspace minimizer: D_FF y = -(c_F + D_F,B x_B)
            for a in range(m):
                i = free[a]
                t = -c[k, i]
                for b in range(nb):
                    t -= D[kd, i, bound[b]] * x[k, bound[b]]
                y[a] = t
            unbounded_ray = False
            if m > 0 and flag[slot] == 0:
                _factor_free(D[kd], free, m, Lc[slot], rdc[slot], flag, slot)
            if m > 0 and flag[slot] == 1:  # y <- (L L^T)^-1 y
                for i in range(m):
                    t = y[i]
                    for q in range(i):
                        t -= Lc[slot, i, q] * y[q]
                    y[i] = t * rdc[slot, i]
                for i in range(m - 1, -1, -1):
                    t = y[i]
                    for q in range(i + 1, m):
                        t -= Lc[slot, q, i] * y[q]
                    y[i] = t * rdc[slot, i]
            elif m > 0:
                st = _singular_step(D[kd], c[k], x[k], free, m, y, dscale[kd])
                if st == NOT_CONVEX:
                    status[k] = NOT_CONVEX
                    iters[k] = it
                    break
                unbounded_ray = st == UNBOUNDED
            # ratio test along y - x_F
            alpha = np.inf if unbounded_ray else 1.0
            block = -1
            side = 0
            for a in range(m):
                i = free[a]
                p = y[a] - x[k, i]
                if p < 0.0 and lo[kb, i] > -np.inf:
                    if lo[kb, i] - x[k, i] > alpha * p:
                        alpha, block, side = (lo[kb, i] - x[k, i]) / p, i, -1
                elif p > 0.0 and hi[kb, i] < np.inf:
                    if hi[kb, i] - x[k, i] < alpha * p:
                        alpha, block, side = (hi[kb, i] - x[k, i]) / p, i, 1
            if block >= 0:
                for a in range(m):
                    i = free[a]
                    x[k, i] += alpha * (y[a] - x[k, i])
                x[k, block] = lo[kb, block] if side < 0 else hi[kb, block]
                state[block] = side
                continue
            if unbounded_ray:
                status[k] = UNBOUNDED
                iters[k] = it
                break
            for a in range(m):
                x[k, free[a]] = y[a]
            # at a subspace minimizer: free the bound whose multiplier is most wrongly signed
            xscale = 0.0
            for i in range(n):
                xscale = max(xscale, abs(x[k, i]))
            thresh = tol * (cscale + dscale[kd] * xscale)
            worst = -1
            worst_v = thresh
            for b in range(nb):
                i = bound[b]
                if state[i] == -1 or state[i] == 1:
                    wi = c[k, i]
                    for j in range(n):
                        wi += D[kd, i, j] * x[k, j]
                    v = -wi if state[i] == -1 else wi
                    if v > worst_v:
                        worst, worst_v = i, v
            if worst < 0:
                status[k] = SOLVED
                iters[k] = it + 1
                break
            state[worst] = 0
        else:
            if valid:
                iters[k] = max_iter
        if status[k] != SOLVED:  # no answer from a failed solve
            for i in range(n):
                x[k, i] = np.nan
        res = 0.0  # the check: w = D x + c, natural-map residual, active bounds
        xscale = 0.0
        finite = True
        for i in range(n):
            t = c[k, i]
            for j in range(n):
                t += D[kd, i, j] * x[k, j]
            w[k, i] = t
            xi = x[k, i]
            r = abs(xi - min(max(xi - t, lo[kb, i]), hi[kb, i]))
            finite = finite and np.isfinite(r)
            res = max(res, r)
            xscale = max(xscale, abs(xi))
            active[k, i] = -1 if xi <= lo[kb, i] else (1 if xi >= hi[kb, i] else 0)
        scale = cscale + dscale[kd] * xscale
        residual[k] = res if finite else np.nan
        rel[k] = (res / scale if scale > 0.0 else res) if finite else np.nan


@njit(cache=True)
def _check_range(D, c, lo, hi, dscale, start, stop, x, w, active, residual, rel):
    """``w = D x + c``, the active bounds and the natural-map residual of problems ``start:stop``
    (the same lines close each problem of :func:`_solve_range`).

    ``residual[k] = max_i |x_i - clip(x_i - w_i, lo_i, hi_i)|``, ``rel[k]`` that divided
    by ``max|c| + max|D| max|x|`` (by 1 where that is 0); NaN if ``x[k]`` is not finite.
    """
    n = c.shape[1]
    gd = c.shape[0] // D.shape[0]
    gb = c.shape[0] // lo.shape[0]
    for k in range(start, stop):
        kd = k // gd
        kb = k // gb
        res = 0.0
        cscale = 0.0
        xscale = 0.0
        finite = True
        for i in range(n):
            t = c[k, i]
            for j in range(n):
                t += D[kd, i, j] * x[k, j]
            w[k, i] = t
            xi = x[k, i]
            r = abs(xi - min(max(xi - t, lo[kb, i]), hi[kb, i]))
            finite = finite and np.isfinite(r)
            res = max(res, r)
            cscale = max(cscale, abs(c[k, i]))
            xscale = max(xscale, abs(xi))
            active[k, i] = -1 if xi <= lo[kb, i] else (1 if xi >= hi[kb, i] else 0)
        scale = cscale + dscale[kd] * xscale
        residual[k] = res if finite else np.nan
        rel[k] = (res / scale if scale > 0.0 else res) if finite else np.nan


def _float_outputs(N, n, k):
    """``k`` arrays (N, n) and two (N,), contiguous views of one allocation: above 4 MB numpy
    asks the kernel for huge pages, so a large batch costs a few page faults instead of
    thousands (about 25 ns per problem at n = 3)."""
    buf = np.empty(N * (k * n + 2))
    return [buf[i * N * n: (i + 1) * N * n].reshape(N, n) for i in range(k)] + [buf[-2 * N: -N], buf[-N:]]


def solve_batch(D, c, lo, hi, tol, max_iter):
    """Solve N box LCPs and check them. ``c`` is (N, n); ``D`` is (M, n, n) and ``lo``,
    ``hi`` (M', n), where M and M' divide N: consecutive blocks of N / M problems share one
    ``D`` (likewise bounds).

    Returns ``(x, w, active, residual, relative residual, status (int8), iterations (int32))``.
    Batches of at least ``PARALLEL_MIN`` problems run as parallel chunks of ``CHUNK``;
    smaller ones serially (waking the worker threads costs more than it saves there).
    """
    N, n = c.shape
    x, w, residual, rel = _float_outputs(N, n, 2)
    active = np.empty((N, n), dtype=np.int8)
    status, iters = np.empty(N, dtype=np.int8), np.empty(N, dtype=np.int32)
    out = (x, w, active, residual, rel, status, iters)
    dscale = _matrix_scales(D)
    unroll = (0,) * n if n <= UNROLL_N else ()
    if N >= PARALLEL_MIN:
        _solve_chunks(D, c, lo, hi, dscale, tol, max_iter, *out, unroll)
    else:
        _solve_range(D, c, lo, hi, dscale, tol, max_iter, 0, N, *out, unroll)
    return out


@njit(cache=True, parallel=True)
def _solve_chunks(D, c, lo, hi, dscale, tol, max_iter, x, w, active, residual, rel, status, iters, unroll):
    N = c.shape[0]
    for ch in prange((N + CHUNK - 1) // CHUNK):
        _solve_range(D, c, lo, hi, dscale, tol, max_iter, ch * CHUNK, min(N, (ch + 1) * CHUNK),
                     x, w, active, residual, rel, status, iters, unroll)


def check_batch(D, c, lo, hi, x):
    """``w``, active bounds, residual and relative residual of given solutions ``x`` (N, n),
    with the grouping of :func:`solve_batch`: frictionwrench's own check of any backend."""
    N, n = c.shape
    w, residual, rel = _float_outputs(N, n, 1)
    out = (w, np.empty((N, n), dtype=np.int8), residual, rel)
    dscale = _matrix_scales(D)
    if N >= PARALLEL_MIN:
        _check_chunks(D, c, lo, hi, dscale, x, *out)
    else:
        _check_range(D, c, lo, hi, dscale, 0, N, x, *out)
    return out


@njit(cache=True, parallel=True)
def _check_chunks(D, c, lo, hi, dscale, x, w, active, residual, rel):
    N = c.shape[0]
    for ch in prange((N + CHUNK - 1) // CHUNK):
        _check_range(D, c, lo, hi, dscale, ch * CHUNK, min(N, (ch + 1) * CHUNK), x, w, active, residual, rel)
