"""Compiled kernel of the ``exact`` box-LCP solver: a primal active-set method.

Solves ``min 0.5 x^T D x + c^T x  s.t.  lo <= x <= hi`` for symmetric positive
(semi)definite ``D``, i.e. the box LCP ``w = D x + c``, ``x_i = lo_i => w_i >= 0``,
``x_i = hi_i => w_i <= 0``, otherwise ``w_i = 0`` (docs/model.md, section 3).

The method first tries every row free (``x = -D^-1 c``: the answer when it lies in the
box), otherwise starts from that point clipped to the box (the projection of 0 when the
full block is singular or ``n > CACHE_N``) and keeps a working set of variables held at
a bound. Each iteration minimizes over the free variables (a dense Cholesky solve),
steps towards that minimizer until a bound blocks, and, at a subspace minimizer, frees
the bound whose multiplier ``w_i`` is most wrongly signed (in the Jacobi-scaled
variables ``x_i sqrt(D_ii)``). For positive definite ``D`` the objective strictly
decreases between subspace minimizers, so no working set repeats and the method
terminates; the final ``x`` is the solution of one linear system. Singular ``D``
(dependent rows) is handled by the minimum-change least-squares step on the free set,
and by a zero-curvature descent ray when the free-set system is inconsistent.

Scale invariance: every threshold is relative to the terms of its own row, so scaling
rows and columns symmetrically by powers of 2 changes no decision. A Cholesky pivot
below ``PIVOT_TOL`` times its own diagonal sends the free block to an
eigendecomposition of its Jacobi-scaled form ``S D_FF S`` (``S = diag(D_ii^-1/2)``),
whose eigenvalues below ``EIG_CUT`` times the largest count as zero (null directions:
``lam`` is not unique there, ``w`` and ``D lam`` are).

Accuracy (the forward error of ``lam``): each factored free block carries an upper bound
``kappa`` of the condition number of ``S D_FF S`` (``m sum_i D_ii (D_FF^-1)_ii``, at most
``m^2`` times the true one). Where ``kappa > REFINE_COND`` every solve on that block is
refined (iterative refinement with residuals in double-double arithmetic, Dekker's
products: the answer becomes accurate to round-off while ``kappa eps`` is well below 1);
the estimated forward error is then the last correction, otherwise ``kappa eps``. An
answer whose estimate exceeds the forward tolerance ``ftol`` is reported as
``ILL_CONDITIONED``, never as solved. Problems with ``max|c|`` or ``max|D|`` beyond
``2^+-500`` are returned as ``RESCALE`` (their sums could underflow or overflow): the
caller solves them again scaled.

Speed: :func:`_solve_range` solves any range of a batch in one serial loop with its
scratch allocated once, computes the residual check as well, and keeps the Cholesky
factors of the free blocks ``D_FF`` it has met (keyed by the free set, for
``n <= CACHE_N``) until ``D`` changes, so problems that share ``D`` refactor nothing. It
releases the GIL (``nogil``): :mod:`.kernels` runs large batches in chunks on threads
over this one compiled version, and small ones through the same source interpreted
(:mod:`._interpreted`), without compiling.
The refinement and the singular step are compiled only where needed: the kernel called with
``complete=None`` leaves them out (the compiler drops their branches, about 4 s less to compile)
and marks a problem that needs them ``COMPLETE``; :mod:`.kernels` solves those again with the
kernel compiled ``complete=True`` (the same bits: a problem's steps depend on its own data only).
Everything per problem is inlined: no call, allocation or reference count in the
inner loop. For ``n <= UNROLL_N`` it can also be compiled for that ``n`` (selected by
the type of the ``unroll`` argument, a tuple of ``n`` zeros, so each version is cached
on disk like the generic one): the compiler then unrolls the loops over rows, 1.1x to
1.5x faster per problem for seconds of compiling; :mod:`.kernels` decides when it pays.
"""

from pathlib import Path

import numpy as np

from ._codes import (COMPLETE, ILL_CONDITIONED, INFEASIBLE, MAX_ITER, NOT_CONVEX, NOT_FINITE, RESCALE, SOLVED,
                     UNBOUNDED)
from ._freeblock import EPS, REFINE_COND, _chol_solve, _factor_free, _refine_chol, _singular_step  # noqa: F401
from .jit import njit
from .tolerances import ROUNDOFF

