"""The balls of a cone program for a given state of its box rows: a projected Newton method on the
multipliers ``nu`` of every ball (compiled; see :mod:`._kernel`).

With the box rows fixed at their bounds or free, the program restricted to its balls,
``min q(x)  s.t.  ||x_k|| <= 1`` (``q`` of ``D + eps diag(jw)``: ``eps = 0`` in the exact search), has
the concave dual

    theta(nu) = min_x  q(x) + sum_k nu_k (||x_k||^2 - 1) / 2,      nu >= 0,

evaluated exactly by the pattern its ``nu`` defines (:mod:`._pattern`: ``nu_k > 0`` sliding, ``0``
sticking), ``theta = -(r_F^T D_FF^+ r_F + b~^T (T + N)^-1 b~) / 2 - sum(nu) / 2`` up to a constant,
``-inf`` where the free rows' system has no solution. Its gradient is ``h_k = (||x_k||^2 - 1) / 2``
(for the sticking balls at the point of :mod:`._null` where ``x`` is not unique), its Hessian on the
sliding balls ``-G`` (:func:`._pattern.newton_direction`). Bertsekas' projected Newton method: the free
balls (``nu_k > 0``, or sticking outside their ball) take Newton's step on ``1 - 1 / ||x_k||``
projected on ``nu >= 0``; a ball that enters where its pattern is singular at ``nu_k = 0`` starts at
``NU_ENTER`` times its curvature. The step is accepted where ``theta`` increases (or, at round-off
level, the violation halves), else halved along the same segment, else replaced by Newton's step on
``theta`` itself with an Armijo search; where no step improves ``theta`` beyond its round-off with a
violation below ``ROUNDOFF_TOL`` the search ends there.
"""

import numpy as np

from ._linalg import EIGEN, apply_pinv, kernel, null_part
from ._null import null_fix
from ._pattern import (CONSISTENT_TOL, FIXED, FREE, HI, INCONSISTENT, LO, MAX_NEWTON, NEWTON_FAILED, NEWTON_TOL,
                       NOT_PSD, NU_ENTER, OK, REG_TOL, ROUNDOFF_TOL, UNLOADED, build_entry, newton_direction, slide_theta, slot_of)


@kernel()
def evaluate(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow, tol, cached, F, S, sb_ptr, sbb,
             nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, fix):
    """``theta(nu)`` (module docstring) of ``D + eps diag(jw)`` for the box rows' states ``rs``, the balls with ``slide`` among
    the sliding rows (every ball with ``nu_k > 0`` must be); ``x`` its minimizer: the sliding rows from
    ``(T + N) y = b~``, the free rows of least Jacobi norm (``use_ref``: of least change from ``ref``),
    moved (``fix``) within their null space where that keeps the sticking balls and free rows in their
    sets (:mod:`._null`); ``gall`` every ball's ``||x_k||``, ``gs`` the sliding balls'. Returns ``(theta,
    slot, p, ms, code)``: ``-inf`` with INCONSISTENT where the free rows' system has no solution (a
    ball that cannot stick), NOT_PSD where ``D`` is not positive semidefinite. (One long function: it
    runs at every step of the search, where a call with its arrays costs their reference counts.)"""
    n = Dp.shape[0]
    mF, p, ms = 0, 0, 0
    fmask, smask = 0, 0
    for i in range(n):
        if rs[i] == FREE:
            F[mF] = i
            mF += 1
            fmask |= 1 << i if cached else 0
        elif rs[i] == LO:
            x[i] = lo_s[i]
        elif rs[i] == HI:
            x[i] = hi_s[i]
    sb_ptr[0] = 0
    for k in range(nb):
        for q in range(bst[k], bst[k + 1]):
            i = brow[q]
            if slide[k]:
                S[p] = i
                p += 1
                smask |= 1 << i if cached else 0
            else:
                F[mF] = i
                mF += 1
                fmask |= 1 << i if cached else 0
        if slide[k]:
            sbb[ms] = k
            nus[ms] = nu[k]
            ms += 1
            sb_ptr[ms] = p
    if eps > 0.0:  # (the factors of D + eps diag(jw) are keyed apart)
        smask |= 1 << 61
    slot, hit = slot_of(fmask, smask, tag_f, tag_s, cached)
    if not hit:
        kinds[slot], conds[slot], oks[slot] = build_entry(Dp, jw, F, mF, S, p, eps, A, V[slot], IV[slot], K[slot],
                                                          T[slot], u, t)
        tag_f[slot], tag_s[slot] = (fmask, smask) if cached else (-1, -1)
    if not oks[slot]:
        return -np.inf, slot, p, ms, NOT_PSD
    for i in range(n):  # r = -(c + D_:B x_B), tr its terms
        s, a = -cp[i], abs(cp[i])
        for j in range(n):
            if rs[j] == LO or rs[j] == HI or rs[j] == FIXED:
                s -= Dp[i, j] * x[j]
                a += abs(Dp[i, j] * x[j])
        r[i], tr[i] = s, a
    for a in range(mF):
        u[a] = r[F[a]]
        t[a] = tr[F[a]]
    if null_part(kinds[slot], V[slot], IV[slot], jw, F, mF, u, t) > CONSISTENT_TOL:
        return -np.inf, slot, p, ms, INCONSISTENT
    Ks = K[slot]
    for b in range(p):  # b~ = r_S - D_SF D_FF^+ r_F
        s = r[S[b]]
        for a in range(mF):
            s -= Ks[a, b] * u[a]
        bt[b] = s
    theta = slide_theta(T[slot], p, bt, sb_ptr, ms, nus, H, L, y, gs) if p > 0 else 0.0
    if theta == -np.inf:
        return -np.inf, slot, p, ms, INCONSISTENT
    if use_ref:  # u = r_F - D_FF ref_F: the change from ref
        for a in range(mF):
            for b in range(mF):
                u[a] -= Dp[F[a], F[b]] * ref[F[b]]
    apply_pinv(kinds[slot], V[slot], IV[slot], jw, F, mF, u, t)   # u = D_FF^+ (r_F [- D_FF ref_F])
    for a in range(mF):
        s = u[a] + (ref[F[a]] if use_ref else 0.0)
        theta -= 0.5 * r[F[a]] * s
        for b in range(p):
            s -= Ks[a, b] * y[b]
        x[F[a]] = s
    for b in range(p):
        x[S[b]] = y[b]
    if fix and kinds[slot] == EIGEN:
        null_fix(x, rs, nu, lo_s, hi_s, jw, nb, bst, brow, F, mF, V[slot], IV[slot], tr, tol)
    for k in range(nb):
        s = 0.0
        for q in range(bst[k], bst[k + 1]):
            s += x[brow[q]] ** 2
        gall[k] = np.sqrt(s)
    return theta, slot, p, ms, OK


