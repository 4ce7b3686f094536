"""Compiled kernel of the ``exact`` cone-program solver: shared definitions, the check of an answer,
the scaled matrix and the box rows' flips (the range loop is :mod:`._solve`).

The program (docs/socp.md) ``min 0.5 lam^T D lam + c^T lam`` over box rows and ellipsoid blocks is
solved in scaled variables ``x = lam / sig``: ``sig_i = s_i`` on the rows of a ball (which becomes the
unit ball), ``sig_i = D_ii^-1/2`` on box rows (Jacobi), so ``D' = sig D sig`` and every threshold is
relative to its own row's terms or to the unit ball: scaling ``D`` symmetrically with the bounds and
semi-axes, or changing the units of a block, changes no decision.

Per problem, three searches in turn, each ending where the previous one fails:

1. the exact search: for the box rows' states (each free or at a bound), the balls are solved exactly
   by a projected Newton method on their multipliers (:mod:`._balls`: each ``nu_k > 0`` a sliding
   ball, ``nu_k = 0`` a sticking one, every evaluation an exact pattern solve, :mod:`._pattern`); a box
   row whose condition the answer violates flips (:func:`kkt_box`: a primal-dual active-set step,
   Hintermüller, Ito and Kunisch) until none does; it starts from the previous problem's states when it
   shares ``D`` and the semi-axes (the problems of one configuration), else every ball sticking;
2. where the flips repeat, exceed ``max_iter`` or a solve fails (dependent rows make some patterns
   singular), the same search on ``D + EPS_REG diag(jw)`` (every pattern regular), then the exact
   search from its answer, the free rows changing least from it;
3. else the barrier method (:mod:`._barrier`, globally convergent), then the exact search from its
   central point.

A problem is returned solved only where the check (:func:`check_one`: the box rows' ``box_row_residual``
and :func:`ball_residual`, computed here for every answer) accepts it; the registry decides.

Speed: :func:`._solve._solve_range` solves any range of a batch with its scratch allocated once; the
factors of each pattern are kept per matrix (:mod:`._pattern`), and it releases the GIL so that
large batches run in chunks on threads. The warm start is reset every ``CHUNK`` problems, so the
answers do not depend on how a batch is split into chunks. Timings: ``benchmarks/results/socp.md``.
"""

import numpy as np

from .._kernel import box_row_residual
from ..tolerances import ROUNDOFF
from ._linalg import COND_MAX, chol, condition_bound, kernel
from ._pattern import FREE, HI, LO

SOLVED, MAX_ITER, NOT_FINITE, NOT_CONVEX, FALLBACK_FAILED = range(5)
#: message of each status code of the kernel (index = code)
STATUS_TEXT = (
    "solved",
    "iteration limit reached",
    "non-finite data or result",
    "D is not positive semidefinite",
    "not solved: the barrier method failed (a Newton system did not factor)",
)
#: paths (extras["path"]): from the previous problem's states, from every ball sticking, through the
#: regularized search, through the barrier method
WARM, COLD, REGULARIZED, FALLBACK = 0, 1, 2, 3
CACHE_N = 60  #: largest n whose pattern factors are kept (masks of n bits)
SEEN = 16  #: patterns remembered per problem to detect a cycle


@kernel()
def accelerations(Dk, ck, x, w, terms):
    """``w = D x + c`` and each row's terms ``|c_i| + sum_j |D_ij x_j|``; returns whether all are finite."""
    n = ck.shape[0]
    finite = True
    for i in range(n):
        t, s = ck[i], abs(ck[i])
        for j in range(n):
            p = Dk[i, j] * x[j]
            t += p
            s += abs(p)
        w[i], terms[i] = t, s
        finite = finite and np.isfinite(t) and np.isfinite(s)
    return finite


@kernel(inline="always")
def _scaled_w(s, w, terms, shrink):
    """``w^ = s w`` of one row (``shrink``: less its round-off ``ROUNDOFF s terms``)."""
    wh = s * w
    if shrink:
        wh = max(0.0, abs(wh) - ROUNDOFF * s * terms) * (1.0 if wh > 0.0 else -1.0)
    return wh