#: the other source files of the kernels here (their disk cache is stamped with these too)
SOURCES = tuple(str(Path(__file__).with_name(f)) for f in ("_freeblock.py", "_codes.py"))

CACHE_N = 9   #: largest n whose free-block factors are kept (2^n slots of n x n)
UNROLL_N = 9  #: largest n with a kernel version compiled for its value (n = 1: 1.5x faster, n = 9: 1.1x)
TINY, HUGE = 2.0 ** -500, 2.0 ** 500  #: data scales solved here; beyond: RESCALE


@njit()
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


@njit(inline="always")
def box_row_residual(t, s, xi, lo, hi, d, idiag, ibox):
    """The row-wise relative residual of one box row (:func:`frictionwrench.solvers.result.row_residuals`):
    ``t = w_i``, ``s`` its terms ``|c_i| + sum_j |D_ij lam_j|``, ``xi = lam_i``, ``d = D_ii``, ``idiag = 1 / d``
    (0 where ``d <= 0``), ``ibox = 1 / max(|lo|, |hi|)`` (0 where a bound is infinite)."""
    q = 0.0
    if xi < lo or xi > hi:
        q = np.inf
    elif d > 0.0:  # the natural map in lam units, against the row's terms (/ d) and its box
        el = abs(xi - min(max(xi - t * idiag, lo), hi))
        if el > 0.0:   # against the box: with w_i shrunk by its round-off (ROUNDOFF s)
            ws = max(0.0, abs(t) - ROUNDOFF * s) * (1.0 if t > 0.0 else -1.0)
            eb = abs(xi - min(max(xi - ws * idiag, lo), hi))
            q = max(d * el / s if s > 0.0 else np.inf, eb * ibox)
    else:
        if lo < xi < hi:
            e = abs(t)
        elif lo == hi:
            e = 0.0
        elif xi == lo:
            e = max(0.0, -t)
        else:
            e = max(0.0, t)
        if e > 0.0:
            q = e / s if s > 0.0 else np.inf
    return q


@njit(inline="always")
def _check_one(Dk, ck, lok, hik, xk, wk, ak, unroll, idiag, ibox):
    """``w = D x + c``, the active bounds, the natural-map residual and the row-wise relative
    residual of one problem (see :func:`frictionwrench.solvers.result.row_residuals`);
    ``idiag = 1 / D_ii`` (0 where ``D_ii <= 0``), ``ibox = 1 / max(|lo_i|, |hi_i|)`` (0 where
    a bound is infinite): reciprocals computed once per matrix and per bound set; ``unroll``
    as in :func:`_solve_range` (a tuple of ``n`` zeros, or ``()``)."""
    n = len(unroll) if len(unroll) > 0 else ck.shape[0]
    res = 0.0
    rel = 0.0
    finite = True
    for i in range(n):
        t = ck[i]
        s = abs(ck[i])
        for j in range(n):
            p = Dk[i, j] * xk[j]
            t += p
            s += abs(p)
        wk[i] = t
        xi = xk[i]
        lo, hi = lok[i], hik[i]
        r = abs(xi - min(max(xi - t, lo), hi))
        finite = finite and np.isfinite(r) and np.isfinite(s)
        res = max(res, r)
        rel = max(rel, box_row_residual(t, s, xi, lo, hi, Dk[i, i], idiag[i], ibox[i]))
        ak[i] = -1 if xi <= lo else (1 if xi >= hi else 0)
    if not finite:
        return np.nan, np.nan
    return res, rel