@kernel()
def ball_violation(nb, nu, gall):
    """The largest violation of the balls' conditions at ``nu`` (``gall`` their norms)."""
    err = 0.0
    for k in range(nb):
        err = max(err, abs(gall[k] - 1.0) if nu[k] > 0.0 else max(gall[k] - 1.0, 0.0))
    return err


@kernel()
def ball_solve(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow, curv, tol, cached, F, S, sb_ptr,
               sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, Z, G, Lg, gs, gall,
               d, trial, hk):
    """The maximizer of ``theta`` from ``nu`` (module docstring): ``nu`` and ``x`` at the answer, the
    sliding balls' rows on their spheres. Returns ``(code, Newton steps, condition estimate)``. (One
    long function: the search's state is its locals.)"""
    for k in range(nb):
        slide[k] = nu[k] > 0.0
    theta, slot, p, ms, code = evaluate(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow, tol, cached, F, S, sb_ptr,
                     sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, True)
    if theta == -np.inf and code == INCONSISTENT:  # a sticking ball cannot stick: start every ball sliding
        for k in range(nb):
            nu[k] = max(nu[k], curv[k])
            slide[k] = True
        theta, slot, p, ms, code = evaluate(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow, tol,
                                            cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks, V,
                                            IV, K, T, A, u, t, bt, y, H, L, gs, gall, True)
    if theta == -np.inf:
        return code, 0, np.inf
    prev = np.inf
    stalled = False
    for it in range(MAX_NEWTON):
        err = ball_violation(nb, nu, gall)
        if err <= (NEWTON_TOL if eps == 0.0 else REG_TOL) or (err <= ROUNDOFF_TOL and (err > 0.5 * prev or stalled)):
            growth = 1.0
            for a in range(p):
                growth = max(growth, H[a, a] / (L[a, a] * L[a, a]))
            for k in range(nb):
                if nu[k] > 0.0:
                    for q in range(bst[k], bst[k + 1]):
                        x[brow[q]] /= gall[k]
            return OK, it, max(conds[slot], growth)
        prev = err
        changed = False  # the free balls: sliding, or sticking but outside their ball
        for k in range(nb):
            free = (nu[k] > 0.0 or gall[k] > 1.0 + NEWTON_TOL) and gall[k] > UNLOADED
            changed = changed or free != slide[k]
            slide[k] = free
            hk[k] = 0.5 * (gall[k] * gall[k] - 1.0)
            trial[k] = 0.0
        if changed:  # the factor of the free balls' rows (same nu: same theta), where it exists
            t1, slot, p, ms, code = evaluate(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow,
                                             tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds,
                                             oks, V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, True)
            if t1 == -np.inf:  # singular with an entering ball at nu = 0: it enters at NU_ENTER c_k instead
                for k in range(nb):  # (theta increases on the way: its gradient h_k is positive there)
                    if slide[k] and nu[k] == 0.0:
                        nu[k] = NU_ENTER * curv[k]
                t1, slot, p, ms, code = evaluate(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst,
                                                 brow, tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s,
                                                 kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, True)
                if t1 == -np.inf:
                    return code, it, np.inf
            theta = t1
            for k in range(nb):
                hk[k] = 0.5 * (gall[k] * gall[k] - 1.0)
        noise = 1e-13 * abs(theta)
        for k in range(nb):
            noise += 1e-13 * nu[k]
        accepted = False
        for psi in (True, False):
            if ms > 0 and not newton_direction(L, p, y, sb_ptr, ms, gs, Z, G, Lg, d, psi):
                return NEWTON_FAILED, it, np.inf
            for q in range(ms):
                trial[sbb[q]] = max(nu[sbb[q]] + d[q], 0.0)
            theta1, accepted, slot1, p1, ms1 = _search(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb,
                                                       bst, brow, tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f,
                                                       tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, gs,
                                                       gall, d, trial, hk, theta, noise, err, psi)
            if accepted:
                break
            for k in range(nb):  # back at nu (the balls with nu > 0), for Newton's step on theta itself
                slide[k] = nu[k] > 0.0
            theta, slot, p, ms, code = evaluate(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow,
                                                tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds,
                                                oks, V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, True)
            if theta == -np.inf:
                return NEWTON_FAILED, it, np.inf
        if not accepted:
            if err <= (ROUNDOFF_TOL if eps == 0.0 else REG_TOL):  # no step improves theta beyond round-off
                stalled = True
                continue
            return NEWTON_FAILED, it, np.inf
        theta, slot, p, ms = theta1, slot1, p1, ms1
        for k in range(nb):
            nu[k] = d[k]
    return NEWTON_FAILED, MAX_NEWTON, np.inf