@kernel()
def _natural_map(lam, sc, rows, a0, a1, w, d, shrink, terms):
    """``|| x - P(x - w^ / d) ||`` of a ball (``x = lam / s``, ``w^ = s w``; ``shrink``: ``w^`` less its
    round-off ``ROUNDOFF s terms``)."""
    nv = 0.0
    for q in range(a0, a1):
        i = rows[q]
        v = lam[i] / sc[i] - _scaled_w(sc[i], w[i], terms[i], shrink) / d
        nv += v * v
    nv = np.sqrt(nv)
    e = 0.0
    for q in range(a0, a1):
        i = rows[q]
        x = lam[i] / sc[i]
        v = x - _scaled_w(sc[i], w[i], terms[i], shrink) / d
        p = v / nv if nv > 1.0 else v
        e += (x - p) * (x - p)
    return np.sqrt(e)


@kernel()
def ball_residual(w, terms, lam, sc, Dk, rows, a0, a1):
    """The relative residual of the ball on rows ``rows[a0:a1]`` (semi-axes ``sc``):
    :func:`frictionwrench.solvers.socp.residual.ball_residual`."""
    rho, tn, d = 0.0, 0.0, 0.0
    for q in range(a0, a1):
        i = rows[q]
        x = lam[i] / sc[i]
        rho += x * x
        th = sc[i] * terms[i]
        tn += th * th
        d = max(d, sc[i] * sc[i] * Dk[i, i])
    rho, tn = np.sqrt(rho), np.sqrt(tn)
    feas = max(rho - 1.0, 0.0)
    if d > 0.0:
        e = _natural_map(lam, sc, rows, a0, a1, w, d, False, terms)
        if e == 0.0:
            return feas
        es = _natural_map(lam, sc, rows, a0, a1, w, d, True, terms)
        return max(feas, max(d * e / tn if tn > 0.0 else np.inf, es))
    along = 0.0
    if rho >= 1.0:
        for q in range(a0, a1):
            i = rows[q]
            along += sc[i] * w[i] * lam[i] / sc[i] / rho
        along = min(along, 0.0)
    e = 0.0
    for q in range(a0, a1):
        i = rows[q]
        r = sc[i] * w[i] - along * lam[i] / sc[i] / rho if rho >= 1.0 else sc[i] * w[i]
        e += r * r
    e = np.sqrt(e)
    return max(feas, e / tn if e > 0.0 else 0.0)


@kernel()
def check_one(Dk, ck, lok, hik, sck, ptr, rows, lam, w, terms, rowq):
    """``w = D lam + c``, the terms ``|c| + |D| |lam|`` and the relative residual of every row
    (``rowq``; a ball's at each of its rows) of one answer; returns the largest (NaN if ``lam`` is not
    finite)."""
    n = ck.shape[0]
    finite = accelerations(Dk, ck, lam, w, terms)
    worst = 0.0
    for i in range(n):
        if sck[i] == 0.0:
            d = Dk[i, i]
            finite_box = -np.inf < lok[i] and hik[i] < np.inf
            b = max(abs(lok[i]), abs(hik[i]))
            rowq[i] = box_row_residual(w[i], terms[i], lam[i], lok[i], hik[i], d, 1.0 / d if d > 0.0 else 0.0,
                                       1.0 / b if finite_box and b > 0.0 else 0.0)
            worst = max(worst, rowq[i])
    for k in range(ptr.shape[0] - 1):
        if ptr[k + 1] > ptr[k]:
            q = ball_residual(w, terms, lam, sck, Dk, rows, ptr[k], ptr[k + 1])
            for a in range(ptr[k], ptr[k + 1]):
                rowq[rows[a]] = q
            worst = max(worst, q)
    return worst if finite else np.nan