@njit(nogil=True, depends=SOURCES)
def _solve_range(D, c, lo, hi, dscale, tol, ftol, max_iter, start, stop, x, w, active, residual, rel,
                 ferr, status, iters, unroll, complete):
    """Solve and check problems ``start:stop`` of a batch (see :func:`.kernels.solve_batch`).

    One serial loop with everything inlined (a call with array arguments costs
    reference counting per problem), the check of :func:`_check_range` included.
    Long on purpose: split into inline helpers (the ratio test, the step, the subspace solve)
    it ran markedly slower per problem at small ``n`` (measured for issue 24, in its closing note).
    ``state``: -1 lower, 0 free, 1 upper, 2 fixed. ``Lc``, ``rdc`` hold Cholesky factors
    (and reciprocal diagonals) of free blocks ``D_FF`` keyed by the free set, ``kap``
    their condition bounds, ``flag`` 0 unknown, 1 factored, 2 singular; they are reset
    when the matrix changes. ``unroll`` is a tuple of ``n`` zeros for a kernel compiled
    for that ``n`` (a constant, so the compiler unrolls the loops), ``()`` for any ``n``.
    ``complete`` None compiles the kernel without the refinement and the singular step (about
    4 s less to compile; the compiler drops the branches): a problem that needs them gets the
    status ``COMPLETE``, to be solved again by the kernel compiled with ``complete=True``.
    """
    n = len(unroll) if len(unroll) > 0 else c.shape[1]
    gd = c.shape[0] // D.shape[0]
    gb = c.shape[0] // lo.shape[0]
    cached = n <= CACHE_N
    slots = 1 << n if cached else 1
    Lc = np.empty((slots, n, n))
    rdc = np.empty((slots, n))
    kap = np.empty(slots)
    flag = np.zeros(slots, dtype=np.int8)
    state = np.empty(n, dtype=np.int8)
    free = np.empty(n, dtype=np.int64)
    bound = np.empty(n, dtype=np.int64)
    rows = np.arange(n)
    y = np.empty(n)
    jac = np.empty(n)  # 1 / sqrt(D_ii) of the current matrix: the Jacobi scaling
    idiag = np.empty(n)
    ibox = np.empty(n)
    kd = start // gd
    kb = start // gb
    new_bounds = True
    new_matrix = True
    bstatus = MAX_ITER
    for k in range(start, stop):
        if k == (kd + 1) * gd:  # the next matrix: its free blocks are not factored yet
            kd += 1
            flag[:] = 0
            new_matrix = True
        if new_matrix:
            new_matrix = False
            _reciprocals(D[kd], lo[kb], hi[kb], jac, idiag, ibox, True)
        if k == (kb + 1) * gb:
            kb += 1
            new_bounds = True
        if new_bounds:  # checked once for the problems that share them
            new_bounds = False
            _reciprocals(D[kd], lo[kb], hi[kb], jac, idiag, ibox, False)
            bstatus = MAX_ITER
            for i in range(n):
                if np.isnan(lo[kb, i]) or np.isnan(hi[kb, i]):
                    bstatus = NOT_FINITE
                elif lo[kb, i] > hi[kb, i] and bstatus == MAX_ITER:
                    bstatus = INFEASIBLE
        iters[k] = 0
        fe = 0.0
        status[k] = NOT_FINITE if dscale[kd] < 0.0 else bstatus
        cscale = 0.0
        for i in range(n):
            if not np.isfinite(c[k, i]):
                status[k] = NOT_FINITE
            cscale = max(cscale, abs(c[k, i]))
        if status[k] == MAX_ITER and ((cscale > 0.0 and not TINY < cscale < HUGE)
                                      or (dscale[kd] > 0.0 and not TINY < dscale[kd] < HUGE)):
            status[k] = RESCALE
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
                _factor_free(D[kd], rows, n, Lc[full], rdc[full], flag, kap, full)
            if flag[full] == 1:  # (written out: reading -c in place measured faster than _chol_solve)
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
                fe = kap[full] * EPS
                if kap[full] > REFINE_COND:
                    if complete is None:
                        status[k] = COMPLETE
                        valid = False
                    else:
                        fe = _refine_chol(D[kd], c[k], x[k], rows, n, y, Lc[full], rdc[full])
                inside = valid
                for i in range(n):
                    inside = inside and lo[kb, i] <= y[i] <= hi[kb, i] and state[i] != 2
                if inside:
                    for i in range(n):
                        x[k, i] = y[i]
                    status[k] = SOLVED
                    iters[k] = 1
                    valid = False
                elif valid:  # start from its projection onto the box, the clipped rows held at their bound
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
            fe = 0.0
            if m > 0 and flag[slot] == 0:
                _factor_free(D[kd], free, m, Lc[slot], rdc[slot], flag, kap, slot)
            if m > 0 and flag[slot] == 1:  # y <- (L L^T)^-1 y
                _chol_solve(Lc, rdc, slot, y, m)
                fe = kap[slot] * EPS
                if kap[slot] > REFINE_COND:
                    if complete is None:
                        status[k] = COMPLETE
                        iters[k] = it
                        break
                    fe = _refine_chol(D[kd], c[k], x[k], free, m, y, Lc[slot], rdc[slot])
            elif m > 0:
                if complete is None:
                    status[k] = COMPLETE
                    iters[k] = it
                    break
                st, fe = _singular_step(D[kd], c[k], x[k], free, m, y)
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
                for a in range(m):  # (clipped: round-off must not leave the box)
                    i = free[a]
                    x[k, i] = min(max(x[k, i] + alpha * (y[a] - x[k, i]), lo[kb, i]), hi[kb, i])
                x[k, block] = lo[kb, block] if side < 0 else hi[kb, block]
                state[block] = side
                continue
            if unbounded_ray:
                status[k] = UNBOUNDED
                iters[k] = it
                break
            for a in range(m):  # (a minimizer on a bound may round past it)
                i = free[a]
                x[k, i] = min(max(y[a], lo[kb, i]), hi[kb, i])
            # at a subspace minimizer: free the bound whose multiplier is most wrongly signed
            # (above tol times the size of its row's terms; compared in the Jacobi-scaled variables)
            worst = _worst_bound(D, kd, c, x, k, state, bound, nb, n, tol, jac)
            if worst < 0:
                status[k] = SOLVED
                iters[k] = it + 1
                break
            state[worst] = 0
        else:
            if valid:
                iters[k] = max_iter
        if status[k] == SOLVED and not fe <= ftol:
            status[k] = ILL_CONDITIONED
        ferr[k] = fe if status[k] == SOLVED or status[k] == ILL_CONDITIONED else np.nan
        if status[k] != SOLVED:  # no answer from a failed solve
            for i in range(n):
                x[k, i] = np.nan
        residual[k], rel[k] = _check_one(D[kd], c[k], lo[kb], hi[kb], x[k], w[k], active[k], unroll, idiag, ibox)
        if status[k] == SOLVED and not np.isfinite(rel[k]):
            status[k] = NOT_FINITE