@kernel()
def _search(Dp, cp, jw, eps, rs, nu, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow, tol, cached, F, S, sb_ptr, sbb,
            nus, r, tr, tag_f, tag_s, kinds, conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, d, trial,
            hk, theta, noise, err, psi):
    """The search along ``nu + t (trial - nu)`` (into ``d``), ``t = 1, 1/2, ...``: accepted where
    ``theta`` increases by Armijo's rule (or, at ``t = 1`` of the psi step, where the violation halves
    within round-off of ``theta``). Returns ``(theta, accepted, slot, p, ms)`` of the last evaluation,
    at ``d``."""
    step = 1.0
    for ls in range(30 if not psi else 4):
        gain = 0.0
        for k in range(nb):
            d[k] = nu[k] + step * (trial[k] - nu[k])
            gain += hk[k] * (d[k] - nu[k])
            slide[k] = d[k] > 0.0
        t1, slot, p, ms, code = evaluate(Dp, cp, jw, eps, rs, d, slide, x, ref, use_ref, lo_s, hi_s, nb, bst, brow,
                                         tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds, conds, oks,
                                         V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, True)
        if t1 == -np.inf and ls == 0:  # the balls the step takes to 0 cannot all stick: a tenth of their nu
            for k in range(nb):
                if d[k] == 0.0 and nu[k] > 0.0:
                    d[k] = 0.1 * nu[k]
                    slide[k] = True
            t1, slot, p, ms, code = evaluate(Dp, cp, jw, eps, rs, d, slide, x, ref, use_ref, lo_s, hi_s, nb, bst,
                                             brow, tol, cached, F, S, sb_ptr, sbb, nus, r, tr, tag_f, tag_s, kinds,
                                             conds, oks, V, IV, K, T, A, u, t, bt, y, H, L, gs, gall, True)
        if (t1 > theta + noise and t1 >= theta + 1e-4 * gain
                or psi and ls == 0 and t1 > theta - noise and ball_violation(nb, d, gall) < 0.5 * err):
            return t1, True, slot, p, ms
        step *= 0.5
    return theta, False, slot, p, ms