@kernel(nogil=True)
def _check_range(D, c, lo, hi, scale, ball_ptr, ball_rows, start, stop, lam, w, rel, rowq):
    """The check of :func:`check_one` on problems ``start:stop`` (any backend's answers ``lam``)."""
    n = c.shape[1]
    N = c.shape[0]
    gd, gb, gs = N // D.shape[0], N // lo.shape[0], N // scale.shape[0]
    terms = np.empty(n)
    for k in range(start, stop):
        rel[k] = check_one(D[k // gd], c[k], lo[k // gb], hi[k // gb], scale[k // gs], ball_ptr[k // gs],
                           ball_rows[k // gs], lam[k], w[k], terms, rowq[k])


@kernel()
def _prepare_matrix(Dk, sck, ptr, rows, sig, Dp, jw, bst, brow, bblk, curv, inball, A, L, u):
    """The scaled matrix ``D' = sig D sig``, its Jacobi weights and the balls (module docstring).
    Returns ``(number of balls, regular)``: ``regular`` where the Jacobi-scaled ``D'`` factors with a
    condition bound below ``COND_MAX`` (else its patterns may be singular)."""
    n = Dk.shape[0]
    for i in range(n):
        if sck[i] > 0.0:
            sig[i] = sck[i]
        else:
            sig[i] = 1.0 / np.sqrt(Dk[i, i]) if Dk[i, i] > 0.0 else 1.0
        inball[i] = -1
    for i in range(n):
        for j in range(n):
            Dp[i, j] = sig[i] * Dk[i, j] * sig[j]
        jw[i] = Dp[i, i] if Dp[i, i] > 0.0 else 1.0
    nb = 0
    bst[0] = 0
    for k in range(ptr.shape[0] - 1):
        if ptr[k + 1] > ptr[k]:
            top = 0.0
            for q in range(ptr[k], ptr[k + 1]):
                brow[bst[nb] + q - ptr[k]] = rows[q]
                inball[rows[q]] = nb
                top = max(top, Dp[rows[q], rows[q]])
            curv[nb] = top if top > 0.0 else 1.0
            bblk[nb] = k
            bst[nb + 1] = bst[nb] + ptr[k + 1] - ptr[k]
            nb += 1
    for i in range(n):
        for j in range(n):
            A[i, j] = Dp[i, j] / np.sqrt(jw[i] * jw[j])
    return nb, chol(A, n, L) and condition_bound(L, n, u) <= COND_MAX


@kernel()
def kkt_box(Dp, cp, x, rs, nu, lo_s, hi_s, jw, nb, bst, brow, tol, wp, tp):
    """Flip every box row whose condition the pattern did not impose and its answer violates (a free
    row outside its bounds goes to that bound, a row at a bound pushed away from it becomes free);
    returns the number of flips. With none, the answer is moved onto its set (free rows clipped to
    their bounds, balls scaled into themselves) by less than ``tol``."""
    n = Dp.shape[0]
    accelerations(Dp, cp, x, wp, tp)
    flips = 0
    for i in range(n):
        if rs[i] == FREE:
            slack = tol * (tp[i] / jw[i] + abs(x[i]))
            if x[i] < lo_s[i] - slack:
                rs[i] = LO
                flips += 1
            elif x[i] > hi_s[i] + slack:
                rs[i] = HI
                flips += 1
        elif rs[i] == LO and wp[i] < -tol * tp[i] or rs[i] == HI and wp[i] > tol * tp[i]:
            rs[i] = FREE
            flips += 1
    if flips == 0:
        onto_set(x, rs, lo_s, hi_s, nb, bst, brow)
    return flips


@kernel()
def onto_set(x, rs, lo_s, hi_s, nb, bst, brow):
    """Free rows clipped to their bounds, balls scaled into the unit ball."""
    for i in range(x.shape[0]):
        if rs[i] == FREE:
            x[i] = min(max(x[i], lo_s[i]), hi_s[i])
    for k in range(nb):
        s = 0.0
        for q in range(bst[k], bst[k + 1]):
            s += x[brow[q]] ** 2
        if s > 1.0:
            for q in range(bst[k], bst[k + 1]):
                x[brow[q]] /= np.sqrt(s)