@njit(inline="always")
def _worst_bound(D, kd, c, x, k, state, bound, nb, n, tol, jac):
    """At a subspace minimizer: the bound row whose multiplier is most wrongly signed (above ``tol``
    times the size of its row's terms; compared in the Jacobi-scaled variables), or -1 (solved)."""
    worst = -1
    worst_v = 0.0
    for b in range(nb):
        i = bound[b]
        if state[i] == -1 or state[i] == 1:
            wi = c[k, i]
            si = abs(c[k, i])
            for j in range(n):
                p = D[kd, i, j] * x[k, j]
                wi += p
                si += abs(p)
            v = -wi if state[i] == -1 else wi
            if v > tol * si and v * jac[i] > worst_v:
                worst, worst_v = i, v * jac[i]
    return worst


@njit(inline="always")
def _reciprocals(Dk, lok, hik, jac, idiag, ibox, matrix):
    """Per row: ``jac = 1 / sqrt(D_ii)``, ``idiag = 1 / D_ii`` (``matrix``), else ``ibox``."""
    for i in range(Dk.shape[0]):
        if matrix:
            d = Dk[i, i]
            jac[i] = 1.0 / np.sqrt(d) if d > 0.0 else 1.0
            idiag[i] = 1.0 / d if d > 0.0 else 0.0
        else:
            finite = -np.inf < lok[i] and hik[i] < np.inf
            b = max(abs(lok[i]), abs(hik[i]))
            ibox[i] = 1.0 / b if finite and b > 0.0 else 0.0


@njit(nogil=True, depends=SOURCES)
def _check_range(D, c, lo, hi, start, stop, x, w, active, residual, rel):
    """The check of :func:`_check_one` on problems ``start:stop`` (the same lines close each
    problem of :func:`_solve_range`)."""
    n = c.shape[1]
    gd = c.shape[0] // D.shape[0]
    gb = c.shape[0] // lo.shape[0]
    jac, idiag, ibox = np.empty(n), np.empty(n), np.empty(n)
    for k in range(start, stop):
        kd = k // gd
        kb = k // gb
        if k == start or k % gd == 0:
            _reciprocals(D[kd], lo[kb], hi[kb], jac, idiag, ibox, True)
        if k == start or k % gb == 0:
            _reciprocals(D[kd], lo[kb], hi[kb], jac, idiag, ibox, False)
        residual[k], rel[k] = _check_one(D[kd], c[k], lo[kb], hi[kb], x[k], w[k], active[k], (), idiag, ibox)
