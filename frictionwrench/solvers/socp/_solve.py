"""The range loop of the ``exact`` cone-program kernel (:mod:`._kernel` describes the method)."""

import numpy as np

from .._jit import njit
from ._kernel import (BALL, CACHE_N, COLD, FALLBACK, FALLBACK_FAILED, FIXED, FREE, HI, LO, MAX_ITER, NOT_CONVEX,
                      NOT_FINITE, SEEN, SLIDE, SOLVED, STICK, WARM, CHUNK, _kkt_update, _onto_set, _pattern_step,
                      _prepare_matrix, check_one)
from ._pattern import INCONSISTENT, NOT_PSD, OK, SLOTS, WANTS_STICK
from ._robust import ROBUST_NOT_PSD, ROBUST_OK, robust_solve


@njit(nogil=True)
def _solve_range(D, c, lo, hi, scale, ball_ptr, ball_rows, tol, max_iter, start, stop, lam, w, active, nu_out,
                 rel, rowq, ferr, status, iters, path):
    """Solve and check problems ``start:stop`` of a batch (arrays of :class:`.._layout.Layout`).

    Outputs per problem: ``lam``, ``w``; ``active`` (box rows -1 at ``lo``, 1 at ``hi``, 0 inside;
    rows of balls 1 sliding, 0 sticking); ``nu_out`` (per block: a sliding ball's multiplier,
    ``w_k = -nu_k S_k^-2 lam_k``); ``rel`` the largest relative residual and ``rowq`` each row's
    (:func:`._kernel.check_one`); ``ferr`` an estimate of the relative forward error of ``lam`` on its
    unique part (condition of the last pattern's systems times eps); ``status``, ``iters`` (pattern
    solves and fallback Newton steps), ``path`` (WARM, COLD or FALLBACK).
    One serial loop with scratch allocated once (a long function: the scratch is its locals).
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
    rs, bs, nu = np.zeros(n, dtype=np.int8), np.zeros(n, dtype=np.int8), np.zeros(n)
    rs_w, bs_w, nu_w = np.zeros(n, dtype=np.int8), np.zeros(n, dtype=np.int8), np.zeros(n)
    F, S, sb_ptr, sbb = (np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros(n + 1, dtype=np.int64),
                         np.zeros(n, dtype=np.int64))
    nus, curvs = np.zeros(n), np.ones(n)
    tag_f, tag_s = np.full(SLOTS, -1, dtype=np.int64), np.full(SLOTS, -1, dtype=np.int64)
    kinds, conds, oks = np.zeros(SLOTS, dtype=np.int64), np.ones(SLOTS), np.ones(SLOTS, dtype=np.bool_)
    V, IV, K, T = np.empty((SLOTS, n, n)), np.empty((SLOTS, n)), np.empty((SLOTS, n, n)), np.empty((SLOTS, n, n))
    A, H, L, Z, G, Lg = (np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n)),
                         np.empty((n, n)))
    u, t, bt, y, g = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    cp, x, r, tr, wp, tp, ref, terms = (np.empty(n), np.zeros(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                                        np.zeros(n), np.empty(n))
    nd = 3 * n
    pos, U = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    H0, Hr, Lr = np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    Zr, Gr, Lgr = np.empty((n, nd)), np.empty((nd, nd)), np.empty((nd, nd))
    bvec, lor, hir, xu, z, col = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    rhs, dirn, trial, udual = np.empty(nd), np.empty(nd), np.empty(nd), np.zeros(nd)
    seen = np.zeros((SEEN, 3), dtype=np.int64)
    kd, kb, ks, nb = -1, -1, -1, 0
    have_warm = False
    for k in range(start, stop):
        if k // gd != kd or k // gs != ks:
            kd, ks, kb = k // gd, k // gs, -1
            nb = _prepare_matrix(D[kd], scale[ks], ball_ptr[ks], ball_rows[ks], sig, Dp, jw, bst, brow, bblk, curv,
                                 inball)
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
            have_warm = False
        finite = True
        for i in range(n):
            cp[i] = sig[i] * c[k, i]
            finite = finite and np.isfinite(cp[i])
            x[i] = lo_s[i] if fixed[i] else 0.0
        st, its, fe = MAX_ITER, 0, np.nan
        path[k] = WARM if have_warm else COLD
        for i in range(n):
            if inball[i] >= 0:
                rs[i] = BALL
            elif fixed[i]:
                rs[i] = FIXED
            elif have_warm and rs_w[i] != FIXED and rs_w[i] != BALL:
                rs[i] = rs_w[i] if (rs_w[i] != LO or lo_s[i] > -np.inf) and (rs_w[i] != HI or hi_s[i] < np.inf) \
                    else FREE
            else:
                rs[i] = FREE
        for q in range(nb):
            bs[q] = bs_w[q] if have_warm else STICK
            nu[q] = nu_w[q] if have_warm and bs_w[q] == SLIDE else curv[q]
        nseen = 0
        cycled = False
        for it in range(max_iter if finite else 0):
            code, ball, nit, cond = _pattern_step(Dp, cp, jw, rs, bs, nu, x, lo_s, hi_s, nb, bst, brow, curv, tol,
                                                  cached, F, S, sb_ptr, sbb, nus, curvs, r, tr, tag_f, tag_s,
                                                  kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, g)
            its += 1
            if code == NOT_PSD:
                st = NOT_CONVEX
                break
            if code == WANTS_STICK:
                bs[ball] = STICK
                continue
            if code == INCONSISTENT and it == 0 and path[k] == COLD and nb > 0:
                for q in range(nb):  # every row free is unbounded: start from every ball sliding
                    bs[q] = SLIDE
                continue
            if code != OK:
                break
            if _kkt_update(Dp, cp, x, rs, bs, nu, lo_s, hi_s, jw, nb, bst, brow, curv, tol, wp, tp) == 0:
                st, fe = SOLVED, cond * 2.220446049250313e-16
                break
            cycled = _seen(seen, nseen, rs, bs, nb, bst, brow)
            nseen += 1
            if cycled:
                break
        if finite and st != SOLVED and st != NOT_CONVEX:
            path[k] = FALLBACK
            st, fe, nit = _fallback(Dp, cp, jw, rs, bs, nu, x, lo_s, hi_s, fixed, nb, bst, brow, curv, ref, cached,
                                    F, S, sb_ptr, sbb, nus, curvs, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T,
                                    A, u, t, bt, y, H, L, Z, G, Lg, g, tol, wp, tp, udual, pos, U, H0, Hr, Lr, Zr,
                                    Gr, Lgr, bvec, lor, hir, xu, z, col, rhs, dirn, trial, terms, inball)
            its += nit
        if not finite:
            st = NOT_FINITE
        for i in range(n):
            lam[k, i] = sig[i] * x[i] if st == SOLVED else np.nan
        for q in range(nblk):
            nu_out[k, q] = 0.0
        for q in range(nb):
            if st == SOLVED and bs[q] == SLIDE:
                nu_out[k, bblk[q]] = nu[q]
        rel[k] = check_one(D[kd], c[k], lo[kb], hi[kb], scale[ks], ball_ptr[ks], ball_rows[ks], lam[k], w[k],
                           terms, rowq[k])
        for i in range(n):
            if inball[i] >= 0:
                active[k, i] = 1 if bs[inball[i]] == SLIDE else 0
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
                bs_w[q], nu_w[q] = bs[q], nu[q]


@njit()
def _seen(seen, nseen, rs, bs, nb, bst, brow):
    """Record the pattern (as three bit masks: free rows, rows at hi, sliding balls); True if it was
    met before in this problem."""
    f, h, sl = 0, 0, 0
    for i in range(rs.shape[0]):
        v = int(rs[i]) + 1                              # 0 lo, 1 free, 2 hi, 3 fixed, 4 ball
        f = (f * 5 + v) % 1000000007
        h = (h * 7 + v * v) % 998244353
    for q in range(nb):
        sl = (sl * 2 + int(bs[q])) % 1000000009
    for m in range(min(nseen, seen.shape[0])):
        if seen[m, 0] == f and seen[m, 1] == h and seen[m, 2] == sl:
            return True
    slot = nseen % seen.shape[0]
    seen[slot, 0], seen[slot, 1], seen[slot, 2] = f, h, sl
    return False


@njit()
def _fallback(Dp, cp, jw, rs, bs, nu, x, lo_s, hi_s, fixed, nb, bst, brow, curv, ref, cached, F, S, sb_ptr, sbb,
              nus, curvs, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, g,
              tol, wp, tp, udual, pos, U, H0, Hr, Lr, Zr, Gr, Lgr, bvec, lor, hir, xu, z, col, rhs, dirn, trial,
              terms, inball):
    """The globally convergent path (:mod:`._robust`), then the exact solve of its pattern with the free
    rows changing least from its answer (a few flips allowed). Returns ``(status, forward-error
    estimate, iterations)``."""
    n = Dp.shape[0]
    for i in range(udual.shape[0]):
        udual[i] = 0.0
    for q in range(nb):
        udual[q] = nu[q] if bs[q] == SLIDE else 0.0
    code, its = robust_solve(Dp, cp, lo_s, hi_s, fixed, jw, nb, bst, brow, x, udual, pos, U, H0, Hr, Lr,
                             Zr, Gr, Lgr, bvec, lor, hir, xu, z, col, rhs, dirn, trial, terms)
    if code == ROBUST_NOT_PSD:
        return NOT_CONVEX, np.nan, its
    if code != ROBUST_OK:
        return FALLBACK_FAILED, np.nan, its
    nU = 0
    for i in range(n):
        ref[i] = x[i]
        if not fixed[i]:
            nU += 1
    for q in range(nb):
        bs[q] = SLIDE if udual[q] > 0.0 else STICK
        nu[q] = udual[q] if udual[q] > 0.0 else curv[q]
    for i in range(n):
        if rs[i] != BALL and rs[i] != FIXED:
            a = pos[i]
            rs[i] = LO if udual[nb + a] > 0.0 else (HI if udual[nb + nU + a] > 0.0 else FREE)
    for it in range(6):
        code, ball, nit, cond = _pattern_step(Dp, cp, jw, rs, bs, nu, x, lo_s, hi_s, nb, bst, brow, curv, tol,
                                              cached, F, S, sb_ptr, sbb, nus, curvs, r, tr, tag_f, tag_s, kinds,
                                              conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, g)
        its += nit
        if code == WANTS_STICK:
            bs[ball] = STICK
            continue
        if code != OK:
            break
        if _kkt_update(Dp, cp, x, rs, bs, nu, lo_s, hi_s, jw, nb, bst, brow, curv, tol, wp, tp) == 0:
            return SOLVED, cond * 2.220446049250313e-16, its
    for i in range(n):  # the fallback's own answer, onto its set: the check decides
        x[i] = ref[i]
    for q in range(nb):
        bs[q] = SLIDE if udual[q] > 0.0 else STICK
        nu[q] = udual[q]
    for i in range(n):
        if rs[i] != BALL and rs[i] != FIXED:
            rs[i] = FREE
    _onto_set(x, rs, bs, lo_s, hi_s, nb, bst, brow)
    return SOLVED, np.nan, its
