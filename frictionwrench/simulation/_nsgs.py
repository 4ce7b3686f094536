"""Compiled solver of one step's contact problem: block Gauss-Seidel, then the exact pattern solve.

``u = W P + c`` with the blocks of :mod:`._step` (box rows, 2-D Coulomb pairs, disk pairs). Each
sweep solves every block exactly given the others (a box row: a clip; a Coulomb pair: the one of
separated, stick, slide+ or slide- that holds; a disk pair: stick, or the point of the circle where
``-u`` is normal to it, a root of the secular equation). Warm-started from the last step's impulses
it needs few sweeps. Then, as in :func:`frictionwrench.solvers.mixed.solve_mixed`, the answer is
solved again on its pattern (one linear system: rows at a bound, separated or sliding exact, the
others with ``u_r = 0``), and accepted only by :func:`residual`, which measures every block against
its own terms (invariant under scaling a block's rows or the whole problem). This is the time
stepping's solver (the Gauss-Seidel of Moreau and Jean, Siconos' NSGS); the reference engine solves
the same problem with :func:`frictionwrench.solve_box_lcp` or ``solve_mixed`` instead.
"""

import numpy as np

from ..solvers.jit import njit
from ._geometry import KERNEL_SOURCES
from ._step import BOX_ROW, CONE

#: pattern codes per row: FREE (u_r = 0), FIXED (P_r held at its value), SLIDE (P_t = sign mu P_n)
FREE, FIXED, SLIDE = 0, 1, 2


@njit(inline="always")
def _cone(Wnn, Wnt, Wtt, qn, qt, mu):
    """2-D Coulomb law of one pair given the rest: (P_n, P_t)."""
    if qn >= 0.0:
        return 0.0, 0.0
    det = Wnn * Wtt - Wnt * Wnt
    if det > 0.0:
        pn, pt = (-qn * Wtt + qt * Wnt) / det, (-qt * Wnn + qn * Wnt) / det
        if pn >= 0.0 and abs(pt) <= mu * pn:
            return pn, pt
    for s in (1.0, -1.0):
        d = Wnn + s * mu * Wnt
        if d > 0.0:
            pn = -qn / d
            ut = (Wnt + s * mu * Wtt) * pn + qt
            if pn >= 0.0 and s * ut <= 0.0:
                return pn, s * mu * pn
    pn = max(0.0, -qn / Wnn)
    return pn, max(-mu * pn, min(mu * pn, -(qt + Wnt * pn) / Wtt))


@njit(inline="always")
def _disk(Wxx, Wxy, Wyy, qx, qy, rho):
    """``P`` in the disk ``|P| <= rho`` with ``-u`` in its normal cone: stick, or ``(W + a I) P = -q``."""
    det = Wxx * Wyy - Wxy * Wxy
    px, py = (-qx * Wyy + qy * Wxy) / det, (-qy * Wxx + qx * Wxy) / det
    if px * px + py * py <= rho * rho:
        return px, py
    a = 0.0
    for _ in range(60):                              # Newton from the left on the convex |P(a)| - rho
        d = (Wxx + a) * (Wyy + a) - Wxy * Wxy
        px, py = (-qx * (Wyy + a) + qy * Wxy) / d, (-qy * (Wxx + a) + qx * Wxy) / d
        nrm = np.hypot(px, py)
        # dP/da = -(W + a I)^-1 P
        dx, dy = -((Wyy + a) * px - Wxy * py) / d, -((Wxx + a) * py - Wxy * px) / d
        slope = (px * dx + py * dy) / nrm
        step = (nrm - rho) / slope
        a -= step
        if abs(step) <= 1e-15 * (abs(a) + Wxx + Wyy):
            break
    nrm = np.hypot(px, py)
    return rho * px / nrm, rho * py / nrm


@njit(depends=KERNEL_SOURCES)
def residual(W, c, R, btype, bpar, lo, hi, P):
    """Largest violation of a block's law against its own terms (dimensionless; 0 at a solution)."""
    worst = 0.0
    tiny = 1e-300
    r = 0
    while r < R:
        u0, s0 = c[r], abs(c[r])
        for j in range(R):
            u0 += W[r, j] * P[j]
            s0 += abs(W[r, j] * P[j])
        if btype[r] == BOX_ROW:
            d = W[r, r]
            e = abs(P[r] - min(hi[r], max(lo[r], P[r] - u0 / d))) * d / max(s0, tiny)
            worst = max(worst, e)
            r += 1
            continue
        u1, s1 = c[r + 1], abs(c[r + 1])
        for j in range(R):
            u1 += W[r + 1, j] * P[j]
            s1 += abs(W[r + 1, j] * P[j])
        su = max(max(s0, s1), tiny)
        if btype[r] == CONE:
            mu = bpar[r]
            sr = max(max(abs(P[r]), abs(P[r + 1])), tiny)
            rn, rt, un, ut = P[r] / sr, P[r + 1] / sr, u0 / su, u1 / su
            slide = abs(rt + np.sign(ut) * mu * rn) if ut != 0.0 else 0.0
            e = max(max(max(-rn, abs(rt) - mu * rn), max(-un, min(rn, un))), min(abs(ut), slide))
        else:
            rho = bpar[r]
            nrm = np.hypot(P[r], P[r + 1])
            e = (nrm - rho) / rho
            if nrm < rho * (1.0 - 1e-12):
                e = max(e, np.hypot(u0, u1) / su)
            elif nrm > 0.0:
                un = np.hypot(u0, u1)
                e = max(e, np.hypot(u0 + un * P[r] / nrm, u1 + un * P[r + 1] / nrm) / su)
        worst = max(worst, e)
        r += 2
    return worst


