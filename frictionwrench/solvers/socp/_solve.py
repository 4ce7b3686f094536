"""The range loop of the ``exact`` cone-program kernel (:mod:`._kernel` describes the method)."""

import numpy as np

from ..kernels import CHUNK
from ._balls import ball_solve
from ._barrier import BARRIER_OK, barrier_solve
from ._kernel import (CACHE_N, COLD, FALLBACK, FALLBACK_FAILED, MAX_ITER, NOT_CONVEX, NOT_FINITE, REGULARIZED,
                      SEEN, SOLVED, WARM, _prepare_matrix, accelerations, check_one, kkt_box, onto_set)
from ._linalg import kernel
from ._pattern import BALL, EPS_REG, REG_FIRST, FIXED, FREE, HI, LO, NOT_PSD, OK, REG_TOL, SLOTS


@kernel(nogil=True)
def _solve_range(D, c, lo, hi, scale, ball_ptr, ball_rows, tol, max_iter, start, stop, lam, w, active, nu_out,
                 rel, rowq, ferr, status, iters, path):
    """Solve and check problems ``start:stop`` of a batch (arrays of :class:`.._layout.Layout`).

    Outputs per problem: ``lam``, ``w``; ``active`` (box rows -1 at ``lo``, 1 at ``hi``, 0 inside;
    rows of balls 1 sliding, 0 sticking); ``nu_out`` (per block: a sliding ball's multiplier,
    ``w_k = -nu_k S_k^-2 lam_k``); ``rel`` the largest relative residual and ``rowq`` each row's
    (:func:`._kernel.check_one`); ``ferr`` an estimate of the relative forward error of ``lam`` (the
    condition of the last pattern's systems times eps; NaN where ``D`` is singular: ``lam`` is then not
    unique); ``status``, ``iters`` (pattern solves and Newton steps), ``path`` (WARM, COLD, FALLBACK).
    One serial loop with its scratch allocated once (a long function: the scratch is its locals).
    """
    N, n = c.shape
    nblk = ball_ptr.shape[1] - 1
    gd, gb, gs = N // D.shape[0], N // lo.shape[0], N // scale.shape[0]
    cached = n <= CACHE_N
    sig, jw, lo_s, hi_s = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    fixed = np.zeros(n, dtype=np.bool_)
    Dp = np.empty((n, n))
    bst, brow, bblk, inball = (np.zeros(n + 1, dtype=np.int64), np.zeros(n, dtype=np.int64),
                               np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
    curv = np.ones(n)
    rs, nu, rs_w, nu_w = np.zeros(n, dtype=np.int8), np.zeros(n), np.zeros(n, dtype=np.int8), np.zeros(n)
    x_w = np.zeros(n)
    slide = np.zeros(n, dtype=np.bool_)
    gall, d, trial, hk = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    F, S, sb_ptr, sbb = (np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros(n + 1, dtype=np.int64),
                         np.zeros(n, dtype=np.int64))
    nus = np.zeros(n)
    tag_f, tag_s = np.full(SLOTS, -1, dtype=np.int64), np.full(SLOTS, -1, dtype=np.int64)
    kinds, conds, oks = np.zeros(SLOTS, dtype=np.int64), np.ones(SLOTS), np.ones(SLOTS, dtype=np.bool_)
    V, IV, K, T = np.empty((SLOTS, n, n)), np.empty((SLOTS, n)), np.empty((SLOTS, n, n)), np.empty((SLOTS, n, n))
    A, H, L, Z, G, Lg = (np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n)),
                         np.empty((n, n)))
    u, t, bt, y, g = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    cp, x, r, tr, wp, tp, xr, terms = (np.empty(n), np.zeros(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                                       np.zeros(n), np.empty(n))
    U = np.zeros(n, dtype=np.int64)
    lor, hir, xu, dx, xt, dlo, dhi = (np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                                      np.empty(n))
    seen = np.zeros((SEEN, 2), dtype=np.int64)
    kd, kb, ks, nb, regular, skip_exact = -1, -1, -1, 0, True, 0
    have_warm = False
    for k in range(start, stop):
        if k // gd != kd or k // gs != ks:
            kd, ks, kb = k // gd, k // gs, -1
            nb, regular = _prepare_matrix(D[kd], scale[ks], ball_ptr[ks], ball_rows[ks], sig, Dp, jw, bst, brow, bblk,
                                          curv, inball, A, L, u)
            tag_f[:] = -1
            have_warm = False
        if k // gb != kb:
            kb = k // gb
            for i in range(n):
                inside = inball[i] >= 0
                lo_s[i] = -np.inf if inside else lo[kb, i] / sig[i]
                hi_s[i] = np.inf if inside else hi[kb, i] / sig[i]
                fixed[i] = not inside and lo[kb, i] == hi[kb, i]
        if (k - start) % CHUNK == 0:
            have_warm, skip_exact = False, 0
        finite = True
        for i in range(n):
            cp[i] = sig[i] * c[k, i]
            finite = finite and np.isfinite(cp[i])
            x[i] = lo_s[i] if fixed[i] else 0.0
            if inball[i] >= 0:
                rs[i] = BALL
            elif fixed[i]:
                rs[i] = FIXED
            elif have_warm and (rs_w[i] == FREE or rs_w[i] == LO and lo_s[i] > -np.inf
                                or rs_w[i] == HI and hi_s[i] < np.inf):
                rs[i] = rs_w[i]
            else:
                rs[i] = FREE
        if have_warm:  # the sliding balls' nu = ||w_k|| at the previous answer with the new c
            _predict(Dp, cp, x_w, nu_w, nu, nb, bst, brow, wp, tp)
        else:
            for q in range(nb):
                nu[q] = 0.0
        path[k] = WARM if have_warm else COLD
        st, its, fe = MAX_ITER, 0, np.nan
        if finite:
            if regular or skip_exact == 0:
                st, its, fe = _pdas(Dp, cp, jw, 0.0, rs, nu, slide, x, xr, False, lo_s, hi_s, nb, bst, brow, curv, tol,
                                    cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T,
                                    A, u, t, bt, y, H, L, Z, G, Lg, g, gall, d, trial, hk, wp, tp, seen, max_iter)
                if st != SOLVED and not regular:  # the next REG_FIRST problems start with the regularized search
                    skip_exact = REG_FIRST
            else:
                skip_exact -= 1
            if st != SOLVED and st != NOT_CONVEX:  # the regularized search, then the exact solve from it
                path[k] = REGULARIZED
                st, nit, fe = _pdas(Dp, cp, jw, EPS_REG, rs, nu, slide, x, xr, False, lo_s, hi_s, nb, bst, brow, curv,
                                    tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV,
                                    K, T, A, u, t, bt, y, H, L, Z, G, Lg, g, gall, d, trial, hk, wp, tp, seen,
                                    max_iter)
                its += nit
                if st == SOLVED:  # (a ball whose nu is of the size eps brings sticks: the exact solve decides)
                    for i in range(n):
                        xr[i] = x[i]
                    for q in range(nb):
                        if nu[q] <= 100.0 * EPS_REG * curv[q]:
                            nu[q] = 0.0
                    st, nit, fe = _pdas(Dp, cp, jw, 0.0, rs, nu, slide, x, xr, True, lo_s, hi_s, nb, bst, brow, curv,
                                        tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V,
                                        IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, g, gall, d, trial, hk, wp, tp, seen,
                                        6)
                    its += nit
            if st != SOLVED and st != NOT_CONVEX:
                path[k] = FALLBACK
                st, fe, nit = _fallback(Dp, cp, jw, rs, nu, slide, x, xr, lo_s, hi_s, fixed, inball, nb, bst, brow,
                                        curv, tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds,
                                        oks, V, IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, g, gall, d, trial, hk, wp,
                                        tp, seen, U, lor, hir, xu, dx, xt, dlo, dhi)
                its += nit
        else:
            st = NOT_FINITE
        for i in range(n):  # (box rows clipped in their own units: sig (lo / sig) may differ from lo by an ulp)
            lam[k, i] = sig[i] * x[i] if st == SOLVED else np.nan
            if inball[i] < 0 and st == SOLVED:
                lam[k, i] = min(max(lam[k, i], lo[kb, i]), hi[kb, i])
        for q in range(nblk):
            nu_out[k, q] = 0.0
        for q in range(nb):
            nu_out[k, bblk[q]] = nu[q] if st == SOLVED else np.nan
        rel[k] = check_one(D[kd], c[k], lo[kb], hi[kb], scale[ks], ball_ptr[ks], ball_rows[ks], lam[k], w[k],
                           terms, rowq[k])
        for i in range(n):
            if inball[i] >= 0:
                active[k, i] = 1 if nu[inball[i]] > 0.0 else 0
            else:
                active[k, i] = -1 if lam[k, i] <= lo[kb, i] else (1 if lam[k, i] >= hi[kb, i] else 0)
        if st == SOLVED and not np.isfinite(rel[k]):
            st = NOT_FINITE
        status[k], iters[k], ferr[k] = st, its, fe
        if st == SOLVED:
            have_warm = True
            for i in range(n):
                rs_w[i] = rs[i]
            for q in range(nb):
                nu_w[q] = nu[q]
            for i in range(n):
                x_w[i] = x[i]


@kernel()
def _predict(Dp, cp, x_w, nu_w, nu, nb, bst, brow, w, terms):
    """A start for the balls' ``nu``: ``||w_k||`` (``= nu_k`` at a solution, in the scaled variables)
    at the previous answer ``x_w`` with the new ``c``, for the balls that slid there."""
    accelerations(Dp, cp, x_w, w, terms)
    for k in range(nb):
        nu[k] = 0.0
        if nu_w[k] > 0.0:
            s = 0.0
            for q in range(bst[k], bst[k + 1]):
                s += w[brow[q]] ** 2
            nu[k] = np.sqrt(s) if s > 0.0 else nu_w[k]


@kernel()
def _pdas(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow, curv, tol, cached, F, S, sb_ptr, sbb,
          nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, g, gall, d, trial,
          hk, wp, tp, seen, max_iter):
    """Flips of the box rows (:func:`._kernel.kkt_box`) around the exact solution of the balls for
    their states (:func:`._balls.ball_solve`; of ``D + eps diag(jw)``), from the states ``rs`` and
    multipliers ``nu``. Returns
    ``(status, iterations, forward-error estimate)``; MAX_ITER where the flips repeat a state, exceed
    ``max_iter`` or a solve fails."""
    its = 0
    nseen = 0
    for it in range(max_iter):
        code, nit, cond = ball_solve(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow, curv, tol,
                                     cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K,
                                     T, A, u, t, bt, y, H, L, Z, G, Lg, g, gall, d, trial, hk)
        its += 1 + nit
        if code == NOT_PSD:
            return NOT_CONVEX, its, np.nan
        if code != OK:
            return MAX_ITER, its, np.nan
        if kkt_box(Dp, cp, x, rs, nu, lo_s, hi_s, jw, nb, bst, brow, tol if eps == 0.0 else REG_TOL, wp, tp) == 0:
            return SOLVED, its, cond * 2.220446049250313e-16
        if _seen(seen, nseen, rs):
            return MAX_ITER, its, np.nan
        nseen += 1
    return MAX_ITER, its, np.nan


@kernel()
def _seen(seen, nseen, rs):
    """Record the box rows' states (as two hashes); True if they were met before in this solve."""
    f, h = 0, 0
    for i in range(rs.shape[0]):
        v = int(rs[i]) + 1                              # 0 lo, 1 free, 2 hi, 3 fixed, 4 ball
        f = (f * 5 + v) % 1000000007
        h = (h * 7 + v * v) % 998244353
    for m in range(min(nseen, seen.shape[0])):
        if seen[m, 0] == f and seen[m, 1] == h:
            return True
    slot = nseen % seen.shape[0]
    seen[slot, 0], seen[slot, 1] = f, h
    return False


@kernel()
def _fallback(Dp, cp, jw, rs, nu, slide, x, xr, lo_s, hi_s, fixed, inball, nb, bst, brow, curv, tol, cached, F, S,
              sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, g,
              gall, d, trial, hk, wp, tp, seen, U, lor, hir, xu, dx, xt, dlo, dhi):
    """The barrier method (:mod:`._barrier`), then the exact solve of the pattern of its central point
    with the free rows changing least from it (a few flips allowed). Returns ``(status, forward-error
    estimate, iterations)``."""
    n = Dp.shape[0]
    for i in range(n):
        xr[i] = lo_s[i] if fixed[i] else 0.0
    code, its = barrier_solve(Dp, cp, lo_s, hi_s, fixed, jw, inball, nb, bst, brow, xr, U, H, L, xu, g, dx, xt, lor,
                              hir, nu, dlo, dhi)
    if code != BARRIER_OK:
        return FALLBACK_FAILED, np.nan, its
    for q in range(nb):  # its pattern: a ball slides where its multiplier exceeds its slack (both scaled)
        s = 1.0
        for p in range(bst[q], bst[q + 1]):
            s -= xr[brow[p]] ** 2
        if not nu[q] > s * curv[q]:
            nu[q] = 0.0
    for i in range(n):
        if rs[i] != BALL and rs[i] != FIXED:
            rs[i] = FREE
            if dlo[i] > (xr[i] - lo_s[i]) * jw[i]:
                rs[i] = LO
            elif dhi[i] > (hi_s[i] - xr[i]) * jw[i]:
                rs[i] = HI
    st, nit, fe = _pdas(Dp, cp, jw, 0.0, rs, nu, slide, x, xr, True, lo_s, hi_s, nb, bst, brow, curv, tol, cached, F, S,
                        sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L,
                        Z, G, Lg, g, gall, d, trial, hk, wp, tp, seen, 6)
    its += nit
    if st == SOLVED:
        return SOLVED, fe, its
    for i in range(n):  # the barrier's own answer, onto its set: the check decides
        x[i] = xr[i]
        if rs[i] != BALL and rs[i] != FIXED:
            rs[i] = FREE
    onto_set(x, rs, lo_s, hi_s, nb, bst, brow)
    return SOLVED, np.nan, its