@njit(depends=KERNEL_SOURCES)
def sweep(W, c, R, btype, bpar, lo, hi, P):
    """One Gauss-Seidel sweep over the blocks, in place."""
    r = 0
    while r < R:
        q0 = c[r]
        for j in range(R):
            q0 += W[r, j] * P[j]
        if btype[r] == BOX_ROW:
            P[r] = min(hi[r], max(lo[r], P[r] - q0 / W[r, r]))
            r += 1
            continue
        q1 = c[r + 1]
        for j in range(R):
            q1 += W[r + 1, j] * P[j]
        q0 -= W[r, r] * P[r] + W[r, r + 1] * P[r + 1]
        q1 -= W[r + 1, r] * P[r] + W[r + 1, r + 1] * P[r + 1]
        if btype[r] == CONE:
            P[r], P[r + 1] = _cone(W[r, r], W[r, r + 1], W[r + 1, r + 1], q0, q1, bpar[r])
        else:
            P[r], P[r + 1] = _disk(W[r, r], W[r, r + 1], W[r + 1, r + 1], q0, q1, bpar[r])
        r += 2


@njit(depends=KERNEL_SOURCES)
def polish(W, c, R, btype, bpar, lo, hi, P):
    """``P`` solved again on its pattern (module docstring); returns the new P (NaN: singular)."""
    Q = np.zeros((R, R))
    b = np.zeros(R)
    r = 0
    while r < R:
        if btype[r] == BOX_ROW:
            scale = W[r, r]
            if P[r] <= lo[r] or P[r] >= hi[r]:
                Q[r, r], b[r] = scale, scale * P[r]
            else:
                Q[r, :R], b[r] = W[r, :R], -c[r]
            r += 1
            continue
        sr = max(abs(P[r]), abs(P[r + 1]))
        if btype[r] == CONE and P[r] > 0.0:
            mu = bpar[r]
            Q[r, :R], b[r] = W[r, :R], -c[r]
            if abs(P[r + 1]) >= mu * P[r] * (1.0 - 1e-12):
                Q[r + 1, r + 1], Q[r + 1, r], b[r + 1] = W[r + 1, r + 1], -np.sign(P[r + 1]) * mu * W[r + 1, r + 1], 0.0
            else:
                Q[r + 1, :R], b[r + 1] = W[r + 1, :R], -c[r + 1]
        elif btype[r] != CONE and np.hypot(P[r], P[r + 1]) < bpar[r] * (1.0 - 1e-12) and sr > 0.0:
            Q[r, :R], b[r] = W[r, :R], -c[r]
            Q[r + 1, :R], b[r + 1] = W[r + 1, :R], -c[r + 1]
        else:                                          # separated, or sliding on the disk's circle
            for k in (r, r + 1):
                Q[k, k], b[k] = W[k, k], W[k, k] * P[k]
        r += 2
    out = np.full(R, np.nan)
    if R == 0:
        return out
    if abs(np.linalg.det(Q)) > 0.0:
        out[:] = np.linalg.solve(Q, b)
    return out


@njit(depends=KERNEL_SOURCES)
def solve_step(W, c, R, btype, bpar, lo, hi, P, tol, max_iter):
    """Solve in place from the warm start ``P``; returns ``(residual, sweeps)``."""
    k = 0
    err = residual(W, c, R, btype, bpar, lo, hi, P)
    while err > tol and k < max_iter:
        for _ in range(4):
            sweep(W, c, R, btype, bpar, lo, hi, P)
        k += 4
        err = residual(W, c, R, btype, bpar, lo, hi, P)
    if R > 0:
        Pp = polish(W, c, R, btype, bpar, lo, hi, P[:R])
        if np.all(np.isfinite(Pp)):
            e2 = residual(W, c, R, btype, bpar, lo, hi, Pp)
            if e2 <= max(err, tol):
                P[:R] = Pp
                err = e2
    return err, k
